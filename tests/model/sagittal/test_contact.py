"""Contacts: a robot standing still carries m g; one step on the floor is MuJoCo's; the
obstacle's signed distance is exact (and MuJoCo's clearance); the contact solve is the
optimum of MuJoCo's dual problem."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.optimize import minimize

from hexleap.control.buehler_clock import GaitParams
from hexleap.model.sagittal import (HipReferences, Obstacle, SagittalSettings, SagittalState,
                                    Stop, build_model, simulate, table_control)
from hexleap.model.sagittal import integrator as it
from hexleap.model.sagittal.contact import N_O, clearance_at, contacts_at, solve_contacts
from hexleap.model.sagittal.from_mujoco import mujoco_state
from hexleap.model.sagittal.simulate import model_arrays
from hexleap.model.sagittal.structure import (B_ARC_HI, B_ARC_LO, B_ARC_X, B_ARC_Z, B_HAS_ARC,
                                              B_VERTEX)
from hexleap.model.sagittal.state import body_states
from hexleap.params import G
from hexleap.robot import constants as C
from hexleap.robot.builder import standing_height
from hexleap.robot.config import ModelConfig
from hexleap.robot.scenes import HURDLE, compile_obstacle_scene
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim

HOLD = GaitParams(kp=150.0, kd=1.5)
"""The standing controller of the robot's own standing tests (tests/sim/conftest.py)."""
STAND_S = 1.5
"""The robot's standing tests settle it this long."""
MODEL_STAND_S = 2.5


@pytest.fixture(scope="module")
def standing(model, params):
    dt = 1.0 / params.electronics.control_rate
    control = table_control(HipReferences.hold(0.0, 0.0, MODEL_STAND_S, dt), HOLD)
    state = SagittalState.at_rest(model, z=standing_height(params) + 0.001)
    return simulate(model, state, 0.0, control, Stop(MODEL_STAND_S))


def test_a_robot_standing_still_carries_its_weight(standing, model, params):
    """Over its last second (the robot still rocks a few mm/s on its PD-held legs) the legs'
    floor forces carry m g: the momentum balance, to the momentum it still has."""
    tr = standing.trajectory
    last = tr.t >= tr.t[-1] - 1.0
    weight = model.mass * G
    assert tr.fn[last].sum(axis=1).mean() == pytest.approx(weight, rel=1e-3)
    assert abs(tr.ft[last].sum(axis=1).mean()) < 2e-3 * weight
    assert np.abs(tr.vx[last]).max() < 0.02 and np.abs(tr.vz[last]).max() < 0.02
    assert np.abs(tr.hip[last]).max() < 0.01  # held at its reference, to the load's error
    assert tr.contact[last].all() and not tr.shell_contact.any()


def test_its_penetration_is_mujocos_order(standing, model):
    deepest = -min(c["dist"] for c in contacts_at(model, standing.final))
    sim = RobotSim(ExperimentConfig())
    sim.set_hip_angles(np.zeros(6))
    sim.place_on_floor(0.001)
    v = sim.config.params.motor.voltage
    for _ in range(int(STAND_S * 500)):
        sim.step(lambda s: np.clip(HOLD.kp * -s.hip_angles() - HOLD.kd * s.hip_speeds(), -v, v))
    d = sim.data
    mj_deepest = -d.contact.dist[:d.ncon].min()
    assert 0.0 < deepest < 1e-3 and 0.0 < mj_deepest < 1e-3
    assert 0.5 < deepest / mj_deepest < 2.0


