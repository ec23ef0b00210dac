"""The model-based leap design: found by search from the robot's measured running state, it
lands near level in the model, flies over the paper's obstacle, and imports no simulator."""

import subprocess
import sys

import pytest

from hexleap.params import default_params
from hexleap.planning.leap_design import (LANDING_TOLERANCE_DEG, RobotRunningState,
                                          design_knots, design_leap)

STATE = "hexleap/data/robot_running_state.toml"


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


def test_the_design_clears_the_configured_hurdle(design):
    """A lower hurdle ([scene] hurdle_height) leaves the same leap best, 1 cm more clear."""
    p, d = design
    low = design_leap(p, RobotRunningState.load(STATE), v1_grid=(d.v1,), z2_grid=(d.z2,),
                      obstacle_height=0.085)
    assert (low.v1, low.z2) == (d.v1, d.z2)
    assert low.underside_clearance == pytest.approx(d.underside_clearance + 0.01)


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


SHIPPED = "experiments/sequences/hurdle_model_design.json"


def _check_grf_is_the_momentum_change(design: dict, mass: float) -> None:
    """Each step's recorded GRF series: by the body's equations of motion its vertical time
    integral over the stance is m (vz_takeoff - vz_touchdown) + m g T and its fore-aft one
    m (vx_takeoff - vx_touchdown), of the step's own touch-down and take-off states."""
    import numpy as np

    from hexleap.params import G

    for name, legs in (("first", 1), ("second", 2)):
        step = design[name]
        grf = step["grf"]
        t = np.array(grf["t"])
        td, to = step["touchdown"], step["takeoff"]
        assert t[0] == 0.0 and t[-1] == pytest.approx(to["t"], abs=1e-6)  # the whole stance
        assert np.all(np.diff(t) >= 0)
        fz, fx = np.array(grf["vertical"]), np.array(grf["fore_aft"])
        want_z = mass * (to["vz"] - td["vz"]) + mass * G * to["t"]
        want_x = mass * (to["vx"] - td["vx"])
        # the touch-down impact's impulse (physical mode: held legs meet the ground) and the
        # force's time integral; tolerance: trapezoids over the RK4 samples (2e-4 s) of a
        # force with kinks at events
        jz, jx = grf["touchdown_impulse"]["vertical"], grf["touchdown_impulse"]["fore_aft"]
        assert jz >= 0.0
        assert np.trapezoid(fz, t) + jz == pytest.approx(want_z, rel=2e-3)
        assert np.trapezoid(fx, t) + jx == pytest.approx(want_x, abs=2e-3 * mass * G * to["t"])
        # the whole robot's force is its model legs' sum; the second step's legs stand for
        # two real legs each (all six on the ground)
        assert grf["legs_per_model_leg"] == legs
        per_leg = sum(np.array(leg["vertical"]) for leg in grf["legs"].values())
        assert np.allclose(per_leg, fz, atol=2e-3)
        # the ground only pushes
        assert fz.min() > -1e-3


def test_design_records_each_steps_ground_reaction_force(design):
    p, d = design
    _check_grf_is_the_momentum_change(d.to_dict(), p.body.mass)


def test_shipped_design_file_records_each_steps_forces():
    import json

    p = default_params()
    shipped = json.loads(open(SHIPPED).read())
    _check_grf_is_the_momentum_change(shipped, p.body.mass)


def test_shipped_design_file_is_what_the_planner_designs_today(design):
    """A stale design file (made with an older model) fails here: re-run
    ``hexleap plan leap --out experiments/sequences/hurdle_model_design.json``."""
    import json

    _, d = design
    shipped = json.loads(open(SHIPPED).read())
    assert (shipped["v1"], shipped["z2"]) == (d.v1, d.z2)
    for name in ("first", "second"):
        for key in ("vx", "vz", "z"):
            assert shipped[name]["takeoff"][key] == pytest.approx(
                getattr(d, name).takeoff[key], abs=1e-3), (name, key)


def test_plan_leap_reports_the_second_touchdown_impulse(capsys):
    """The planner's second step starts with the legs held: the ground's impulse at touch-down
    is in the JSON (pushing up) and named in the text."""
    import json

    from hexleap.cli import main
    from pathlib import Path
    state = str(Path(__file__).resolve().parents[2] / "hexleap" / "data"
                / "robot_running_state.toml")
    assert main(["plan", "leap", "--running-state", state, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    jump = out["second"]["touchdown_impulse"]
    assert jump["vertical"] > 0.0 and out["first"]["touchdown_impulse"]["vertical"] == 0.0
    assert main(["plan", "leap", "--running-state", state]) == 0
    assert "second touch-down: the legs arrive held" in capsys.readouterr().out
