"""The body's roll: a standing tripod carries its weight balanced in roll, as MuJoCo's; free
flight keeps the roll's angular momentum; the roll's inertia and couplings are MuJoCo's; the
small-angle contacts of a rolled robot are MuJoCo's within the stated bound; the robot's roll is
read and written as its pitch is."""

from __future__ import annotations

import copy
import dataclasses
import math

import mujoco
import numpy as np
import pytest

from hexleap.control.buehler_clock import GaitParams
from hexleap.model.sagittal import (HipReferences, SagittalSettings, SagittalState, Stop,
                                    build_model, motors_off, outputs, simulate, state_from_sim,
                                    table_control)
from hexleap.model.sagittal.contact import contacts_at
from hexleap.model.sagittal.dynamics import bias_forces, mass_matrix, multiply
from hexleap.model.sagittal.from_mujoco import mujoco_state, state_from_mujoco
from hexleap.model.sagittal.state import body_states
from hexleap.model.sagittal.structure import D_DAMPING
from hexleap.params import G
from hexleap.robot import constants as C
from hexleap.robot.builder import standing_height
from hexleap.robot.config import ModelConfig
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.readout import RobotIndex
from hexleap.sim.simulation import RobotSim

HOLD = GaitParams(kp=150.0, kd=1.5)
"""The standing controller of the robot's own standing tests (tests/sim/conftest.py)."""
TRIPOD_A = np.array([0.0, math.pi, 0.0, math.pi, 0.0, math.pi])
"""Hips: front left, middle right and hind left straight down, the other tripod's legs up."""
LONE = 4
"""Tripod A's lone leg on its side: the middle right."""
STAND_S = 2.5
"""Both robots settle this long; the loads are the last second's mean."""



def _mass(model, state):
    q, qd = state.vectors(model)
    M = np.zeros(model.n_mass)
    mass_matrix(model.body_f, model.body_i, model.dof_f, model.dof_i, body_states(model, q, qd),
                np.zeros((model.nb, 4)), M)
    return M


# --- the standing tripod ------------------------------------------------------------------
def _model_tripod(params, roll: bool) -> tuple[np.ndarray, float]:
    """Each leg's floor normal force over the weight (the last second's mean) and the roll
    [deg] at the end."""
    model = build_model(params, ModelConfig(), SagittalSettings(roll=roll))
    dt = 1.0 / params.electronics.control_rate
    control = table_control(HipReferences.hold(TRIPOD_A, 0.0, STAND_S, dt), HOLD)
    state = SagittalState.at_rest(model, z=standing_height(params) + 0.001, hip=TRIPOD_A)
    tr = simulate(model, state, 0.0, control, Stop(STAND_S)).trajectory
    last = tr.t >= tr.t[-1] - 1.0
    return tr.fn[last].mean(axis=0) / (model.mass * G), float(np.degrees(tr.roll[-1]))


@pytest.fixture(scope="module")
def mujoco_tripod(params):
    """The MuJoCo robot standing on tripod A under the same hold: each leg's floor normal
    force (mj_contactForce over its geoms), the last second's mean over the weight."""
    sim = RobotSim(ExperimentConfig())
    sim.set_hip_angles(TRIPOD_A)
    sim.place_on_floor(0.001)
    m, v = sim.model, params.motor.voltage
    leg_of = {b: li for li, leg in enumerate(C.LEGS) for b in range(m.nbody)
              if m.body(b).name.startswith(C.leg_body(leg))}
    floor = m.geom(C.FLOOR).id
    f6, total, n = np.zeros(6), np.zeros(6), 0

    def hold(s):
        err = np.remainder(TRIPOD_A - s.hip_angles() + np.pi, 2 * np.pi) - np.pi
        return np.clip(HOLD.kp * err - HOLD.kd * s.hip_speeds(), -v, v)
    for k in range(int(round(STAND_S * params.electronics.control_rate))):
        sim.step(hold)
        if sim.time < STAND_S - 1.0:
            continue
        d = copy.copy(sim.data)  # the contact forces at this state
        mujoco.mj_forward(m, d)
        for j in range(d.ncon):
            c = d.contact[j]
            if floor not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == floor else c.geom1
            mujoco.mj_contactForce(m, d, j, f6)
            fz = (c.frame.reshape(3, 3).T @ f6[:3])[2] * (1.0 if c.geom1 == floor else -1.0)
            total[leg_of[m.geom_bodyid[other]]] += fz
        n += 1
    return total / n / (params.body.mass * G), math.degrees(sim.roll())


