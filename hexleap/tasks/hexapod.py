"""dm_control tasks on the hexapod: ``run`` (run fast, stay upright) and ``hurdle`` (get over
the paper's 0.095 m block).

Same robot and scene as the model-based controller uses (``hexleap.robot.builder``): the
action is the six hip voltages at 500 Hz (the robot's control rate; 8 physics steps each),
bounded by the supply voltage (the motors' ``ctrlrange``, +-24 V by default). Observations are
what the robot carries: the IMU (ideal gyro and accelerometer), the hip encoders (angles,
unwrapped, and speeds) and the forward IR rangefinder (metres; -1 when it sees nothing); with
``imu=ImuSpec()`` the IMU readings carry the MPU-6000-class noise and bias.

Rewards: ``run`` pays dm_control's linear tolerance of the forward speed, 1 at and above
``RUN_SPEED_M_S``, times an uprightness factor; ``hurdle`` pays 1 once, on the step the shell's
rear edge is past the block's far face with the robot upright, and ends the episode there; the
shell touching the block ends it as a failure (a collision, not a leap). Both end (discount
0) when the robot tips over (``FALLEN_UPRIGHT``).

Episodes start like :class:`hexleap.sim.simulation.RobotSim` runs do: the home pose, legs at
the Buehler clock's t = 0 reference plus ``INITIAL_HIP_NOISE_RAD`` of seeded noise, dropped so
that the lowest leg point is 1 mm above the floor.
"""

from __future__ import annotations

import collections
import copy
import functools
import math

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards

from hexleap.control.buehler_clock import BuehlerClock, GaitParams
from hexleap.errors import HexleapError
from hexleap.robot.scenes import HURDLE as HURDLE_NAME
from hexleap.robot.scenes import HURDLE_DEPTH_M, compile_obstacle_scene
from hexleap.params import RobotParams, default_params
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene
from hexleap.robot.config import ModelConfig
from hexleap.sensors.imu import Imu, ImuSpec
from hexleap.sim.readout import RobotReadout

CONTROL_TIMESTEP_S = 0.002
"""One action per 500 Hz control period (paper: 500 Hz sbRIO)."""
RUN_TIME_LIMIT_S = 10.0
HURDLE_TIME_LIMIT_S = 6.0
RUN_SPEED_M_S = 1.0
"""Forward speed that earns the full ``run`` reward [m/s] (RHex-class running; ours)."""
HURDLE_DISTANCE_M = 1.0
"""Distance from the start (chassis origin) to the block's near face [m] (ours)."""
FALLEN_UPRIGHT = 0.0
"""The episode ends when the body's up axis is this far from vertical (cosine: 90 deg)."""
INITIAL_HIP_NOISE_RAD = 0.02
"""Std of the seeded perturbation of the initial hip angles [rad]."""
START_CLEARANCE_M = 0.001
"""The lowest leg point starts this far above the floor [m] (as RobotSim.reset)."""


