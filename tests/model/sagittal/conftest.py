"""Shared pieces of the sagittal model's tests: the default model, the MuJoCo robot, a planar
MuJoCo state and the map between the two robots' dofs."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hexleap.model.sagittal import SagittalState, build_model
from hexleap.params import default_params
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene, robot_spec, standing_height
from hexleap.robot.config import ModelConfig
from hexleap.sim.readout import RobotIndex


@pytest.fixture(scope="session")
def params():
    return default_params()


@pytest.fixture(scope="session")
def model(params):
    return build_model(params, ModelConfig())


@pytest.fixture(scope="session")
def scene(params):
    """The MuJoCo robot's scene (the builder's, compiled as the checked-in files are: its
    numbers to the MJCF's 6 digits)."""
    return compile_scene(params, ModelConfig())


@pytest.fixture(scope="session")
def exact_scene(params):
    """The builder's robot compiled from its MjSpec (every number to the last bit) on the
    scene's plain floor: for comparisons at round-off."""
    return _exact_scene(params)


def _exact_scene(params, config=None):
    spec = robot_spec(params, config or ModelConfig())
    spec.worldbody.add_geom(name=C.FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    return spec.compile()


def _mujoco_dofs(model, m: mujoco.MjModel) -> np.ndarray:
    """For each sagittal dof, the MuJoCo robot's dof."""
    ix = RobotIndex.of(m)
    out = np.zeros(model.nv, dtype=int)
    out[:3] = ix.root_dof + np.array([0, 2, 4])  # x, z, pitch (body y)
    if model.has_roll:
        out[model.roll_dof] = ix.root_dof + 3  # roll (body x)
    for li, leg in enumerate(model.legs):
        out[model.hip_dofs[li]] = m.jnt_dofadr[m.joint(C.hip_joint(leg)).id]
        for k, dof in enumerate(model.rim_dofs[li]):
            out[dof] = m.jnt_dofadr[m.joint(C.rim_joint(leg, k + 1)).id]
    return out


def _model_velocities(model, m, state) -> np.ndarray:
    """T: MuJoCo's qvel of the model's unit rates in ``state`` (qvel = T qd). The model's roll
    is about the world's forward axis: in MuJoCo's root (body-frame) rates cos(pitch) of roll
    and sin(pitch) of yaw."""
    dofs = _mujoco_dofs(model, m)
    T = np.zeros((m.nv, model.nv))
    T[dofs, np.arange(model.nv)] = 1.0
    if model.has_roll:
        a = RobotIndex.of(m).root_dof
        T[:, model.roll_dof] = 0.0
        T[a + 3, model.roll_dof] = np.cos(state.pitch)
        T[a + 5, model.roll_dof] = np.sin(state.pitch)
    return T


def _random_state(model, params, seed: int, *, z: float | None = None, pitch: float = 0.05,
                 rim: float = 0.02, rim_rate: float = 2.0, symmetric: bool = False
                 ) -> SagittalState:
    """A moving state: hips anywhere, rims a little deflected; the toes about at the floor
    unless ``z`` is given. ``symmetric``: each right leg as its left one (six legs), so that
    the 3-D robot in it moves in its sagittal plane (unequal pairs roll and yaw it: their
    lateral offsets couple the hips to the roll and yaw)."""
    rng = np.random.default_rng(seed)
    nl, nh = model.nlegs, model.hinges_per_leg()
    hip, hip_w = rng.uniform(-0.6, 0.6, nl), rng.normal(0.0, 15.0, nl)
    rims, rims_w = rng.normal(0.0, rim, (nl, nh)), rng.normal(0.0, rim_rate, (nl, nh))
    if symmetric:
        for a in (hip, hip_w, rims, rims_w):
            a[3:] = a[:3]
    return SagittalState(0.3, standing_height(params) - 0.004 if z is None else z, pitch,
                         hip, rims, 0.7, -0.3, 0.8, hip_w, rims_w)


@pytest.fixture(scope="session")
def mujoco_dofs():
    """mujoco_dofs(model, m): for each sagittal dof, the MuJoCo robot's dof."""
    return _mujoco_dofs


@pytest.fixture(scope="session")
def model_velocities():
    """model_velocities(model, m, state): MuJoCo's qvel per unit model rate (a matrix)."""
    return _model_velocities


@pytest.fixture(scope="session")
def random_state():
    """random_state(model, params, seed, z=None, ...): a moving state."""
    return _random_state