def test_a_standing_tripod_balances_in_roll_as_mujocos(params, mujoco_tripod):
    """A tripod is statically determinate: the lone leg on its side carries half the
    weight, about (its two treads' edges, 30 mm apart at 420 mm across, shift it by up to
    7 %: the robot rolls towards the lone leg, which then bears on its outer edge and the
    others on their inner ones), the front and hind legs the rest by pitch balance. The
    model's loads are MuJoCo's to 1 % of the weight, its roll to 0.1 deg; held at zero roll,
    the plane splits the load by compliance and the lone leg carries under a third."""
    ours, roll = _model_tripod(params, True)
    theirs, mj_roll = mujoco_tripod
    assert ours.sum() == pytest.approx(1.0, abs=1e-3)
    assert ours[LONE] == pytest.approx(0.5, abs=0.05)
    assert np.abs(ours - theirs).max() < 0.01, (ours, theirs)
    assert roll == pytest.approx(mj_roll, abs=0.1)
    assert np.abs(ours[[1, 3, 5]]).max() < 1e-9  # the other tripod's legs are up
    planar, _ = _model_tripod(params, False)
    assert planar.sum() == pytest.approx(1.0, abs=1e-3) and planar[LONE] < 0.35


# --- free flight --------------------------------------------------------------------------
def _undamped(params, leg: str, h: float):
    m = build_model(params, ModelConfig(leg_variant=leg, timestep=h))
    f = m.dof_f.copy()
    f[:, D_DAMPING] = 0.0
    return dataclasses.replace(m, dof_f=f)


def _roll_momentum(model, state) -> float:
    """The roll's generalised momentum (M qd)_roll: the robot's angular momentum about the
    forward axis."""
    _, qd = state.vectors(model)
    out = np.zeros(model.nv)
    multiply(model.dof_i, _mass(model, state), qd, out)
    return float(out[model.roll_dof])


def _fly(params, random_state, leg, h):
    model = _undamped(params, leg, h)
    state = dataclasses.replace(random_state(model, params, 11, z=2.0), roll=0.03,
                                roll_rate=2.0)
    run = simulate(model, state, 0.0, motors_off(), Stop(0.3))
    assert not any(run.contact_intervals.values())
    p0, p1 = _roll_momentum(model, state), _roll_momentum(model, run.final)
    return (p1 - p0) / p0, run.trajectory


@pytest.mark.parametrize("leg, h", [("rigid", 0.00025), ("flexible", 0.000125)])
def test_free_flight_keeps_the_roll_momentum(params, random_state, leg, h):
    """Motors off, no damping, the legs spinning unequally left and right: they trade roll
    momentum with the body (its roll rate swings by over 1 rad/s), which the robot keeps to
    the semi-implicit step's first order in h (nothing acts on the roll in the air: the legs'
    weights balance across the body)."""
    drift, tr = _fly(params, random_state, leg, h)
    assert abs(drift) < 1e-3
    assert tr.roll_rate.max() - tr.roll_rate.min() > 1.0


def test_the_roll_momentums_drift_is_first_order_in_the_timestep(params, random_state):
    a, _ = _fly(params, random_state, "rigid", 0.00025)
    b, _ = _fly(params, random_state, "rigid", 0.000125)
    assert a / b == pytest.approx(2.0, rel=0.15)


# --- the roll's inertia and couplings -------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
def test_the_roll_couples_to_every_dof_as_mujocos(model, params, exact_scene, random_state,
                                                  model_velocities, seed):
    """Left and right legs unlike (a tripod's swing rolls the body), roll 0: every entry of
    the mass matrix (MuJoCo's restricted to the model's motions) and the bias forces are
    MuJoCo's to round-off, the roll's own inertia excepted: constant in the model (the
    robot's with its legs straight down, to round-off), within 2 % of MuJoCo's, which
    follows the legs' pose."""
    state = random_state(model, params, 20 + seed, z=0.5)
    d = mujoco.MjData(exact_scene)
    d.qpos[:], d.qvel[:] = mujoco_state(model, exact_scene, state)
    mujoco.mj_forward(exact_scene, d)
    full = np.zeros((exact_scene.nv, exact_scene.nv))
    mujoco.mj_fullM(exact_scene, d, full)
    T = model_velocities(model, exact_scene, state)
    theirs = T.T @ full @ T
    ours = model.dense_mass(_mass(model, state))
    r = model.roll_dof
    assert ours[r, r] == pytest.approx(theirs[r, r], rel=0.02)
    assert np.abs(np.delete(ours[r], r)).max() > 1e-4  # the legs' swings roll the body
    ours[r, r] = theirs[r, r]
    assert np.abs(ours - theirs).max() <= 1e-12 * np.abs(theirs).max()
    q, qd = state.vectors(model)
    c = np.zeros(model.nv)
    bias_forces(model.body_f, model.body_i, model.dof_i, body_states(model, q, qd), G,
                np.zeros((model.nb, 3)), c)
    assert np.abs(c - T.T @ d.qfrc_bias).max() <= 1e-12 * np.abs(d.qfrc_bias).max()
    # with the legs straight down the roll's inertia is the robot's own
    rest = SagittalState.at_rest(model, z=0.5)
    d.qpos[:], d.qvel[:] = mujoco_state(model, exact_scene, rest)
    mujoco.mj_forward(exact_scene, d)
    mujoco.mj_fullM(exact_scene, d, full)
    a = RobotIndex.of(exact_scene).root_dof + 3  # body x
    assert model.dense_mass(_mass(model, rest))[r, r] == pytest.approx(full[a, a], rel=1e-9)


