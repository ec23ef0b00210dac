"""The model replays the stances the MuJoCo robot ran, within the issue's tolerance at take-off.

The shipped hurdle trial runs on the MuJoCo robot from its leap's trigger through the first
stance, the first flight and the second stance, physics step by physics step under the trial's
own controller. At the trigger, and at the second touch-down (the first physics step with a
robot geom on the floor after the first flight: the tail strike), the robot's state is mapped
to the sagittal model (``state_from_sim``), which runs on with the same leap control (the
controller's LeapReference at the robot's ticks through the PD law). Each stance is compared
at the take-off that ends it (the last contact state before the first flight of at least 4 ms)
against the replay tolerance (the paper's model-robot differences; stance time ours): COM vx,
vz, height, pitch, and the stance time from the stance's start (the trigger; the robot's
touch-down, where the replay starts); and in the pitch rate, which decides the flight that
follows. Over the first stance, the tripod's legs share the load as the robot's do (the
robot's per leg: mj_contactForce over its geoms on the floor).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hexleap.control.leap_controller import ORDINARY
from hexleap.model.flight import MIN_FLIGHT_S
from hexleap.model.sagittal import Stop, build_model, leap_control, simulate, state_from_sim
from hexleap.robot import constants as C
from hexleap.sim.leap_config import load_leap_config
from hexleap.sim.leap_trial import LeapTrial

HURDLE = Path(__file__).resolve().parents[3] / "experiments" / "hurdle.toml"
TOLERANCE = {"vx": 0.1, "vz": 0.1, "pitch_deg": 3.0, "z": 0.01, "stance_s": 0.005}
"""The replay tolerance at take-off (|model - robot|): hexleap.lab.replay.tolerance's."""
AFTER_S = 0.005
"""Both run this long past the take-off."""
PITCH_RATE_TOLERANCE = {1: 12.0, 2: 25.0}
"""|model - robot| pitch rate at each stance's take-off [deg/s]. Over 20
held-out trials of `hexleap lab replay`: stance 1 median 2.4, all within 11.9; stance 2
median 4.9, 19 within 20.2 and one at 29.8, where the robot's own take-off pitch rate moves by
-11/+33 deg/s for 0.05 deg more or less roll at its touch-down (a touch-down of six legs and the
tail, its order decided by tenths of a millimetre). With roll held at zero the model misses by
15 and 50 (medians; on this trial by 18 and 31)."""
TRIPOD = {"A": (0, 4, 2), "B": (3, 1, 5)}
"""The lead tripod's legs (the robot's order); the second is the lone leg on its side."""


def _on_ground(trial) -> bool:
    d = trial.sim.data
    g = d.contact.geom[:d.ncon]
    return bool(len(g) and trial._is_ground[g].any())


def _takeoff(rows, h, k0=0):
    """Index of the last contact row before the first run of >= MIN_FLIGHT_S airborne rows
    from row k0, or None."""
    run = 0
    for k in range(k0, len(rows)):
        run = run + 1 if not rows[k]["on"] else 0
        if run * h >= MIN_FLIGHT_S - 1e-9:
            return k - run
    return None


@pytest.fixture(scope="module")
def replays():
    config, leap, base = load_leap_config(HURDLE)
    trial = LeapTrial(config, leap, base)
    sim, ctl = trial.sim, trial.ctl
    # the stride before the trigger, then tick by tick to the tick that triggers
    trial.advance(5000, stop=lambda c: c.state == ORDINARY)
    while True:
        snap = trial.snapshot()
        trial.advance(1)
        if trial.ctl.leap_reference is not None:
            break
    trial.restore(snap)
    ctl = trial.ctl
    model = build_model(config.params, config.model)
    h = sim.model.opt.timestep
    legs = _leg_of_body(sim.model)
    rows, starts, k = [], {}, 0
    start1 = takeoff2 = None
    while takeoff2 is None or sim.time < rows[takeoff2]["t"] + AFTER_S:
        if k % sim.substeps == 0:
            sim.data.ctrl[:] = ctl.step(sim.time, sim.hip_angles(), sim.hip_speeds(), None,
                                        False)
            if start1 is None:
                start1 = (sim.time, state_from_sim(model, sim), sim.data.ctrl.copy())
        on = _on_ground(trial)
        com, vel = sim.com_position(), sim.com_velocity()
        rows.append({"t": sim.time, "on": on, "vx": vel[0], "vz": vel[2], "z": com[2],
                     "pitch_deg": math.degrees(sim.pitch()),
                     "rate_deg_s": math.degrees(sim.pitch_rate()),
                     "fn": (_leg_loads(trial, legs) if k % sim.substeps == 0
                            and "takeoff1" not in starts else None)})
        if "takeoff1" not in starts:
            k1 = _takeoff(rows, h)
            if k1 is not None:
                starts["takeoff1"] = k1
        elif "touchdown2" not in starts and on:
            starts["touchdown2"] = len(rows) - 1
            starts["state2"] = (sim.time, state_from_sim(model, sim), sim.data.ctrl.copy())
        elif "touchdown2" in starts:
            takeoff2 = _takeoff(rows, h, starts["touchdown2"])
        sim.advance(1)
        k += 1
        assert k < 4000, "no second take-off"
    robot = {1: {**rows[starts["takeoff1"]],
                 "stance_s": rows[starts["takeoff1"]]["t"] - start1[0]},
             2: {**rows[takeoff2],
                 "stance_s": rows[takeoff2]["t"] - starts["state2"][0]}}
    out = {}
    for stance, (t0, state, volt) in ((1, start1), (2, starts["state2"])):
        t_end = robot[stance]["t"] + 0.03
        control = leap_control(ctl.leap_reference, config.gait, t0, t_end, sim.control_dt)
        run = simulate(model, state, t0, control, Stop(t_end, after_takeoff=AFTER_S),
                       stance=stance, voltage0=volt)
        out[stance] = (robot[stance], run, t0)
    loads = [r for r in rows[:starts["takeoff1"] + 1] if r["fn"] is not None]
    return {**out, "loads": (ctl.lead_tripod, loads)}


