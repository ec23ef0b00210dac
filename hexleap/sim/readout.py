"""Named reads of the robot's state, the one accessor set every consumer uses.

:class:`RobotIndex` looks the model's named elements up once; :class:`RobotReadout` reads the
robot through them -- :meth:`~RobotReadout.height`, :meth:`~RobotReadout.pitch`,
:meth:`~RobotReadout.forward_speed` (the whole robot's COM), :meth:`~RobotReadout.hip_angles`,
:meth:`~RobotReadout.rangefinder`, ... -- from the model's named sensors
(:mod:`hexleap.robot.constants`), never ``qpos`` columns, through live views of
``sensordata`` (no lookups, no copies in a step loop). The closed-loop
:class:`~hexleap.sim.simulation.RobotSim` and the dm_env task's physics
(:class:`hexleap.tasks.hexapod.HexapodPhysics`) both read the robot through it, so a name
means the same thing in both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.robot import constants as C

__all__ = ["RobotIndex", "RobotReadout", "lowest_leg_point", "pitch", "roll", "upright"]


def _sensor_block(m: mujoco.MjModel, names: list[str]) -> slice:
    """The contiguous ``sensordata`` slice of the named sensors, in the given order."""
    sensors = [m.sensor(n) for n in names]
    start = int(sensors[0].adr[0])
    at = start
    for s in sensors:
        if int(s.adr[0]) != at:
            raise HexleapError(f"sensors {names} are not contiguous in the model")
        at += int(s.dim[0])
    return slice(start, at)


@dataclass(frozen=True)
class RobotIndex:
    """Addresses of the named elements, looked up once."""

    hip_qpos: np.ndarray
    hip_dof: np.ndarray
    motors: np.ndarray
    chassis: int
    root_qpos: int
    root_dof: int
    floor: int
    hip_angle: slice
    """``sensordata`` slices, one per named sensor group (LEGS order where per leg)."""
    hip_speed: slice
    motor_torque: slice
    imu_quat: slice
    imu_gyro: slice
    imu_accel: slice
    markers: slice
    ir_range: slice
    com_pos: slice
    com_vel: slice
    ir_down_range: slice
    robot_geoms: np.ndarray
    """True for every geom of the robot (its bodies hang from the chassis)."""
    gear: np.ndarray
    """Each motor's gear ratio (actuator force -> hip torque)."""

    @classmethod
    def of(cls, m: mujoco.MjModel) -> "RobotIndex":
        joints = [m.joint(C.hip_joint(leg)).id for leg in C.LEGS]
        motors = np.array([m.actuator(C.motor(leg)).id for leg in C.LEGS])
        if not np.array_equal(motors, np.arange(len(C.LEGS))):
            raise HexleapError("the model's actuators are not the six hip motors in LEGS order")
        root = m.joint(C.ROOT_JOINT).id
        chassis = m.body(C.CHASSIS).id
        block = lambda names: _sensor_block(m, list(names))  # noqa: E731
        return cls(
            np.array([m.jnt_qposadr[j] for j in joints]),
            np.array([m.jnt_dofadr[j] for j in joints]), motors, chassis,
            int(m.jnt_qposadr[root]), int(m.jnt_dofadr[root]), m.geom(C.FLOOR).id,
            block(C.hip_angle_sensor(leg) for leg in C.LEGS),
            block(C.hip_speed_sensor(leg) for leg in C.LEGS),
            block(C.motor_torque_sensor(leg) for leg in C.LEGS),
            block([C.IMU_QUAT]), block([C.IMU_GYRO]), block([C.IMU_ACCEL]),
            block(C.marker_sensor(s) for s in C.MARKERS), block([C.IR_SENSOR]),
            block([C.COM_POS_SENSOR]), block([C.COM_VEL_SENSOR]), block([C.IR_DOWN_SENSOR]),
            m.body_rootid[m.geom_bodyid] == chassis,
            m.actuator_gear[motors, 0].copy())



