"""dm_control tasks: dm_env's conformance checks, the suite's determinism habit, and rewards and
terminations that mean what they say."""

from __future__ import annotations

import unittest

import mujoco
import numpy as np
import pytest
from dm_env import StepType, specs, test_utils

from hexleap import tasks
from hexleap.errors import HexleapError
from hexleap.params import default_params
from hexleap.tasks.hexapod import HURDLE_DISTANCE_M

SHORT_EPISODE_S = 0.1
"""Conformance episodes: 50 steps, so the end-of-episode contract is exercised too."""


class _Conformance(test_utils.EnvironmentTestMixin):
    task = ""

    def make_object_under_test(self):
        return tasks.load(self.task, seed=0, time_limit=SHORT_EPISODE_S)

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        spec = self.environment.action_spec()
        for _ in range(60):
            yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)


class RunConformance(_Conformance, unittest.TestCase):
    task = "run"


class HurdleConformance(_Conformance, unittest.TestCase):
    task = "hurdle"


@pytest.mark.parametrize("name", sorted(tasks.TASKS))
def test_specs_name_the_robots_sensors_and_bound_the_voltage(name):
    env = tasks.load(name, seed=0)
    a = env.action_spec()
    v = default_params().motor.voltage
    assert isinstance(a, specs.BoundedArray) and a.shape == (6,)
    np.testing.assert_array_equal(a.minimum, -v)
    np.testing.assert_array_equal(a.maximum, v)
    obs_spec = env.observation_spec()
    assert {k: s.shape for k, s in obs_spec.items()} == {
        "imu_gyro": (3,), "imu_accel": (3,), "hip_angles": (6,), "hip_speeds": (6,),
        "range": (1,)}
    first = env.reset()
    for key, s in obs_spec.items():
        s.validate(first.observation[key])
    assert env.control_timestep() == pytest.approx(0.002)  # 500 Hz


def _rollout(name, seed, steps=100):
    env = tasks.load(name, seed=seed)
    rng = np.random.default_rng(42)
    spec = env.action_spec()
    ts = env.reset()
    obs, rew = [np.concatenate(list(ts.observation.values()))], []
    for _ in range(steps):
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
        obs.append(np.concatenate(list(ts.observation.values())))
        rew.append(ts.reward)
    return np.array(obs), np.array(rew)


@pytest.mark.parametrize("name", sorted(tasks.TASKS))
def test_same_seed_same_trajectory(name):
    o1, r1 = _rollout(name, seed=5)
    o2, r2 = _rollout(name, seed=5)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    o3, _ = _rollout(name, seed=6, steps=0)
    assert not np.array_equal(o1[0], o3[0])  # the seed perturbs the initial hip angles


def test_run_pays_for_speed_not_for_standing():
    env = tasks.load("run", seed=0)
    env.reset()
    still = [env.step(np.zeros(6)).reward for _ in range(100)]
    assert max(still) < 0.1  # an unpowered robot settles; it does not run
    phys = env.physics
    phys.named.data.qvel["root"][0] = 1.2  # faster than the target speed, upright
    phys.forward()
    assert env.task.get_reward(phys) == pytest.approx(1.0, abs=1e-4)  # upright factor


def test_hurdle_ends_with_a_reward_once_the_shell_is_past_the_block_and_upright():
    env = tasks.load("hurdle", seed=0)
    env.reset()
    phys = env.physics
    assert phys.named.model.geom_size["hurdle"][2] * 2 == pytest.approx(0.095)  # the paper's
    assert env.step(np.zeros(6)).reward == 0.0
    phys.named.data.qpos["root"][0] = HURDLE_DISTANCE_M + 0.5  # rear edge well past the block
    phys.forward()
    ts = env.step(np.zeros(6))
    assert ts.step_type == StepType.LAST and ts.reward == 1.0 and ts.discount == 1.0


@pytest.mark.parametrize("name", sorted(tasks.TASKS))
def test_a_robot_on_its_back_ends_the_episode_with_discount_zero(name):
    env = tasks.load(name, seed=0)
    env.reset()
    phys = env.physics
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array([1.0, 0, 0]), np.pi)  # upside down
    phys.named.data.qpos["root"][3:7] = q
    phys.named.data.qpos["root"][2] = 0.3
    phys.forward()
    ts = env.step(np.zeros(6))
    assert ts.step_type == StepType.LAST and ts.discount == 0.0