@pytest.mark.parametrize("roll", [True, False])
def test_one_step_on_the_floor_is_mujocos(params, exact_scene, random_state, mujoco_dofs, roll):
    """A robot moving in its plane, four rim pieces pressed into the floor, sliding: the
    step's velocity change is MuJoCo's (the contacts where MuJoCo puts them: with roll each
    tread edge its own, without one for both)."""
    model = build_model(params, ModelConfig(), SagittalSettings(roll=roll))
    state = random_state(model, params, 1, symmetric=True)
    d = mujoco.MjData(exact_scene)
    d.qpos[:], d.qvel[:] = mujoco_state(model, exact_scene, state)
    volt = np.array([10.0, -5.0, 24.0, 10.0, -5.0, 24.0])
    d.ctrl[:] = volt
    mujoco.mj_forward(exact_scene, d)
    mj_points = np.sort([c.pos[0] for c in d.contact[:d.ncon]])
    d_contacts = [c for c in d.contact[:d.ncon]]
    qvel0 = d.qvel.copy()
    mujoco.mj_step(exact_scene, d)
    mj_dv = (d.qvel - qvel0)[mujoco_dofs(model, exact_scene)]
    ours = contacts_at(model, state)
    each = 1 if roll else model.settings.contacts_per_piece  # MuJoCo contacts in one of ours
    points = np.sort([c["point"][0] for c in ours for _ in range(each)])
    assert points == pytest.approx(mj_points, abs=1e-7)
    if roll:
        sides = np.sort([c["y"] for c in ours])
        assert sides == pytest.approx(np.sort([c.pos[1] for c in d_contacts]), abs=1e-9)
    q, qd = state.vectors(model)
    qd0 = qd.copy()
    it.physics_step(model_arrays(model), it.workspace(model), q, qd, volt, 0,
                    params.ground.friction, np.zeros(N_O), np.array([0.1]))
    dv = qd - qd0
    assert np.abs(dv - mj_dv).max() < 2e-3 * np.abs(mj_dv).max()
    assert np.abs(dv[:3] - mj_dv[:3]).max() < 1e-3 * np.abs(mj_dv[:3]).max()


# --- the obstacle ----------------------------------------------------------------------------
def _hull_points(model, bs, q, b, n=2000):
    """Dense points on body b's hull boundary (world): outer arc, its end edges, the chord."""
    f = model.body_f[b]
    r, c, s = model.consts[0], bs[b, 1], bs[b, 2]
    th = np.linspace(f[B_ARC_LO], f[B_ARC_HI], n)
    arc = np.column_stack([f[B_ARC_X] - r * np.sin(th), f[B_ARC_Z] - r * np.cos(th)])
    v = f[B_VERTEX:B_VERTEX + 8].reshape(4, 2)
    t = np.linspace(0, 1, n)[:, None]
    segs = [v[0] + t * (v[2] - v[0]), v[1] + t * (v[3] - v[1]), v[2] + t * (v[3] - v[2])]
    local = np.vstack([arc] + segs)
    wx = q[0] + bs[b, 3] + c * local[:, 0] + s * local[:, 1]
    wz = q[1] + bs[b, 4] - s * local[:, 0] + c * local[:, 1]
    return wx, wz


def _box_distance(x, z, ob: Obstacle):
    gx = np.maximum.reduce([ob.x - x, np.zeros_like(x), x - ob.x - ob.depth])
    gz = np.maximum.reduce([-z, np.zeros_like(z), z - ob.height])
    return np.hypot(gx, gz)


@pytest.mark.parametrize("seed", range(6))
def test_the_obstacle_distance_is_exact(params, seed):
    """Rim pieces near the hurdle in random poses: the support-function distance equals the
    distance of the densely sampled hull, to the sampling's resolution."""
    model = build_model(params, ModelConfig())
    rng = np.random.default_rng(seed)
    ob = Obstacle(x=0.5)
    state = SagittalState(0.5 - 0.2 + 0.15 * rng.uniform(), 0.16 + 0.05 * rng.uniform(),
                          rng.uniform(-0.3, 0.3), rng.uniform(-3, 3, 6),
                          rng.normal(0, 0.05, (6, 5)))
    q, qd = state.vectors(model)
    bs = body_states(model, q, qd)
    brute = min(_box_distance(*_hull_points(model, bs, q, b), ob).min()
                for b in range(1, model.nb) if model.body_i[b, B_HAS_ARC])
    ours = clearance_at(model.with_settings(shell_contact=False), state, ob)  # pieces only
    assert brute > 0.0
    assert ours == pytest.approx(brute, abs=2e-6)


