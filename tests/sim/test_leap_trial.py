"""The autonomous hurdle leap from the shipped config (one ~6 s trial, flexible legs), and the
trial's record: every key the CLI promises, a real flight over the obstacle, the transitions in
order. Bad leap configs are one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from hexleap.control import leap_controller as lc
from hexleap.errors import HexleapError
from hexleap.lab.replay import tolerance
from hexleap.planning.robot_leap import load_robot_leap
from hexleap.report.paper_numbers import load_paper_numbers
from hexleap.sim.leap_config import LeapSettings, load_leap_config
from hexleap.sim.leap_prediction import robot_leap_record
from hexleap.sim.leap_sweep import run_sweep
from hexleap.sim.leap_trial import LeapTrial, run_leap_trial

HURDLE = "experiments/hurdle.toml"


@pytest.fixture(scope="module")
def trial():
    config, leap, base = load_leap_config(HURDLE)
    trial = LeapTrial(config, leap, base)  # what run_leap_trial does, its record kept
    trial.advance(int(round(config.run.duration / trial.sim.control_dt)))
    return trial


@pytest.fixture(scope="module")
def hurdle(trial):
    return trial.leap, trial.result(predict=True)  # as run_leap_trial (hexleap sim run)


def test_the_model_predicts_the_shipped_leap_from_its_trigger_within_the_papers_tolerance(
        hurdle):
    """The paper's method on one trial: the sagittal model started at the robot's own state
    at the trigger, under the control the robot ran, takes off at both steps as the robot
    does, within the paper's model-robot differences (Fig. 12), and at the same instants."""
    _, r = hurdle
    tol = tolerance(load_paper_numbers())
    assert not r.model_prediction["failed"]
    assert r.model_prediction["passed"]
    for step in ("first", "second"):
        robot, model = r.robot_takeoff[step], r.model_takeoff[step]
        assert abs(model["vx"] - robot["vx"]) <= tol["vx_m_s"], step
        assert abs(model["vz"] - robot["vz"]) <= tol["vz_m_s"], step
        assert abs(model["pitch_deg"] - robot["pitch_deg"]) <= tol["pitch_deg"], step
        assert abs(model["z"] - robot["z"]) <= tol["z_m"], step
        assert abs(model["t"] - robot["t"]) <= tol["stance_s"], step


def test_the_packages_robot_leap_file_is_this_trial(trial):
    """hexleap/data/robot_leap.json (what ``hexleap model two-step`` predicts) is the shipped
    config's trial: the same trigger, lead and outcome. When the shipped leap changes, this
    fails until the file is written again (``hexleap sim robot-leap
    experiments/hurdle.toml --write``)."""
    kept = load_robot_leap()
    now = robot_leap_record(trial, "")
    assert now["trigger"]["lead"] == kept["trigger"]["lead"]
    assert now["trigger"]["t"] == pytest.approx(kept["trigger"]["t"], abs=1e-9)
    assert now["sequence"]["q"] == kept["sequence"]["q"]
    assert now["gait"] == kept["gait"] and now["scene"] == kept["scene"]
    for step in ("first", "second"):
        for q in ("vx", "vz", "z"):
            assert now["robot"]["takeoff"][step][q] == pytest.approx(
                kept["robot"]["takeoff"][step][q], abs=1e-4), (step, q)


def test_a_leap_without_a_trigger_has_no_prediction(trial):
    """Before the trigger there is nothing to predict from: the record says so by an empty
    prediction, and the trial is not failed by it."""
    early = LeapTrial(trial.config, trial.leap, trial.base, model=trial.sim.model)
    early.advance(10)
    r = early.result(predict=True)
    assert early.trigger is None and r.model_takeoff == {} and r.model_prediction == {}


def test_the_shipped_leap_flies_over_the_hurdle_lands_upright_and_runs_on(hurdle):
    leap, r = hurdle
    assert not r.failed, r.error
    assert r.passed_in_flight and r.landed_upright
    assert r.second_flight_s > 0.1
    assert abs(r.landing_pitch_deg) <= 10.0
    assert r.resumed_running


def test_hurdle_cleared_from_the_shipped_config(hurdle):
    # watched at every physics step: no robot geom touched the hurdle, and the smallest signed
    # distance to it over the whole leap stayed positive
    leap, r = hurdle
    assert r.touched_obstacle == [] and r.cleared
    assert r.obstacle_clearance > 0.0


def test_regulation_brought_the_robot_to_d_j(hurdle):
    leap, r = hurdle
    # the target of the lead tripod's leap (d_j, or d_j_b for a leap that B leads)
    # (the plan's entry; closed-loop re-plans log theirs with ``replan``)
    target = lc.plan_entry(r.transitions)["d_j"]
    assert (target == leap.d_j) if r.lead_tripod == "A" else (target in (leap.d_j, leap.d_j_b))
    assert abs(r.d_j - target) <= 0.03  # the regulation's stated tolerance (docs/leap.md)


