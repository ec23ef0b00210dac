"""The sagittal robot is the MuJoCo robot in the plane: the same masses, inertias, joints and
motor, read from the same parameter set; its mass matrix, bias forces and one step's
accelerations are MuJoCo's for a robot moving in its sagittal plane."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from hexleap.config_tables import from_table
from hexleap.errors import HexleapError
from hexleap.model.sagittal import SagittalSettings, build_model
from hexleap.model.sagittal import integrator as it
from hexleap.model.sagittal.contact import N_O
from hexleap.model.sagittal.dynamics import (S_CX, S_CZ, bias_forces, factor, mass_matrix,
                                             solve)
from hexleap.model.sagittal.from_mujoco import mujoco_state
from hexleap.model.sagittal.simulate import model_arrays
from hexleap.model.sagittal.state import body_states
from hexleap.model.sagittal.structure import B_DIAG_FLOOR, B_INERTIA, B_MASS
from hexleap.robot import constants as C
from hexleap.robot.builder import robot_spec
from hexleap.robot.config import ModelConfig


def test_the_robot_has_the_parameter_sets_mass_com_and_pitch_inertia(model, params):
    assert model.mass == pytest.approx(params.body.mass, rel=1e-12)
    bs = body_states(model, np.zeros(model.nv), np.zeros(model.nv))  # legs straight down
    m = model.body_f[:, B_MASS]
    cx, cz = (m * bs[:, S_CX]).sum() / m.sum(), (m * bs[:, S_CZ]).sum() / m.sum()
    assert cx == pytest.approx(params.body.com_ahead_of_mid_hip, abs=1e-12)
    assert cz == pytest.approx(-params.body.com_below_hips, abs=1e-12)
    iyy = (model.body_f[:, B_INERTIA] + m * ((bs[:, S_CX] - cx) ** 2
                                             + (bs[:, S_CZ] - cz) ** 2)).sum()
    assert iyy == pytest.approx(params.body.pitch_inertia, rel=1e-12)


@pytest.mark.parametrize("leg, lumped, roll, nlegs, nv", [
    ("flexible", False, True, 6, 4 + 6 * 6), ("rslip", False, True, 6, 4 + 6 * 2),
    ("rigid", False, True, 6, 4 + 6), ("flexible", False, False, 6, 3 + 6 * 6),
    ("flexible", True, True, 3, 3 + 3 * 6), ("rigid", True, False, 3, 3 + 3)])
def test_every_leg_layout_and_the_lumped_pairs_weigh_the_same(params, leg, lumped, roll, nlegs,
                                                              nv):
    """The chassis' dofs: x, z, pitch and roll (no roll: held at zero, or lumped pairs)."""
    m = build_model(params, ModelConfig(leg_variant=leg),
                    SagittalSettings(lumped_pairs=lumped, roll=roll))
    assert (m.nlegs, m.nv) == (nlegs, nv)
    assert m.has_roll == (roll and not lumped)
    assert m.mass == pytest.approx(params.body.mass, rel=1e-12)


def test_the_contact_regulariser_is_mujocos_approximate_diagonal(model, params):
    mj = robot_spec(params, ModelConfig()).compile()
    cpp = model.settings.contacts_per_piece
    for b, name in enumerate(model.body_names):
        assert model.body_f[b, B_DIAG_FLOOR] == pytest.approx(
            mj.body_invweight0[mj.body(name).id, 0] / cpp, rel=1e-12)


def test_sagittal_settings_are_checked_like_every_table():
    with pytest.raises(HexleapError, match="friction_first_step"):
        from_table(SagittalSettings, {"friction_first_step": 3.0}, "sagittal")
    with pytest.raises(HexleapError, match="unknown key"):
        from_table(SagittalSettings, {"mu": 0.9}, "sagittal")
    assert from_table(SagittalSettings, {"shell_contact": False}, "sagittal").shell_contact is False