def test_the_clearance_is_mujocos(params):
    """The robot's trial measures its clearance with mj_geomDistance over every robot geom;
    the model's is the same for a robot in its plane above the hurdle."""
    model = build_model(params, ModelConfig())
    ob = Obstacle(x=0.8)
    m = compile_obstacle_scene("hurdle", params, ModelConfig(), ob.x)
    d = mujoco.MjData(m)
    hurdle = m.geom(HURDLE).id
    robot = [g for g in range(m.ngeom) if m.body_rootid[m.geom_bodyid[g]] == m.body(C.CHASSIS).id
             and m.geom_contype[g]]
    rng = np.random.default_rng(3)
    for k in range(5):
        state = SagittalState(ob.x + 0.01 - 0.3 * rng.uniform(), 0.20 + 0.04 * rng.uniform(),
                              rng.uniform(-0.2, 0.2), rng.uniform(-3, 3, 6),
                              rng.normal(0, 0.02, (6, 5)))
        d.qpos[:], d.qvel[:] = mujoco_state(model, m, state)
        mujoco.mj_forward(m, d)
        mj = min(mujoco.mj_geomDistance(m, d, g, hurdle, 0.1, None) for g in robot)
        ours = clearance_at(model, state, ob)
        assert ours == pytest.approx(mj, abs=2e-5), k


def test_running_into_the_hurdle_meets_it(model, params):
    """Standing still before the hurdle, pushed toward it: the shell's front hits it, the
    clearance goes negative, the obstacle pushes back."""
    ob = Obstacle(x=0.25 + 0.005)
    z = standing_height(params) + 0.001
    state = SagittalState(0.0, z, 0.0, np.zeros(6), np.zeros((6, 5)), vx=1.0)
    dt = 1.0 / params.electronics.control_rate
    control = table_control(HipReferences.hold(0.0, 0.0, 0.2, dt), HOLD)
    run = simulate(model, state, 0.0, control, Stop(0.2), obstacle=ob)
    tr = run.trajectory
    assert run.clearance < 0.0
    assert tr.obstacle_contact.any()
    assert tr.obstacle_force[tr.obstacle_contact, 0].min() < 0.0
    assert tr.x[-1] < ob.x  # it did not pass through


# --- the contact solve ---------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
def test_the_contact_solve_finds_the_duals_optimum(seed):
    rng = np.random.default_rng(seed)
    nc, mu = 4, 0.8
    n = 2 * nc
    J = rng.normal(size=(n, 6))
    H = J @ J.T + np.diag(rng.uniform(0.05, 0.2, n))
    g = rng.normal(size=n) * 3.0
    f = np.zeros(n)
    state = np.zeros(nc, dtype=np.int64)
    res, Hr, gr = np.zeros(n), np.zeros((n, n)), np.zeros(2 * n)
    status = solve_contacts(H, g, mu, nc, f, 200, 1e-12, state, res, Hr, gr,
                            np.zeros(n, dtype=np.int64), np.zeros(n))
    assert status >= 0  # an active set was verified optimal

    def obj(x):
        return 0.5 * x @ H @ x + g @ x
    cons = [{"type": "ineq", "fun": lambda x, c=c, s=s: mu * x[2 * c] + s * x[2 * c + 1]}
            for c in range(nc) for s in (1.0, -1.0)]
    ref = minimize(obj, np.zeros(n), constraints=cons, method="SLSQP",
                   options={"ftol": 1e-14, "maxiter": 500})
    assert obj(f) <= ref.fun + 1e-9
    assert f == pytest.approx(ref.x, abs=1e-5)
    for c in range(nc):
        assert f[2 * c] >= 0.0 and abs(f[2 * c + 1]) <= mu * f[2 * c] * (1 + 1e-9) + 1e-12
