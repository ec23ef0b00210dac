"""The lab's hurdle trial kind on the shipped hurdle leap: the lab's observer leaves the leap's
physics bit-identical, and the shipped config, run through the batch's kind, clears."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hexleap.control.leap_controller import plan_entry
from hexleap.files import read_toml
from hexleap.lab.trial import TrialSpec
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.sim.leap_config import load_leap_config
from hexleap.sim.leap_trial import LeapTrial

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
HURDLE = EXPERIMENTS / "hurdle.toml"


def _spec(config, leap, **kw) -> TrialSpec:
    args = dict(index=0, seed=config.run.seed, kind="hurdle", duration=config.run.duration,
                start_distance=leap.start_distance,
                instruments=("markers", "plate", "imu", "rangefinder"),
                experiment=read_toml(HURDLE, "config"), params_overrides={},
                base_dir=str(EXPERIMENTS))
    args.update(kw)
    return TrialSpec(**args)


@pytest.fixture(scope="module")
def both():
    config, leap, base = load_leap_config(HURDLE)
    trial = LeapTrial(config, leap, base)  # what run_leap_trial does, its state kept
    trial.advance(int(round(config.run.duration / trial.sim.control_dt)))
    plain = trial.result(predict=True).to_dict()
    plain_qpos = (np.array(trial.rec.x), trial.sim.data.qpos.copy(), trial.sim.index.root_qpos)
    # (the record's x is the whole robot's COM; the lab's sim_com reads the same sensor)
    outcome = TRIAL_KINDS["hurdle"].run(_spec(config, leap))
    return plain, outcome, plain_qpos


def test_observer_leaves_the_leap_bit_identical(both):
    plain, outcome, (x_plain, qpos_end, _) = both
    lab = outcome.result.to_dict()
    plain.pop("wall_time_s")
    lab.pop("wall_time_s")
    assert lab == plain  # the record (rounded to 5 digits by to_dict)
    # bit for bit: the COM's x at every tick and the whole final state
    qpos = outcome.arrays["sim_qpos"]
    assert len(qpos) == len(x_plain)
    assert np.array_equal(outcome.arrays["sim_com"][:, 0], x_plain)
    assert np.array_equal(qpos[-1], qpos_end)


def test_shipped_hurdle_runs_through_the_kind_with_the_trials_verdict(both):
    plain, out, _ = both
    row, a = out.row, out.arrays
    assert row["cleared"] is plain["cleared"] and not row["failed"]
    # the times the report reads are in order: trigger, second touch-down, take-off, landing
    assert (row["first_touchdown_s"] < row["second_touchdown_s"] < row["second_takeoff_s"]
            < row["landing_s"])
    assert row["landing_s"] - row["second_takeoff_s"] == pytest.approx(row["second_flight_s"],
                                                                abs=0.0021)
    # the target Fig. 10 draws is the one the plan regulated to, within the regulation's
    # tolerance of where the leap really started
    plan = plan_entry(json.loads(row["transitions"]))
    assert row["regulation_target_d_j"] == plan["d_j"]
    assert abs(row["d_j"] - row["regulation_target_d_j"]) <= 0.03
    # markers at 250 Hz rebuild the COM within a few marker-noise sigmas of the truth
    tm, com = a["markers_time_s"], a["markers_com"]
    assert np.median(np.diff(tm)) == pytest.approx(0.004)
    truth = np.column_stack([np.interp(tm, a["sim_time_s"], a["sim_com"][:, k])
                             for k in range(3)])
    assert np.nanmedian(np.linalg.norm(com - truth, axis=1)) < 0.02
    # the phase is the state machine's, and it passes through the leap
    phases = set(a["sim_phase"])
    assert {"run", "first_step", "second_step", "landing"} <= phases
    assert a["sim_qpos"].shape[0] == len(a["sim_time_s"])
    # the plate before the hurdle carries the second step's push: more than body weight
    # (its share of the impulse: test_the_plate_weighs_most_of_the_second_steps_impulse)
    assert a["plate_force"][:, 2].max() > 6.0 * 9.81
    from hexleap.report.trial_view import Trial
    grf = Trial(0, row, a).second_step_grf()
    # the model's predicted force rides along, its second step from the robot's P_C
    t_m = a["model_grf_time_s"]
    second = t_m[np.flatnonzero(np.isnan(t_m))[0] + 1:]
    assert second[0] == pytest.approx(row["second_touchdown_s"], abs=0.002)  # a tick
    assert grf["model_impulse"] > 0
    # the design's leap is drawn from where the design started it: the trigger, or (a design
    # from the robot's first release) the tick after that release
    design = json.loads((EXPERIMENTS / "sequences" / "hurdle_prediction.json").read_text())
    start = design["first"]["trajectory"]["t"][0]
    if design["settings"].get("from_first_release"):
        t_release1 = design["A"]["knots"]["t_release1"]
        assert t_release1 < start <= t_release1 + 2 * 0.002 + 1e-9
    else:
        assert start == pytest.approx(0.0)
    assert a["model_time_s"][0] == pytest.approx(row["first_touchdown_s"] + start)
    assert np.isfinite(a["model_vx"]).sum() > 100
    # the rangefinder saw the hurdle approach: readings shrink from its far range
    r = a["range_m"][np.isfinite(a["range_m"])]
    assert r.max() > 1.5 and r.min() < 1.0
    # the markers' distance to the hurdle at the trigger is the record's d_j (marker noise)
    d = np.interp(row["first_touchdown_s"], tm, a["markers_obstacle_distance"])
    assert d == pytest.approx(row["d_j"], abs=0.03)


def test_bad_hurdle_specs_are_one_line_errors():
    from hexleap.errors import HexleapError

    config, leap, _ = load_leap_config(HURDLE)
    kind = TRIAL_KINDS["hurdle"]
    bad_exp = read_toml(HURDLE, "config") | {"hurdle": {"height": 0.2}}
    with pytest.raises(HexleapError, match="hurdle"):
        kind.validate(_spec(config, leap, experiment=bad_exp))
    with pytest.raises(HexleapError, match="start_distance"):
        kind.validate(_spec(config, leap, start_distance=0.1))
    stop = read_toml(HURDLE, "config") | {"lab": {"stop": "never"}}
    with pytest.raises(HexleapError, match="lab.stop"):
        kind.validate(_spec(config, leap, experiment=stop))


# -- recordings of a leap -------------------------------------------------------------------------


def _entities(path) -> dict:
    from rerun.chunk import RrdReader

    chunks: dict = {}
    for ch in RrdReader(path).stream():
        chunks.setdefault(ch.entity_path, []).append(ch.to_record_batch())
    return chunks


def _texts(chunks, entity) -> list[str]:
    return [t[0] for rb in chunks[entity] if "TextLog:text" in rb.schema.names
            for t in rb.column("TextLog:text").to_pylist()]


def test_a_recorded_leap_has_its_phases_hurdle_and_model_overlay(both, tmp_path):
    """The kind's outcome (full state kept) written as a recording and read back with rerun's
    reader: the hurdle, the robot, the state machine's phases in the leap's order and the
    model's predicted COM path (one strip per step) are in the file."""
    import rerun as rr

    from hexleap.lab.recording import write_recording

    rr.set_strict_mode(True)
    config, leap, _ = load_leap_config(HURDLE)
    _, outcome, _ = both
    spec = _spec(config, leap)
    path = write_recording(tmp_path / "leap.rrd", TRIAL_KINDS["hurdle"].build_model(spec),
                           outcome)
    chunks = _entities(path)
    for entity in ("/world/scenery/hurdle", "/world/robot/chassis", "/world/markers/leds",
                   "/world/com_path/model", "/plots/vx/model", "/plots/vx/markers", "/phase"):
        assert entity in chunks, entity
    phases = _texts(chunks, "/phase")
    order = ["run", "measure", "regulate", "first_step", "second_step", "landing"]
    assert [p for p in phases if p in order] == order
    strips = [s for rb in chunks["/world/com_path/model"]
              if "LineStrips3D:strips" in rb.schema.names
              for s in rb.column("LineStrips3D:strips").to_pylist()[0]]
    assert len(strips) == 2  # first and second step, no NaN in a strip
    assert np.isfinite(np.array(strips[1])).all()