def test_the_shipped_regulation_only_shortens_and_re_plans(hurdle):
    """p_inc = 0 and replan_min_strides in the shipped config: the record says so (strides
    shortened, never beyond the nominal angle, at least one re-plan applied)."""
    leap, r = hurdle
    config, _, _ = load_leap_config(HURDLE)
    reg = r.regulation
    assert leap.p_inc == 0.0 and leap.replan_min_strides > 0
    assert reg["change"] in ("shortened", "nominal") and reg["replans"] >= 1
    nominal = config.gait.slow_angle_deg
    assert reg["planned_angle_deg"] <= nominal and reg["final_angle_deg"] <= nominal


PAPER_FIG10_D_J_STD = 0.011  # m, the paper's Sec. V: d_j over seven runs (Fig. 10)


def test_fig10_regulation_spreads_d_j_no_more_than_the_papers_robot():
    """Fig. 10 on the robot (`regulation_fig10.toml`): seven autonomous approaches from starts
    spread over 0.18 m, each regulated by the rangefinder and eqs. (15)-(19), reach the leap
    point within the paper's spread (std) of d_j. Run to just past the latest trigger: d_j
    is measured there."""
    config, leap, base = load_leap_config("experiments/regulation_fig10.toml")
    assert len(leap.sweep_starts) == 7
    assert max(leap.sweep_starts) - min(leap.sweep_starts) >= 0.18 - 1e-9
    out = run_sweep(config, leap, base, duration=5.5)
    assert all(r["d_j"] is not None for r in out["trials"])
    assert out["summary"]["d_j_std"] <= PAPER_FIG10_D_J_STD


def test_regulation_record_reads_the_controller_log():
    from hexleap.sim.leap_analysis import regulation_record
    log = [{"state": "run", "t": 0.0},
           {"state": "regulate", "t": 2.5, "lead_strides": 1, "strides": 11,
            "slow_swing_angle_deg": 55.0, "d_j": 0.38, "lead_tripod": "A"},
           {"state": "regulate", "t": 2.9, "replan": "applied", "slow_swing_angle_deg": 55.8},
           {"state": "regulate", "t": 3.2, "replan": "rejected", "correction": 0.2},
           {"state": "ordinary", "t": 4.3}]
    rec = regulation_record(log, 60.0)
    assert rec == {"strides": 11, "lead_strides": 1, "target_d_j": 0.38,
                   "planned_angle_deg": 55.0,
                   "final_angle_deg": 55.8, "change": "shortened", "replans": 1,
                   "replans_rejected": 1}
    log[1]["slow_swing_angle_deg"] = 63.0
    assert regulation_record(log[:2], 60.0)["change"] == "lengthened"
    assert regulation_record(log[:1], 60.0) == {}


def test_transitions_follow_the_state_machine(hurdle):
    _, r = hurdle
    states = [tr["state"] for tr in r.transitions]
    for s in (lc.RUN, lc.MEASURE, lc.REGULATE, lc.ORDINARY, lc.FIRST_STEP, lc.SYNC_FLIGHT,
              lc.SECOND_STEP, lc.LANDING, lc.RUNNING):
        assert s in states
    idx = [lc.STATES.index(s) for s in states]
    assert idx == sorted(idx)
    assert [tr["t"] for tr in r.transitions] == sorted(tr["t"] for tr in r.transitions)


def test_the_leaps_events_are_physics_steps_and_its_takeoffs_the_whole_robots(trial, hurdle):
    """Touch-downs and take-offs at physics-step resolution, in order; each take-off state is
    the whole robot's COM: from it the COM flies as a projectile to the next control tick
    (only gravity acts on it in the air, whatever the legs do), but for the last contact
    step's own impulse (the take-off is the last state on the ground, before its step)."""
    _, r = hurdle
    h = trial.sim.model.opt.timestep
    events = [r.first_touchdown_s, r.first_takeoff_s, r.second_touchdown_s,
              r.second_takeoff_s, r.landing_s]
    assert events == sorted(events)
    for t in events:
        assert t / h == pytest.approx(round(t / h), abs=1e-6)
    assert r.second_flight_s == pytest.approx(r.landing_s - r.second_takeoff_s)
    assert r.first_flight_s == pytest.approx(r.second_touchdown_s - r.first_takeoff_s)
    rec, g = trial.rec, 9.81
    for step in ("first", "second"):
        to = r.robot_takeoff[step]
        assert to["t"] == getattr(r, f"{step}_takeoff_s")
        i = int(np.searchsorted(rec.t, to["t"] + 1e-9))  # the tick the flight starts in
        dt = rec.t[i] - to["t"]
        assert 0.0 < dt <= trial.sim.control_dt
        assert rec.vx[i] == pytest.approx(to["vx"], abs=0.005)
        assert rec.vz[i] == pytest.approx(to["vz"] - g * dt, abs=0.005)
        assert rec.x[i] == pytest.approx(to["x"] + to["vx"] * dt, abs=2e-5)
        assert rec.z[i] == pytest.approx(to["z"] + to["vz"] * dt - g * dt * dt / 2, abs=2e-5)
    # step distances are the COM's travel between touch-downs
    x_at = lambda t: float(np.interp(t, rec.t, rec.x))  # noqa: E731
    assert r.first_step_distance == pytest.approx(
        x_at(r.second_touchdown_s) - x_at(r.first_touchdown_s), abs=1e-3)
    assert r.second_step_distance == pytest.approx(
        x_at(r.landing_s) - x_at(r.second_touchdown_s), abs=1e-3)


