"""The floor read at the start, on the MuJoCo robot: running from rest at the current limit,
the rims slip and catch where the grip cannot carry the thrust, and the IMU's vertical
specific force spreads more -- on a slipperier floor, and on the same floor for a lighter
robot (less weight on the rims for the same thrust)."""

from dataclasses import replace
from pathlib import Path

import pytest

from hexleap.sim.leap_config import load_leap_config
from hexleap.sim.leap_trial import LeapTrial

HURDLE = Path(__file__).resolve().parents[2] / "experiments" / "hurdle.toml"


def _spread(friction: float, mass: float, seed: int = 0) -> float:
    config, leap, base = load_leap_config(HURDLE)
    p = config.params
    p = replace(p, ground=replace(p.ground, friction=friction),
                body=replace(p.body, mass=mass))
    config = replace(config, params=p).with_changes(run={"seed": seed})
    leap = replace(leap, grippy_accel_std=8.0, start_distance=4.0)
    trial = LeapTrial(config, leap, base)
    t_end = leap.floor_window_s[1] + 0.01
    trial.advance(int(round(t_end / trial.sim.control_dt)))
    assert trial.ctl.floor.spread is not None
    return trial.ctl.floor.spread


@pytest.fixture(scope="module")
def spreads():
    return {(f, m): _spread(f, m) for f, m in ((0.7, 6.2), (1.0, 6.2), (1.0, 5.89),
                                             (1.0, 6.51))}


def test_a_slippery_floor_spreads_the_start_more_than_the_nominal_one(spreads):
    assert spreads[(0.7, 6.2)] > spreads[(1.0, 6.2)] + 1.0, spreads


def test_a_lighter_robot_on_the_same_floor_reads_less_grip(spreads):
    """The reading is the grip against the robot's weight, not the floor alone."""
    assert spreads[(1.0, 5.89)] > spreads[(1.0, 6.2)] > spreads[(1.0, 6.51)], spreads
    assert spreads[(1.0, 5.89)] - spreads[(1.0, 6.51)] > 1.0, spreads
