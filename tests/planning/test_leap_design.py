"""The model-based leap design: found by search from the robot's measured running state, it
lands near level in the model, flies over the paper's obstacle, and imports no simulator."""

import subprocess
import sys

import pytest

from hexleap.params import default_params
from hexleap.planning.leap_design import (LANDING_TOLERANCE_DEG, RobotRunningState,
                                          design_knots, design_leap)

STATE = "experiments/robot_running_state.toml"


@pytest.fixture(scope="module")
def design():
    p = default_params()  # the robot of the leap experiments
    return p, design_leap(p, RobotRunningState.load(STATE))


def test_design_lands_near_level_and_clears_in_the_model(design):
    p, d = design
    assert abs(d.second.landing_pitch_deg) <= LANDING_TOLERANCE_DEG
    assert d.underside_clearance > 0
    # the second touch-down state is the first flight's, not a chosen one: the pitch there
    # is the first take-off pitch plus its rate times the flight time
    to = d.first.takeoff
    assert d.second.touchdown["pitch_rate_deg_s"] == pytest.approx(to["pitch_rate_deg_s"])
    assert d.second.touchdown["vx"] == pytest.approx(to["vx"])
    # the paper's sign: the second step starts head-up
    assert d.pitch2_deg < 0


def test_design_becomes_increasing_sequence_times(design):
    p, d = design
    k = design_knots(p, d)
    k.check()
    assert k.t_touchdown2 > k.t_release1 > 0


def test_planning_imports_neither_simulator_nor_mujoco():
    code = ("import sys, hexleap.planning.leap_design, hexleap.planning.leap_sequence; "
            "bad = [m for m in sys.modules if m == 'mujoco' or m.startswith('hexleap.sim')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