def test_record_has_every_promised_key(hurdle):
    _, r = hurdle
    d = r.to_dict()
    for key in ("cleared", "second_flight_s", "d_j", "first_step_distance",
                "second_step_distance", "landing_pitch_deg", "resumed_running", "transitions",
                "robot_takeoff", "model_takeoff", "model_prediction", "design_takeoff",
                "first_touchdown_s", "first_takeoff_s",
                "second_touchdown_s", "second_takeoff_s", "landing_s",
                "shell_touched_ground", "shell_ground_s", "shell_ground_phase"):
        assert key in d
    assert set(d["robot_takeoff"]) == {"first", "second"}
    json.dumps(d)


@pytest.mark.parametrize("table, word", [
    ({"scene": "wall"}, "scene"), ({"trigger": "sound"}, "trigger"),
    ({"scene": "ditch", "trigger": "range"}, "ditch"), ({"start_distance": -1.0}, "start_distance"),
    ({"d_j": 5.0}, "d_j"), ({"replan_min_strides": -1}, "replan_min_strides"),
    ({"replan_min_strides": 2.5}, "replan_min_strides"), ({"slack_strides": True}, "slack"),
    ({"p_inc": -0.1, "trigger": "range"}, "p_inc")])
def test_bad_leap_settings_are_named(table, word):
    with pytest.raises(HexleapError, match=word):
        LeapSettings(**table)


def test_cli_bad_leap_key_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[leap]\nscene = "hurdle"\nstart_distanse = 3.0\n')
    p = subprocess.run([sys.executable, "-m", "hexleap", "sim", "run", str(bad)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "start_distanse" in p.stderr and "Traceback" not in p.stderr


def test_a_trial_that_ends_before_the_leaps_trigger_is_failed_with_its_reason():
    """A 0.01 s trial tested no leap: a failed trial saying why, not a leap that did not
    clear; a robot already at the obstacle without a trigger did test it (not failed)."""
    from hexleap.sim.leap_trial import LeapTrial

    config, leap, base = load_leap_config(HURDLE)
    r = run_leap_trial(config, leap, base, duration=0.01)
    assert r.failed and not r.cleared
    assert r.error.startswith("ended at 0.01 s, before the leap's trigger"), r.error
    assert f"{leap.start_distance:.2f} m before the hurdle" in r.error

    trial = LeapTrial(config, leap, base)
    trial.move_obstacle(0.0)  # the near face under the robot: reached, never triggered
    trial.advance(5)
    untriggered = trial.result()
    assert not untriggered.failed and not untriggered.cleared
    assert untriggered.error == "the leap never started"


def test_the_leaps_feedback_at_gains_zero_measures_on_the_robot_and_changes_nothing(hurdle):
    """The IMU's detector on the shipped leap: it sees the second touch-down and take-off
    within a few ticks of the physics' own, and with gains 0 the trial is the open loop's."""
    from dataclasses import replace
    config, leap, base = load_leap_config(HURDLE)
    _, r = hurdle
    zero = replace(leap, feedback="both", feedback_landing_gain=0.0, feedback_pitch_gain=0.0)
    z = run_leap_trial(config, zero, base)
    assert z.obstacle_clearance == r.obstacle_clearance
    assert z.landing_pitch_deg == r.landing_pitch_deg and z.landing_s == r.landing_s
    seen = {tr["feedback"]: tr for tr in z.transitions if "feedback" in tr}
    assert set(seen) == {"touchdown2", "takeoff2"}, z.transitions
    t0 = r.first_touchdown_s
    assert abs(seen["touchdown2"]["tt"] - (r.second_touchdown_s - t0)) <= 0.012
    assert abs(seen["takeoff2"]["takeoff"] - (r.second_takeoff_s - t0)) <= 0.015
    assert [tr for tr in z.transitions if "feedback" not in tr] == r.transitions