class HexapodPhysics(dm_mujoco.Physics):
    """Physics with the robot's named sensors and state as accessors.

    A control step's physics steps are taken one at a time so that a shell touch shorter
    than the control period is not missed (:meth:`shell_touched_since`); the trajectory is
    that of one ``step(n)``."""

    _watched: str | None = None
    _touched = False

    def step(self, nstep: int = 1) -> None:
        if self._watched is None:
            super().step(nstep)
            return
        for _ in range(nstep):
            super().step(1)
            if not self._touched and self.shell_touches(self._watched):
                self._touched = True

    def watch_shell_touch(self, geom: str | None) -> None:
        """Watch the shell's contacts with ``geom`` at every physics step (None: stop)."""
        self._watched, self._touched = geom, False

    def shell_touched_since(self) -> bool:
        """Whether the shell touched the watched geom since the last call (then reset)."""
        touched, self._touched = self._touched, False
        return touched or (self._watched is not None and self.shell_touches(self._watched))

    def readout(self) -> RobotReadout:
        """The robot's named accessors (:class:`~hexleap.sim.readout.RobotReadout`, the ones
        :class:`~hexleap.sim.simulation.RobotSim` has) over this physics' model and data."""
        m, d = self.model.ptr, self.data.ptr
        r = self.__dict__.get("_readout")
        if r is None or r.model is not m or r.data is not d:
            r = self.__dict__["_readout"] = RobotReadout(m, d)
        return r

    def hip_angles(self) -> np.ndarray:
        return self.readout().hip_angles()

    def hip_speeds(self) -> np.ndarray:
        return self.readout().hip_speeds()

    def imu_gyro(self) -> np.ndarray:
        return self.readout().imu_gyro()

    def imu_accel(self) -> np.ndarray:
        return self.readout().imu_accel()

    def rangefinder(self) -> np.ndarray:
        """The IR ray's raw distance [m] (-1: nothing hit), as a one-element observation."""
        return np.array([self.readout().rangefinder()])

    def body_position(self) -> np.ndarray:
        return self.readout().root_position()

    def com_position(self) -> np.ndarray:
        return self.readout().com_position()

    def forward_speed(self) -> float:
        """The whole robot's COM velocity along world x [m/s] (RobotSim's)."""
        return self.readout().forward_speed()

    def upright(self) -> float:
        """Cosine between the body's up axis and world up (RobotSim's)."""
        return self.readout().upright()

    def pitch(self) -> float:
        """Body pitch [rad], positive = head down (the paper's sign; RobotSim's)."""
        return self.readout().pitch()

    def shell_rear_x(self) -> float:
        """World x of the shell's rear edge midpoint [m]."""
        m, d = self.model, self.data
        g = m.name2id(C.CHASSIS_GEOM, "geom")
        return float(d.geom_xpos[g][0] - d.geom_xmat[g].reshape(3, 3)[0, 0] * m.geom_size[g][0])

    def shell_touches(self, geom: str) -> bool:
        """Whether the shell is in contact with the named geom now."""
        m, d = self.model, self.data
        a, b = m.name2id(C.CHASSIS_GEOM, "geom"), m.name2id(geom, "geom")
        n = d.ncon
        g1, g2 = d.contact.geom1[:n], d.contact.geom2[:n]
        return bool((((g1 == a) & (g2 == b)) | ((g1 == b) & (g2 == a))).any())

    def lowest_leg_point(self) -> float:
        """Lowest vertex of any colliding leg mesh, world z [m]."""
        return self.readout().lowest_leg_point()


class _HexapodTask(base.Task):
    """Shared start, observations and fall check."""

    def __init__(self, params: RobotParams, gait: GaitParams, random=None,
                 imu: ImuSpec | None = None) -> None:
        super().__init__(random=random)
        self._params = params
        self._q0 = BuehlerClock(gait).reference(0.0)[0]
        self._imu_spec = imu
        self._imu: Imu | None = None

    def initialize_episode(self, physics: HexapodPhysics) -> None:
        m, d = physics.model, physics.data
        mujoco.mj_resetDataKeyframe(m.ptr, d.ptr, m.name2id("home", "key"))
        hips = [m.jnt_qposadr[m.name2id(C.hip_joint(leg), "joint")] for leg in C.LEGS]
        d.qpos[hips] = self._q0 + self.random.normal(0.0, INITIAL_HIP_NOISE_RAD, len(hips))
        physics.forward()
        d.qpos[2] -= physics.lowest_leg_point() - START_CLEARANCE_M
        physics.forward()
        if self._imu_spec is not None:  # a new bias each episode, from the task's seed
            self._imu = Imu(self._imu_spec, np.random.default_rng(self.random.randint(2 ** 31)))
        super().initialize_episode(physics)

    def get_observation(self, physics: HexapodPhysics) -> collections.OrderedDict:
        obs = collections.OrderedDict()
        gyro, accel = physics.imu_gyro(), physics.imu_accel()
        if self._imu is not None:
            gyro, accel = self._imu.measure(gyro, accel)
        obs["imu_gyro"] = gyro
        obs["imu_accel"] = accel
        obs["hip_angles"] = physics.hip_angles()
        obs["hip_speeds"] = physics.hip_speeds()
        obs["range"] = physics.rangefinder()
        return obs

    def fallen(self, physics: HexapodPhysics) -> bool:
        return physics.upright() < FALLEN_UPRIGHT

    def get_termination(self, physics: HexapodPhysics):
        if self.fallen(physics):
            return 0.0
        return None


