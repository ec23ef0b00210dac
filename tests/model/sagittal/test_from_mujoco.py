"""The MuJoCo robot's state as a sagittal state: for a running robot the model's COM and its
velocity are the robot's (subtreecom / subtreelinvel of the chassis), its kinetic energy the
robot's sagittal one; for a robot moving in its plane the chassis origin alone gives them."""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest

from hexleap.model.sagittal import (build_model, outputs, robot_outputs, sagittal_kinetic_energy,
                                    state_from_sim)
from hexleap.model.sagittal.from_mujoco import mujoco_state, state_from_mujoco
from hexleap.model.sagittal.settings import SagittalSettings
from hexleap.model.sagittal.state import energy
from hexleap.robot.config import ModelConfig
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim

KEYS = ("x", "z", "vx", "vz")


@pytest.fixture(scope="module")
def running():
    """The robot 1.2 s into running on the default gait (it rolls and yaws a little)."""
    sim = RobotSim(ExperimentConfig())
    sim.run(1.2)
    return sim


def _planar(sim):
    """A copy of the robot's data with its roll, yaw, lateral position and their rates
    taken out (the quaternion reduced to its pitch): a motion in its sagittal plane."""
    m, d = sim.model, copy.copy(sim.data)
    a, v = sim.index.root_qpos, sim.index.root_dof
    pitch = sim.pitch()
    d.qpos[a + 1] = 0.0
    d.qpos[a + 3:a + 7] = math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0
    d.qvel[v + 1] = d.qvel[v + 3] = d.qvel[v + 5] = 0.0
    mujoco.mj_forward(m, d)
    return m, d


def test_a_running_robots_com_and_momentum_are_the_models(model, running):
    sim = running
    state = state_from_sim(model, sim)
    ours, robot = outputs(model, state), robot_outputs(sim.model, sim.data)
    for k in KEYS:
        assert ours[k] == pytest.approx(robot[k], abs=1e-6), k
    assert ours["pitch"] == pytest.approx(sim.pitch(), abs=1e-12)
    assert ours["pitch_rate"] == pytest.approx(sim.pitch_rate(), abs=1e-12)
    # the chassis origin moves by the out-of-plane part only: well under a millimetre
    root = state_from_sim(model, sim, match="root")
    assert abs(state.x - root.x) < 1e-3 and abs(state.z - root.z) < 1e-3
    assert abs(state.vx - root.vx) < 0.05 and abs(state.vz - root.vz) < 0.05


def test_its_kinetic_energy_is_the_robots_sagittal_one(model, running):
    sim = running
    ke = energy(model, state_from_sim(model, sim))["kinetic"]
    robot = sagittal_kinetic_energy(sim.model, sim.data)
    assert ke == pytest.approx(robot, rel=0.02)


def test_in_its_plane_the_chassis_origin_alone_gives_the_robots_com_and_energy(model, running):
    """Roll and yaw taken out of the running robot: the sagittal kinematics and masses
    alone reproduce MuJoCo's COM, its velocity and the kinetic energy."""
    m, d = _planar(running)
    state = state_from_mujoco(model, m, d, match="root")
    ours, robot = outputs(model, state), robot_outputs(m, d)
    for k in KEYS:
        assert ours[k] == pytest.approx(robot[k], abs=1e-6), k
    assert energy(model, state)["kinetic"] == pytest.approx(
        sagittal_kinetic_energy(m, d), rel=1e-6)


def test_a_state_goes_to_mujoco_and_back_unchanged(model, params, scene, random_state):
    state = random_state(model, params, 3, z=0.4)
    d = mujoco.MjData(scene)
    d.qpos[:], d.qvel[:] = mujoco_state(model, scene, state)
    back = state_from_mujoco(model, scene, d, match="root")
    q0, qd0 = state.vectors(model)
    q1, qd1 = back.vectors(model)
    assert q1 == pytest.approx(q0, abs=1e-12)
    assert qd1 == pytest.approx(qd0, abs=1e-12)


@pytest.mark.parametrize("leg, lumped", [("rigid", False), ("rslip", False),
                                         ("flexible", True)])
def test_other_variants_start_from_the_robots_com(params, running, leg, lumped):
    """A six-leg flexible robot's state on a rigid, rslip or lumped model: the hips (a
    pair's mean), no rim deflection where the layout differs, and the robot's COM."""
    model = build_model(params, ModelConfig(leg_variant=leg), SagittalSettings(lumped_pairs=lumped))
    sim = running
    state = state_from_sim(model, sim)
    assert state.hip.shape == (model.nlegs,)
    ours, robot = outputs(model, state), robot_outputs(sim.model, sim.data)
    for k in KEYS:
        assert ours[k] == pytest.approx(robot[k], abs=1e-6), k
    if lumped:
        hips = sim.hip_angles()
        right = hips[:3] + np.remainder(hips[3:] - hips[:3] + np.pi, 2 * np.pi) - np.pi
        assert state.hip == pytest.approx(0.5 * (hips[:3] + right), abs=1e-12)