# --- small-angle contacts -------------------------------------------------------------------
@pytest.mark.parametrize("roll_deg", [1.0, -2.0, 3.0])
def test_a_rolled_robots_floor_contacts_are_mujocos_within_the_small_angle_bound(
        model, params, exact_scene, roll_deg):
    """The robot rolled (pitch 0, legs near straight down, every tread edge under the floor
    on the low side): each of MuJoCo's floor contacts is one of the model's, at the same
    tread edge; their depths agree to the terms the model leaves out, z (1 - cos phi) +
    y (phi - sin phi) (z the contact's depth below the roll axis, y its lateral place: 0.18
    mm at 3 deg), and their lateral places to z sin phi + y (1 - cos phi) (the lateral shift
    left out: 7 mm at 3 deg on a roll lever 0.225 m long, 3 %)."""
    phi = math.radians(roll_deg)
    hips = np.array([0.1, 0.15, 0.05, 0.1, 0.15, 0.05])  # off a near-tie of vertices
    state = SagittalState(0.0, standing_height(params) - 0.002 + abs(phi) * 0.2, 0.0, hips,
                          np.zeros((6, 5)), roll=phi)
    d = mujoco.MjData(exact_scene)
    d.qpos[:], d.qvel[:] = mujoco_state(model, exact_scene, state)
    mujoco.mj_forward(exact_scene, d)
    ours = [c for c in contacts_at(model, state) if c["kind"] == "floor_piece"]
    assert len(ours) == d.ncon > 4
    names = model.body_names
    for c in d.contact[:d.ncon]:
        body = exact_scene.body(exact_scene.geom_bodyid[c.geom2]).name
        mine = min((o for o in ours if names[o["body"]] == body),
                   key=lambda o: abs(o["point"][0] - c.pos[0]) + abs(o["y"] - c.pos[1]))
        z, y, a = state.z - c.dist, abs(mine["y"]), abs(phi)
        assert mine["dist"] == pytest.approx(
            c.dist, abs=z * (1 - math.cos(a)) + y * (a - math.sin(a)) + 1e-6)
        assert mine["y"] == pytest.approx(c.pos[1], abs=z * math.sin(a) + y * (1 - math.cos(a))
                                          + 1e-6)
        assert mine["point"][0] == pytest.approx(c.pos[0], abs=1e-6)


# --- reading and writing the robot's roll ---------------------------------------------------
def test_the_robots_roll_is_read_as_its_pitch_is(model):
    """A robot running 1.2 s (it rolls a little): the model's roll is the tilt of the
    body's lateral axis, its rate the body-x gyro, as its pitch is the forward axis' tilt
    and its rate the body-y gyro; written back to MuJoCo, a state keeps its roll."""
    sim = RobotSim(ExperimentConfig())
    sim.run(1.2)
    state = state_from_sim(model, sim)
    assert state.roll == pytest.approx(sim.roll(), abs=1e-15) and abs(state.roll) > 1e-4
    assert state.roll_rate == pytest.approx(float(sim.imu_gyro()[0]), abs=1e-15)
    out = outputs(model, state)
    assert (out["roll"], out["roll_rate"]) == (state.roll, state.roll_rate)
    held = build_model(model.params, model.config, SagittalSettings(roll=False))
    assert state_from_sim(held, sim).roll == 0.0 and outputs(held, state)["roll"] == 0.0
    moved = dataclasses.replace(state, roll=0.04, roll_rate=1.5, pitch=0.2)
    d = copy.copy(sim.data)
    d.qpos[:], d.qvel[:] = mujoco_state(model, sim.model, moved)
    back = state_from_mujoco(model, sim.model, d, match="root")
    assert back.roll == pytest.approx(0.04, abs=1e-12)
    assert back.pitch == pytest.approx(math.asin(math.cos(0.04) * math.sin(0.2)), abs=1e-12)
    assert back.roll_rate == pytest.approx(1.5 * math.cos(0.2), abs=1e-9)  # the body-x gyro