@pytest.fixture(scope="module")
def planar(model, params, exact_scene, random_state):
    """The MuJoCo robot in the air, hips and rims moving, each right leg as its left one: a
    motion in its sagittal plane."""
    state = random_state(model, params, 7, z=0.5, symmetric=True)
    d = mujoco.MjData(exact_scene)
    d.qpos[:], d.qvel[:] = mujoco_state(model, exact_scene, state)
    mujoco.mj_forward(exact_scene, d)
    return state, d


def test_mass_matrix_and_bias_forces_are_mujocos(model, exact_scene, planar, mujoco_dofs,
                                                 model_velocities):
    scene = exact_scene
    state, d = planar
    q, qd = state.vectors(model)
    bs = body_states(model, q, qd)
    M = np.zeros(model.n_mass)
    mass_matrix(model.body_f, model.body_i, model.dof_f, model.dof_i, bs,
                np.zeros((model.nb, 4)), M)
    c = np.zeros(model.nv)
    bias_forces(model.body_f, model.body_i, model.dof_i, bs, 9.81, np.zeros((model.nb, 3)), c)
    full = np.zeros((scene.nv, scene.nv))
    mujoco.mj_fullM(scene, d, full)
    T = model_velocities(model, scene, state)
    mj_m = T.T @ full @ T
    ours = model.dense_mass(M)
    r = model.roll_dof  # the roll's own inertia is constant, MuJoCo's follows the legs
    assert ours[r, r] == pytest.approx(mj_m[r, r], rel=0.02)
    ours[r, r] = mj_m[r, r]
    assert np.abs(ours - mj_m).max() <= 1e-12 * np.abs(mj_m).max()
    assert np.abs(c - T.T @ d.qfrc_bias).max() <= 1e-12 * np.abs(d.qfrc_bias).max()
    # the tree factorisation solves it
    L, dinv = np.zeros_like(M), np.zeros(model.nv)
    factor(model.dof_i, M, L, dinv)
    x = np.linspace(-1.0, 1.0, model.nv)
    y = x.copy()
    solve(model.dof_i, L, dinv, y)
    assert model.dense_mass(M) @ y == pytest.approx(x, abs=1e-9)


def test_one_step_in_flight_is_mujocos_implicitfast_step(model, exact_scene, planar, params,
                                                         mujoco_dofs):
    """Motors at voltages that clip some currents and not others, rim springs and dampers,
    armature: the velocity change of one step equals MuJoCo's."""
    state, d = planar
    scene = exact_scene
    volt = np.array([24.0, -24.0, 3.0, 24.0, -24.0, 3.0])
    d = copy.copy(d)
    d.ctrl[:] = volt
    mujoco.mj_forward(scene, d)
    assert d.ncon == 0
    qvel0 = d.qvel.copy()
    mujoco.mj_step(scene, d)
    dofs = mujoco_dofs(model, scene)
    mj_dv = (d.qvel - qvel0)[dofs]
    q, qd = state.vectors(model)
    qd0 = qd.copy()
    work = it.workspace(model, int(model.dof_i[:, 4].max()))
    it.physics_step(model_arrays(model), work, q, qd, volt, 0, 1.0, np.zeros(N_O),
                    np.array([0.1]))
    assert np.abs((qd - qd0) - mj_dv).max() <= 1e-9 * np.abs(mj_dv).max()
    # the hips clipped at the driver's limit really are
    current = (volt - params.motor.back_emf_constant * params.motor.gear_ratio
               * qd0[model.hip_dofs]) / params.motor.resistance
    assert (np.abs(current) > params.motor.current_limit).any()
    assert (np.abs(current) < params.motor.current_limit).any()


def test_the_model_names_the_robots_bodies(model):
    assert model.body_names[0] == C.CHASSIS
    assert model.body_names[1] == C.leg_body(C.LEGS[0])
    assert len(set(model.body_names)) == model.nb


def test_the_docs_settings_table_is_the_codes():
    from pathlib import Path

    from hexleap.config_tables import describe
    doc = (Path(__file__).resolve().parents[3] / "docs" / "sagittal_model.md").read_text()
    assert describe(SagittalSettings, "sagittal") in doc, "docs/sagittal_model.md is stale"