def test_sim_run_record_on_a_leap_is_one_run_with_the_same_record(tmp_path, capsys):
    """`hexleap sim run hurdle.toml --record` runs the leap once, observed: its printed record
    is the unrecorded run's (a short run: the approach only)."""
    import json

    from hexleap.cli import main

    path = tmp_path / "leap.rrd"
    assert main(["sim", "run", str(HURDLE), "--duration", "0.4", "--json"]) in (0, 1)
    plain = json.loads(capsys.readouterr().out)
    assert main(["sim", "run", str(HURDLE), "--duration", "0.4", "--json",
                 "--record", str(path)]) in (0, 1)
    recorded = json.loads(capsys.readouterr().out)
    plain.pop("wall_time_s"), recorded.pop("wall_time_s")
    assert recorded == plain
    chunks = _entities(path)
    # the approach only, and said so: a trial that ended before its leap's trigger failed
    assert "/world/scenery/hurdle" in chunks and _texts(chunks, "/phase") == [
        "run", f"FAILED: {plain['error']}"]
    assert plain["failed"] and "before the leap's trigger" in plain["error"]


@pytest.mark.parametrize("name, trials", [("hurdle_trials.toml", 5), ("lab_default.toml", 4),
                                          ("stride_regulation.toml", 7)])
def test_shipped_lab_configs_are_valid_hurdle_batches(name, trials):
    """The paper's experiments and the main job run leaps, from start distances within the
    leap's valid +-0.1 m of the shipped 3.0 m, each trial with its own seed."""
    from hexleap.lab.batch_config import load_batch_config

    config = load_batch_config(EXPERIMENTS / name)
    assert config.kind == "hurdle" and config.trials == trials
    specs = [config.spec(i) for i in range(trials)]
    for spec in specs:
        TRIAL_KINDS["hurdle"].validate(spec)
        assert abs(spec.start_distance - 3.0) <= 0.1 + 1e-9
    assert len({s.seed for s in specs}) == trials
    assert len({s.start_distance for s in specs}) == trials


def test_the_plate_weighs_most_of_the_second_steps_impulse(both):
    """Most of the vertical impulse the robot's own momentum change in the second stance needs
    passes through the plate before the hurdle (a leg off it costs a quarter and more)."""
    from hexleap.report.trial_view import Trial

    _, out, _ = both
    grf = Trial(0, out.row, out.arrays).second_step_grf()
    assert grf["plate_impulse"] > 0.9 * grf["needed_impulse"]
