"""The sagittal model replays a lab trial's own leap: a one-trial hurdle batch, stored as the
batch stores it, replayed at the end of the trial (its ``replay_*`` row keys and arrays) and
again from the stored state by ``hexleap lab replay``; the take-offs agree with the robot's
within the tolerance. Identification and judging use disjoint trials, and the shipped
identified values lie in their physical bounds."""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.lab.batch import execute, manifest
from hexleap.lab.batch_config import load_batch_config
from hexleap.lab.kinds import TRIAL_KINDS, leap_config
from hexleap.lab.model_replay import StoredBatch, StoredLeap, identified_on, load_batch
from hexleap.lab.replay import ARRAY_KEYS, QUANTITIES, STEPS, replay_trial, tolerance
from hexleap.lab.store import ResultStore
from hexleap.model.sagittal import SagittalSettings
from hexleap.model.sagittal import settings as sagittal_settings
from hexleap.model.sagittal.settings import FRICTION_BOUNDS, IDENTIFIED_KEYS, read_identified
from hexleap.report import lab_figures as F
from hexleap.report.lab_report import write_report
from hexleap.report.paper_numbers import load_paper_numbers
from hexleap.report.trial_view import Trial

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
TOL = tolerance(load_paper_numbers())
ONE_TRIAL = """base = "{base}"

[batch]
trials = 1
seed = 2

[trial]
kind = "hurdle"
duration = 5.8
start_distance = 2.98
instruments = []
"""


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A one-trial hurdle batch's results directory (no instruments: the simulator's state),
    run past the landing. Single trials spread about the batch medians the tolerance is stated
    for (docs/sagittal_model.md gives the held-out worst cases)."""
    root = tmp_path_factory.mktemp("replay")
    path = root / "one_leap.toml"
    path.write_text(ONE_TRIAL.format(base=EXPERIMENTS / "hurdle.toml"))
    config = load_batch_config(path)
    store = ResultStore(root / "results")
    store.open(manifest(config))
    store.save(0, execute(config.spec(0)))
    store.write_table()
    return config, store


def test_a_trials_replay_reproduces_its_own_takeoffs_within_the_tolerance(stored):
    _, store = stored
    row = store.load(0, arrays=False).row
    assert not row["failed"] and row["replay_reason"] == ""
    for step in STEPS:
        for q in QUANTITIES:
            assert row[f"replay_error_{step}_{q}"] <= TOL[q], (step, q)
    # a real leap: the second step leaves the ground fast and rising
    assert row["robot_takeoff_second_vx"] > 2.0 and row["robot_takeoff_second_vz"] > 0.7
    assert row["replay_friction_first_step"] == SagittalSettings().friction_first_step


def test_the_replay_starts_from_the_robots_own_state_at_its_ticks(stored):
    _, store = stored
    out = store.load(0)
    row, a = out.row, out.arrays
    t = a["sim_time_s"]
    # step 1 at the trigger tick; step 2 at the last tick before the second touch-down
    assert row["replay_start_first_s"] == pytest.approx(row["first_touchdown_s"], abs=1e-9)
    start2 = row["replay_start_second_s"]
    assert start2 in t and row["second_touchdown_s"] - 0.002 < start2 < row["second_touchdown_s"]
    # the model's COM and its velocity start as the robot's (the stored state is the state at
    # its stamp: its COM is the COM sensor's)
    times = a["replay_time_s"]
    for t0 in (row["replay_start_first_s"], start2):
        i, j = int(np.argmin(abs(t - t0))), int(np.flatnonzero(times == t0)[0])
        assert a["replay_x"][j] == pytest.approx(a["sim_com"][i, 0], abs=1e-9)
        assert a["replay_z"][j] == pytest.approx(a["sim_com"][i, 2], abs=1e-9)
        assert a["replay_vx"][j] == pytest.approx(a["sim_vx"][i], abs=1e-9)
        assert a["replay_vz"][j] == pytest.approx(a["sim_vz"][i], abs=1e-9)
        assert a["replay_pitch"][j] == pytest.approx(a["sim_pitch"][i], abs=1e-9)
    assert set(ARRAY_KEYS) <= set(a) and np.isnan(times).sum() == 1
    # the model took off as the robot did, and stops a few ms after
    for step in STEPS:
        t_to = row[f"replay_takeoff_{step}_t"]
        assert abs(t_to - row[f"{step}_takeoff_s"]) < TOL["stance_s"]


def test_lab_replay_recomputes_the_rows_numbers_from_the_stored_state(stored, capsys):
    config, store = stored
    assert main(["lab", "replay", str(store.root), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    row = store.load(0, arrays=False).row
    assert out["trials"] == 1 and out["batch"] == config.name
    for step in STEPS:
        assert set(out[step]) == set(QUANTITIES)
        for q in QUANTITIES:  # the median of one trial: its own error, as the trial stored it
            assert out[step][q] == pytest.approx(row[f"replay_error_{step}_{q}"], abs=1e-12)
        assert out["within_tolerance"][step]
    assert out["tolerance"] == TOL
    assert out["per_trial"][0]["trial"] == 0 and "robot" in out["per_trial"][0]["first"]
    assert out["identified_on_these_trials"] == [] and out["held_out"]
    whole = out["from_trigger"]
    assert whole["trials"] + len(whole["failed"]) == 1
    assert 0 <= whole["within_tolerance"] <= whole["trials"]
    assert main(["lab", "replay", str(store.root)]) == 0
    text = capsys.readouterr().out
    assert "held out" in text and "tolerance" in text and "friction_first_step" in text


def test_the_whole_leap_from_the_trigger_is_the_first_steps_replay_run_on(stored):
    """Predicted whole from the trigger, the leap's first stance is the first step's replay
    (the same state, the same control to its take-off: the same take-off to the bit); its
    second take-off is then the model's own, compared with the robot's."""
    from hexleap.lab.model_replay import load_batch
    from hexleap.lab.replay import leap_from_trigger, run_step

    _, store = stored
    batch = load_batch(store.root)
    (leap,) = batch.trials
    whole = leap_from_trigger(batch.model, leap.inputs)
    first = run_step(batch.model, leap.inputs["first"])
    assert whole.run.flights[0].takeoff == first.run.flights[0].takeoff
    assert whole.model is not None, whole.reason
    assert whole.model["t"] > first.model["t"] + 0.05  # the second step, not a bounce
    assert set(whole.error) == set(QUANTITIES)
    # the second flight is the leap's thrust upward, looked for after the sequence's second
    # touch-down over the whole window (a touch-down's bounce leaves the floor falling)
    inp = leap.inputs["first"]
    assert whole.model["t"] - inp.t0 > inp.t_touchdown2
    assert whole.model["vz_m_s"] > 0.5
    assert whole.run.t_end >= leap.inputs["second"].t_end - 1e-9


def test_a_sequence_changed_since_the_trial_is_a_reason_not_a_wrong_replay(stored):
    config, store = stored
    out = store.load(0)
    spec = config.spec(0)
    run_config, leap, _ = leap_config(spec)
    lead = out.row["lead_tripod"]
    # the lead tripod's sequence file swapped for another leap's (the ditch's)
    ditch = str((Path(spec.base_dir) / leap.sequence).parent / "ditch.json")
    changed = replace(leap, **({"sequence": ditch} if lead == "A" else {"sequence_b": ditch}))
    scene = TRIAL_KINDS["hurdle"].build_model(spec)
    rep = replay_trial(out.row, out.arrays, run_config, changed, Path(spec.base_dir), scene)
    assert not rep.ok and "differs from the robot's" in rep.reason
    assert replay_trial(out.row, out.arrays, run_config, leap, Path(spec.base_dir), scene).ok
    # no full state stored: a reason too
    bare = {k: v for k, v in out.arrays.items() if k != "sim_qvel"}
    assert "sim_qvel" in replay_trial(out.row, bare, run_config, leap, Path(spec.base_dir),
                                      scene).reason


def test_identify_writes_values_in_bounds_with_provenance_and_flags_its_own_trials(
        stored, tmp_path, capsys, monkeypatch):
    config, store = stored
    path = tmp_path / "identified.toml"
    assert main(["lab", "identify", str(store.root), "--write", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    ident = read_identified(path)
    lo, hi = FRICTION_BOUNDS
    assert all(lo <= ident["sagittal"][k] <= hi for k in IDENTIFIED_KEYS)
    info = ident["identification"]
    spec = config.spec(0)
    assert info["batch"] == config.name and info["config_hash"] == config.config_hash
    assert info["trials"] == [{"trial": 0, "seed": spec.seed,
                               "start_distance": spec.start_distance}]
    assert set(info["residual_median"]) == set(STEPS)
    # judged on the trial it was identified on: the replay says so, loudly and in its JSON
    monkeypatch.setattr(sagittal_settings, "IDENTIFIED_FILE", path)
    assert main(["lab", "replay", str(store.root), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["identified_on_these_trials"] == [0] and not out["held_out"]
    assert main(["lab", "replay", str(store.root)]) == 0
    assert "WARNING" in capsys.readouterr().out
    assert identified_on(load_batch(store.root), info) == [0]


def test_the_reports_fig12_shows_robot_replay_and_design_with_the_tolerance(stored, tmp_path):
    _, store = stored
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no layout warning
        html, md = write_report(store.root, tmp_path / "report", filmstrip=False)
    text = md.read_text()
    assert (tmp_path / "report" / "fig12_model.png").stat().st_size > 10_000
    section = text[text.index("## Model against robot"):]
    # the replay's table beside the paper's tolerance, and the design's, each named for what
    # it is
    assert "| |model − robot| (replay) | first take-off | second take-off | paper's tolerance |" \
        in section.replace("\\|", "|")
    # the shipped trial runs the design's own sequence: no note that it ran another leap
    assert "design − robot" in section and "The design is not the leap the robot ran" \
        not in section
    assert store.load(0, arrays=False).row["model_design_is_sequence"] is True
    # the shell on the ground is reported beside cleared
    assert "shell on the ground (not part of cleared)" in text
    row = store.load(0, arrays=False).row
    assert f"{row['replay_error_second_vx_m_s']:.3f}" in section
    out = store.load(0)
    r = F.fig12_model(Trial(0, out.row, out.arrays), tmp_path / "f.png", load_paper_numbers())
    assert r["drawn"] and r["replay"] and r["design"] and r["tolerance"]


def _specs(name: str) -> set[tuple[int, float]]:
    config = load_batch_config(EXPERIMENTS / f"{name}.toml")
    return {(config.spec(i).seed, round(config.spec(i).start_distance, 9))
            for i in range(config.trials)}


def test_identification_and_judging_use_disjoint_trials():
    training, heldout = _specs("model_training"), _specs("model_heldout")
    assert len(training) >= 12 and len(heldout) >= 20
    assert not training & heldout
    assert not {s for s, _ in training} & {s for s, _ in heldout}
    # the shipped values were identified on the training batch, all of it
    info = read_identified()["identification"]
    config = load_batch_config(EXPERIMENTS / "model_training.toml")
    assert info["batch"] == "model_training" and info["config_hash"] == config.config_hash
    assert {(t["seed"], round(t["start_distance"], 9)) for t in info["trials"]} == training
    # and the overlap check finds none of the held-out trials among them, all training ones
    as_batch = lambda specs: StoredBatch(Path("."), {}, None, [  # noqa: E731
        StoredLeap(i, s, d, {}) for i, (s, d) in enumerate(sorted(specs))], [])
    assert identified_on(as_batch(heldout), info) == []
    assert len(identified_on(as_batch(training), info)) == len(training)


def test_the_shipped_identified_values_lie_in_their_bounds_and_are_the_defaults():
    data = read_identified()
    lo, hi = FRICTION_BOUNDS
    defaults = SagittalSettings()
    for key in IDENTIFIED_KEYS:
        assert lo < data["sagittal"][key] < hi  # not pinned at a bound
        assert getattr(defaults, key) == data["sagittal"][key]
    assert defaults.friction_landing == data["sagittal"]["friction_second_step"]
    # the fit's own residuals are within the tolerance (the identification is a fair fit)
    for step in STEPS:
        for q in QUANTITIES:
            assert data["identification"]["residual_median"][step][q] <= TOL[q]
    assert math.isclose(data["identification"]["bounds"][0], lo)


def test_bad_replay_and_identify_inputs_are_one_line_errors(stored, tmp_path, capsys):
    _, store = stored
    cases = [(["lab", "replay", str(tmp_path / "nothing")], "not found"),
             (["lab", "replay", str(store.root), "--variant", "bogus=1"], "bogus"),
             (["lab", "replay", str(store.root), "--variant", "leg_variant=wobbly"],
              "leg_variant"),
             (["lab", "replay", str(store.root), "--variant", "friction_first_step=9"],
              "friction_first_step"),
             (["lab", "identify", str(store.root), "--variant", "shell_contact=false",
               "--write", str(tmp_path / "x.toml")], "--variant")]
    for argv, word in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, (argv, err)
    assert not (tmp_path / "x.toml").exists()


def test_on_a_grippier_floor_the_models_friction_scales_with_the_floors(tmp_path):
    """A leap on a floor of friction 1.3: the model, its effective frictions scaled with the
    floor's (``REFERENCE_FLOOR_FRICTION``), replays both take-offs within the tolerance, and
    better than with the nominal floor's frictions unscaled (a grippier floor thrusts harder)."""
    from hexleap.model.sagittal.settings import REFERENCE_FLOOR_FRICTION
    floor = 1.3
    (tmp_path / "grip.toml").write_text(f"[ground]\nfriction = {floor}\n")
    path = tmp_path / "grip_leap.toml"
    path.write_text(ONE_TRIAL.format(base=EXPERIMENTS / "hurdle.toml").replace(
        "[batch]", f'params = "{tmp_path / "grip.toml"}"\n\n[batch]'))
    config = load_batch_config(path)
    spec = config.spec(0)
    out = execute(spec)
    run_config, leap, _ = leap_config(spec)
    assert run_config.params.ground.friction == floor
    scene = TRIAL_KINDS["hurdle"].build_model(spec)
    scaled = replay_trial(out.row, out.arrays, run_config, leap, Path(spec.base_dir), scene)
    s = SagittalSettings()
    k = REFERENCE_FLOOR_FRICTION / floor  # the nominal floor's effective frictions on this one
    unscaled = replay_trial(out.row, out.arrays, run_config, leap, Path(spec.base_dir), scene,
                            settings=replace(s, friction_first_step=s.friction_first_step * k,
                                             friction_second_step=s.friction_second_step * k))
    assert scaled.ok and unscaled.ok, (scaled.reason, unscaled.reason)

    def cost(rep):
        return sum((rep.steps[st].error[q] / TOL[q]) ** 2 for st in STEPS for q in QUANTITIES)
    for step in STEPS:
        for q in QUANTITIES:
            assert scaled.steps[step].error[q] <= TOL[q], (step, q)
    assert cost(scaled) < cost(unscaled)
