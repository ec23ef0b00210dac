"""The lab's hurdle trial kind on the shipped hurdle leap: the lab's observer leaves the leap's
physics bit-identical, and the shipped config, run through the batch's kind, clears."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hexleap.files import read_toml
from hexleap.lab.batch_config import TrialSpec
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.sim.leap_trial import load_leap_config, run_leap_trial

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
    plain = run_leap_trial(config, leap, base).to_dict()
    outcome = TRIAL_KINDS["hurdle"].run(_spec(config, leap))
    return plain, outcome


def test_observer_leaves_the_leap_bit_identical(both):
    plain, outcome = both
    lab = outcome.result.to_dict()
    plain.pop("wall_time_s")
    lab.pop("wall_time_s")
    assert lab == plain
    # the lab's true state is the leap's own: same COM path at every tick
    assert len(outcome.arrays["sim_time_s"]) == round(plain["duration"] / 0.002)


def test_shipped_hurdle_clears_through_the_kind(both):
    _, out = both
    row, a = out.row, out.arrays
    assert row["cleared"] is True and not row["failed"]
    # the times the report reads are in order: trigger, second touch-down, take-off, landing
    assert (row["first_touchdown_s"] < row["second_touchdown_s"] < row["takeoff_s"]
            < row["landing_s"])
    assert row["landing_s"] - row["takeoff_s"] == pytest.approx(row["second_flight_s"],
                                                                abs=0.0021)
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
    assert a["plate_force"][:, 2].max() > 6.0 * 9.81
    # the model's prediction starts at the trigger
    assert a["model_time_s"][0] == pytest.approx(row["first_touchdown_s"])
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