def _leg_of_body(m) -> dict[int, int]:
    return {b: leg for leg, name in enumerate(C.LEGS) for b in range(m.nbody)
            if m.body(b).name.startswith(C.leg_body(name))}


def _leg_loads(trial, legs) -> np.ndarray:
    """Each leg's floor normal force on the robot now (a copy of its data brought up to date:
    the trial's own is not touched)."""
    m = trial.sim.model
    d = copy.copy(trial.sim.data)
    mujoco.mj_forward(m, d)
    out, f6 = np.zeros(len(C.LEGS)), np.zeros(6)
    for j in range(d.ncon):
        c = d.contact[j]
        g1, g2 = c.geom1, c.geom2
        if not (trial._is_ground[g1] or trial._is_ground[g2]):
            continue
        other, sign = (g2, 1.0) if trial._is_ground[g1] else (g1, -1.0)
        leg = legs.get(int(m.geom_bodyid[other]))
        if leg is not None:
            mujoco.mj_contactForce(m, d, j, f6)
            out[leg] += sign * (c.frame.reshape(3, 3).T @ f6[:3])[2]
    return out


@pytest.mark.parametrize("stance", [1, 2])
def test_each_stance_takes_off_as_the_robots_within_the_tolerance(replays, stance):
    robot, run, t0 = replays[stance]
    take = run.takeoff(1)
    assert take is not None, "the model did not take off"
    model = {"vx": take["vx"], "vz": take["vz"], "z": take["z"],
             "pitch_deg": math.degrees(take["pitch"]), "stance_s": take["t"] - t0}
    errors = {k: abs(model[k] - robot[k]) for k in TOLERANCE}
    assert all(errors[k] <= TOLERANCE[k] for k in TOLERANCE), (errors, model, robot)
    # a real leap: the second step leaves the ground fast and rising
    if stance == 2:
        assert robot["vx"] > 2.0 and robot["vz"] > 0.7


@pytest.mark.parametrize("stance", [1, 2])
def test_each_stance_takes_off_pitching_as_the_robot(replays, stance):
    robot, run, _ = replays[stance]
    take = run.takeoff(1)
    assert take is not None, "the model did not take off"
    error = math.degrees(take["pitch_rate"]) - robot["rate_deg_s"]
    assert abs(error) <= PITCH_RATE_TOLERANCE[stance], (error, robot["rate_deg_s"])
    assert robot["rate_deg_s"] < -10.0  # it leaves the floor pitching head up


def test_the_first_stances_tripod_shares_its_load_as_the_robots(replays):
    """While the lead tripod alone carries the robot (the other's legs off the floor), its
    lone leg on one side carries about half of the tripod's load, the two on the other
    side the rest (roll balance), in the model as in the robot: each leg's share of the
    tripod's load within 0.08 of the robot's (held at zero roll the lone leg's share is
    about 0.28 against the robot's 0.5: three times that off)."""
    lead, rows = replays["loads"]
    _, run, _ = replays[1]
    tr = run.trajectory
    tripod = list(TRIPOD[lead])
    others = [leg for leg in range(6) if leg not in tripod]
    robot, model = [], []
    for r in rows:
        j = int(np.argmin(np.abs(tr.t - r["t"])))
        if abs(tr.t[j] - r["t"]) < 1e-9 and r["fn"][others].sum() == 0.0:
            robot.append(r["fn"][tripod])
            model.append(tr.fn[j, tripod])
    assert len(robot) >= 10  # 20 ms and more of the tripod alone
    robot, model = np.mean(robot, axis=0), np.mean(model, axis=0)
    robot, model = robot / robot.sum(), model / model.sum()
    assert robot[1] == pytest.approx(0.5, abs=0.05)
    assert np.abs(model - robot).max() < 0.08, (model, robot)


def test_the_second_replay_starts_on_the_floor_as_the_robot(replays):
    _, run, t0 = replays[2]
    first = min(iv[0][0] for iv in run.contact_intervals.values() if iv)
    # the robot starts on the floor; the model within a few steps (the robot rolls a little,
    # so one tread edge touches first)
    assert t0 <= first <= t0 + 0.002
    assert run.trajectory.t[0] == pytest.approx(t0)
    assert np.isfinite(run.trajectory.vx).all() and np.isfinite(run.trajectory.fn).all()