class RobotReadout:
    """The robot's named accessors over one model and its data (world frame unless noted;
    every array returned is a copy, safe to keep)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 index: RobotIndex | None = None) -> None:
        self.model, self.data = model, data
        self.index = ix = index if index is not None else RobotIndex.of(model)
        sd = data.sensordata  # live views
        self._hip_q, self._hip_w = sd[ix.hip_angle], sd[ix.hip_speed]
        self._quat, self._com, self._com_vel = sd[ix.imu_quat], sd[ix.com_pos], sd[ix.com_vel]
        self._f6 = np.zeros(6)

    def lowest_leg_point(self) -> float:
        """Height [m] of the lowest vertex of any leg mesh (world)."""
        return lowest_leg_point(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def com_position(self) -> np.ndarray:
        """(x, y, z) [m] of the whole robot's centre of mass."""
        return self._com.copy()

    def com_velocity(self) -> np.ndarray:
        """(vx, vy, vz) [m/s] of the whole robot's centre of mass."""
        return self._com_vel.copy()

    def height(self) -> float:
        """COM height [m]."""
        return float(self._com[2])

    def forward_speed(self) -> float:
        """COM velocity along world x [m/s]."""
        return float(self._com_vel[0])

    def vertical_speed(self) -> float:
        """COM velocity along world z [m/s] (positive up)."""
        return float(self._com_vel[2])

    def root_position(self) -> np.ndarray:
        """(x, y, z) [m] of the chassis frame: the middle hips' midpoint."""
        return self.data.xpos[self.index.chassis].copy()

    def body_quat(self) -> np.ndarray:
        """Chassis orientation (w, x, y, z), from the IMU's frame-quaternion sensor."""
        return self._quat.copy()

    def pitch(self) -> float:
        """Body pitch [rad] about +y, the paper's sign: positive = head down."""
        w, x, y, z = self._quat.tolist()  # scalar math: numpy's per-call cost dominated here
        return math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x))))

    def pitch_rate(self) -> float:
        """Pitch rate [rad/s]: the IMU gyro about the body's y axis (positive = pitching
        head down)."""
        return float(self.data.sensordata[self.index.imu_gyro][1])

    def roll(self) -> float:
        """Body roll [rad] about its forward axis, positive = the left side up: the tilt of its
        lateral (y) axis, asin of that axis' world-z component (as :meth:`pitch` is the
        forward axis'; the z-y-x Euler roll to within 1 - cos(pitch))."""
        w, x, y, z = self._quat.tolist()
        return math.asin(min(1.0, max(-1.0, 2.0 * (w * x + y * z))))

    def roll_rate(self) -> float:
        """Roll rate [rad/s]: the IMU gyro about the body's x axis (positive = the left side
        rising)."""
        return float(self.data.sensordata[self.index.imu_gyro][0])

    def upright(self) -> float:
        """Cosine between the body's up axis and world up (1 = level)."""
        _, x, y, _ = self._quat.tolist()
        return 1.0 - 2.0 * (x * x + y * y)

    def hip_angles(self) -> np.ndarray:
        """Six hip angles [rad], LEGS order (jointpos sensors; 0 = leg straight down)."""
        return self._hip_q.copy()

    def hip_speeds(self) -> np.ndarray:
        """Six hip speeds [rad/s], LEGS order (jointvel sensors)."""
        return self._hip_w.copy()

    def motor_torques(self) -> np.ndarray:
        """Six hip torques [N m], LEGS order: the actuatorfrc sensors (motor side) x gear,
        i.e. eq. (8) with the current clip at the output shaft, of the last physics step."""
        return self.data.sensordata[self.index.motor_torque] * self.index.gear

    def imu_gyro(self) -> np.ndarray:
        """Angular velocity [rad/s] in the body frame (x forward, y left, z up)."""
        return self.data.sensordata[self.index.imu_gyro].copy()

    def imu_accel(self) -> np.ndarray:
        """Specific force [m/s^2] in the body frame (reads +9.81 z at rest), last step."""
        return self.data.sensordata[self.index.imu_accel].copy()

    def marker_positions(self) -> np.ndarray:
        """(3, 3): world positions [m] of the three motion-capture LEDs (C.MARKERS order)."""
        return self.data.sensordata[self.index.markers].reshape(3, 3).copy()

    def rangefinder(self) -> float:
        """Raw geometric distance [m] along the IR sensor's ray, as MuJoCo returns it: -1 when
        the ray hits nothing (no sensor range limit, no noise: a sensor model adds those)."""
        return float(self.data.sensordata[self.index.ir_range][0])

    def down_rangefinder(self) -> float:
        """Raw geometric distance [m] along the downward sensor's ray (``ir_down_range``),
        as :meth:`rangefinder`: -1 when the ray hits nothing."""
        return float(self.data.sensordata[self.index.ir_down_range][0])

    def solve_contact_forces(self) -> None:
        """Solve the constraint forces of the current state (``efc_force``).

        A step ends with ``mj_step1``, which rebuilds the contacts but not their forces;
        ``mj_forwardSkip`` from the acceleration stage integrates nothing, and the next step
        solves the same forces again, so the trajectory is unchanged (a test checks)."""
        mujoco.mj_forwardSkip(self.model, self.data, mujoco.mjtStage.mjSTAGE_VEL, 1)

    def contact_force_on(self, geom: int | str) -> np.ndarray:
        """Total contact force [N] (world frame) that ``geom`` (id or name, e.g. a floor patch)
        receives from the robot's geoms (``mj_contactForce`` summed over its contacts), in
        the current state (:meth:`solve_contact_forces`)."""
        m, d, ix = self.model, self.data, self.index
        g = m.geom(geom).id if isinstance(geom, str) else int(geom)
        self.solve_contact_forces()
        total = np.zeros(3)
        f6 = self._f6
        for k in range(d.ncon):
            con = d.contact[k]
            g1, g2 = con.geom1, con.geom2
            if g not in (g1, g2) or not (ix.robot_geoms[g1] or ix.robot_geoms[g2]):
                continue
            mujoco.mj_contactForce(m, d, k, f6)
            # the contact frame's rows are world axes; f6 is the force geom1 exerts on geom2
            f = con.frame.reshape(3, 3).T @ f6[:3]
            total += f if g == g2 else -f
        return total

    def ground_reaction(self) -> np.ndarray:
        """Total force [N] (world) the floor exerts on the robot (about +m g z standing)."""
        return -self.contact_force_on(self.index.floor)