class Run(_HexapodTask):
    """Run forward as fast as ``RUN_SPEED_M_S``, upright."""

    def get_reward(self, physics: HexapodPhysics) -> float:
        speed = rewards.tolerance(physics.forward_speed(), bounds=(RUN_SPEED_M_S, math.inf),
                                  margin=RUN_SPEED_M_S, value_at_margin=0, sigmoid="linear")
        return float(speed * (1.0 + max(physics.upright(), 0.0)) / 2.0)


class Hurdle(_HexapodTask):
    """Get the whole shell over and past the block, upright, without the shell touching it.

    The shell rule is what makes it a leap: the running gait alone gets the robot over the
    0.095 m block by climbing it, dragging the shell across its edge (tests/tasks)."""

    def __init__(self, params, gait, far_face_x: float, random=None, imu=None) -> None:
        super().__init__(params, gait, random=random, imu=imu)
        self.far_face_x = far_face_x
        self.collided = False

    def initialize_episode(self, physics: HexapodPhysics) -> None:
        self.collided = False
        physics.watch_shell_touch(HURDLE_NAME)
        super().initialize_episode(physics)

    def after_step(self, physics: HexapodPhysics) -> None:
        # every physics step of the control step, not only its last state
        self.collided = physics.shell_touched_since() or self.collided

    def cleared(self, physics: HexapodPhysics) -> bool:
        return (not self.collided and physics.shell_rear_x() > self.far_face_x
                and physics.upright() > 0.5)

    def get_reward(self, physics: HexapodPhysics) -> float:
        return 1.0 if self.cleared(physics) else 0.0

    def get_termination(self, physics: HexapodPhysics):
        if self.cleared(physics):
            return 1.0
        if self.collided:
            return 0.0
        return super().get_termination(physics)


@functools.lru_cache(maxsize=8)
def _scene(kind: str, params: RobotParams, config: ModelConfig) -> mujoco.MjModel:
    """Compiled once per (task, robot): compiling is 0.3 s, copying 3 ms."""
    if kind == "hurdle":
        return compile_obstacle_scene("hurdle", params, config, HURDLE_DISTANCE_M)
    return compile_scene(params, config)


def _physics(kind: str, params: RobotParams, config: ModelConfig) -> HexapodPhysics:
    # every environment its own copy: nothing one does to its model reaches another
    return HexapodPhysics.from_model(wrapper.MjModel(copy.copy(_scene(kind, params, config))))


def _run(params: RobotParams, config: ModelConfig, gait: GaitParams, seed, imu, **env_kwargs):
    physics = _physics("run", params, config)
    env_kwargs.setdefault("time_limit", RUN_TIME_LIMIT_S)
    return control.Environment(physics, Run(params, gait, random=seed, imu=imu),
                               control_timestep=CONTROL_TIMESTEP_S, **env_kwargs)


def _hurdle(params: RobotParams, config: ModelConfig, gait: GaitParams, seed, imu,
            **env_kwargs):
    physics = _physics("hurdle", params, config)
    env_kwargs.setdefault("time_limit", HURDLE_TIME_LIMIT_S)
    task = Hurdle(params, gait, far_face_x=HURDLE_DISTANCE_M + HURDLE_DEPTH_M, random=seed,
                  imu=imu)
    return control.Environment(physics, task, control_timestep=CONTROL_TIMESTEP_S, **env_kwargs)


TASKS = {"run": _run, "hurdle": _hurdle}


def load(name: str, seed: int | None = None, params: RobotParams | None = None,
         model_config: ModelConfig | None = None, gait: GaitParams | None = None,
         imu: ImuSpec | None = None, **environment_kwargs) -> control.Environment:
    """The task ``name`` (``run`` or ``hurdle``) as a ``dm_env.Environment``; ``seed`` seeds
    the episodes' initial perturbations (same seed: same trajectory for the same actions).
    ``imu``: observe a noisy, biased IMU (:mod:`hexleap.sensors.imu`) instead of the ideal
    one. ``environment_kwargs`` go to ``control.Environment`` (e.g. ``time_limit``)."""
    if name not in TASKS:
        raise HexleapError(f"unknown task {name!r}; known: {', '.join(TASKS)}")
    return TASKS[name](params or default_params(), model_config or ModelConfig(),
                       gait or GaitParams(), seed, imu, **environment_kwargs)