def test_unknown_task_is_one_clear_error():
    with pytest.raises(HexleapError, match="unknown task 'fly'; known: run, hurdle"):
        tasks.load("fly")


def test_a_noisy_imu_is_seeded_with_the_task():
    from hexleap.sensors.imu import ImuSpec

    def first_gyro(seed):
        env = tasks.load("run", seed=seed, imu=ImuSpec())
        return [env.reset().observation["imu_gyro"]] + [
            env.step(np.zeros(6)).observation["imu_gyro"] for _ in range(5)]

    a, b = first_gyro(1), first_gyro(1)
    np.testing.assert_array_equal(a, b)
    ideal = tasks.load("run", seed=1).reset().observation["imu_gyro"]
    assert np.abs(a[0] - ideal).max() > 0  # noise and bias on top of the ideal reading
    assert np.abs(a[0] - ideal).max() < 0.05  # rad/s: datasheet-class, not garbage


def test_the_shell_touching_the_block_ends_the_hurdle_episode_as_a_failure():
    env = tasks.load("hurdle", seed=0)
    env.reset()
    phys = env.physics
    # the shell's front edge pressed 1 cm into the block's near face
    half_length = default_params().body.length / 2
    phys.named.data.qpos["root"][0] = HURDLE_DISTANCE_M - half_length + 0.01
    phys.named.data.qpos["root"][2] = 0.09  # shell from 0.065 to 0.115 m: the block is 0.095
    phys.forward()
    ts = env.step(np.zeros(6))
    assert env.task.collided
    assert ts.step_type == StepType.LAST and ts.discount == 0.0 and ts.reward == 0.0


def test_a_shell_touch_between_control_steps_is_seen_and_watching_changes_nothing():
    """The hurdle task steps its physics one at a time: the trajectory is that of one
    step(n), and a touch that is over before the control step ends still counts."""
    a, b = tasks.load("hurdle", seed=3), tasks.load("hurdle", seed=3)
    a.reset()
    b.reset()
    b.physics.watch_shell_touch(None)  # b: plain step(n)
    rng = np.random.default_rng(0)
    for _ in range(30):
        u = rng.uniform(-12, 12, 6)
        a.step(u)
        b.step(u)
    np.testing.assert_array_equal(a.physics.data.qpos, b.physics.data.qpos)
    # a touch only in a middle physics step: the shell pressed into the block, then moved away
    phys = a.physics
    phys.watch_shell_touch("hurdle")
    half_length = default_params().body.length / 2
    phys.named.data.qpos["root"][0] = HURDLE_DISTANCE_M - half_length + 0.01
    phys.named.data.qpos["root"][2] = 0.09
    phys.forward()
    phys.step(1)
    phys.named.data.qpos["root"][0] = 0.0
    phys.forward()
    assert not phys.shell_touches("hurdle")  # the last state shows nothing
    assert phys.shell_touched_since()        # but the step saw it
    assert not phys.shell_touched_since()    # and it is reported once


def test_the_tasks_forward_speed_is_the_whole_robots_com_velocity_as_in_robot_sim():
    """One accessor set: the task's physics reads the robot through RobotSim's readout, so
    forward_speed is the COM's velocity (MuJoCo's own subtree velocity of the robot), not the
    chassis frame's, and the observations are the same named sensors."""
    from hexleap.robot import constants as C
    from hexleap.sim.readout import RobotReadout

    env = tasks.load("run", seed=3)
    env.reset()
    for _ in range(60):  # running: the legs swing, so COM and chassis velocities differ
        env.step(np.full(6, 12.0))
    physics = env.physics
    m, d = physics.model.ptr, physics.data.ptr
    mujoco.mj_subtreeVel(m, d)
    com_vx = float(d.subtree_linvel[m.body(C.CHASSIS).id][0])
    chassis_vx = float(physics.named.data.qvel[C.ROOT_JOINT][0])
    assert physics.forward_speed() == pytest.approx(com_vx, abs=1e-9)
    assert abs(com_vx - chassis_vx) > 1e-4  # the two would be told apart
    robot = RobotReadout(m, d)
    assert np.array_equal(physics.hip_angles(), robot.hip_angles())
    assert physics.pitch() == robot.pitch() and physics.upright() == robot.upright()