def lowest_leg_point(m: mujoco.MjModel, d: mujoco.MjData) -> float:
    """Height [m] of the lowest vertex of any colliding leg mesh (world), in the pose of ``d``."""
    low = math.inf
    for g in range(m.ngeom):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_contype[g]:
            mesh = m.geom_dataid[g]
            a, n = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
            z = m.mesh_vert[a:a + n] @ d.geom_xmat[g].reshape(3, 3)[2] + d.geom_xpos[g][2]
            low = min(low, float(z.min()))
    return low


def upright(quat: np.ndarray) -> np.ndarray:
    """Cosine between the body's up axis and world up, for quaternions (..., 4) w-first."""
    w, x, y, z = np.moveaxis(np.asarray(quat), -1, 0)
    return 1.0 - 2.0 * (x * x + y * y)


def pitch(quat: np.ndarray) -> np.ndarray:
    """Body pitch [rad] about +y (the paper's sign: positive = head down), quaternions
    (..., 4) w-first."""
    w, x, y, z = np.moveaxis(np.asarray(quat), -1, 0)
    return np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))


def roll(quat: np.ndarray) -> np.ndarray:
    """Body roll [rad] (positive = the left side up; :meth:`RobotReadout.roll`: the tilt of
    its lateral axis), quaternions (..., 4) w-first."""
    w, x, y, z = np.moveaxis(np.asarray(quat), -1, 0)
    return np.arcsin(np.clip(2.0 * (w * x + y * z), -1.0, 1.0))
