"""The closed-loop simulation of the robot: 500 Hz control, physics substeps, warning checks,
and named physics accessors.

:class:`RobotSim` owns one compiled scene and its data. Every control step it asks the
controller for six voltages, runs ``substeps`` physics steps in C, and checks MuJoCo's warning
counters. Any warning (bad qacc, bad qpos/qvel, contact or constraint buffer full, bad control)
raises :class:`SimulationDiverged`: MuJoCo's auto-reset is disabled in the model, and the run
never continues from a reset or diverged state. :func:`run_trial` turns that into a failed
:class:`RunResult` (a failed-trial record) instead of an exception.

**Accessors** (the dm_control ``Physics`` way): controllers, measurements and tests read the
robot through named methods -- :meth:`RobotSim.height`, :meth:`~RobotSim.pitch`,
:meth:`~RobotSim.forward_speed`, :meth:`~RobotSim.hip_angles`, :meth:`~RobotSim.rangefinder`,
... -- which read the model's named sensors (:mod:`hexleap.robot.constants`), never ``qpos``
columns. A control step ends with ``mj_step1`` (dm_control's stepping: ``mj_step2``, then
``substeps - 1`` full steps, then ``mj_step1``; the same trajectory as ``mj_step``), so the
position and velocity sensors always describe the current state; the IMU accelerometer is
that of the last physics step. Code that edits ``data`` directly must call
:meth:`RobotSim.forward` before reading or stepping; the ``set_*`` methods do.

All model lookups by name happen once in :class:`RobotIndex`; the per-step Python work is a
few numpy operations on preallocated arrays and views.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable

import mujoco
import numpy as np

from hexleap import progress
from hexleap.control.buehler_clock import BuehlerClock, PDVoltage
from hexleap.errors import HexleapError
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.mujoco_checks import WARNING_NAMES, active_warnings

__all__ = ["RobotIndex", "RobotSim", "RunResult", "SimulationDiverged", "Trajectory",
           "WARNING_NAMES", "lowest_leg_point", "measure", "pitch", "run_trial", "upright"]


class SimulationDiverged(HexleapError):
    """MuJoCo raised a warning: the state can no longer be trusted; the trial is stopped."""

    def __init__(self, message: str, warnings: list[str], time: float) -> None:
        super().__init__(message)
        self.warnings = warnings
        self.time = time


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
            block([C.COM_POS_SENSOR]), block([C.COM_VEL_SENSOR]),
            m.body_rootid[m.geom_bodyid] == chassis,
            m.actuator_gear[motors, 0].copy())


@dataclass
class Trajectory:
    """Per control step records (arrays of length n), filled from the accessors."""

    time: np.ndarray
    root_qpos: np.ndarray  # (n, 7): chassis frame position (world) and quaternion (w first)
    com: np.ndarray  # (n, 3): the whole robot's COM (world)
    pitch: np.ndarray  # (n,) rad, positive = head down
    upright: np.ndarray  # (n,) cosine between body up and world up
    hip_angle: np.ndarray  # (n, 6)
    voltage: np.ndarray  # (n, 6)
    n_contacts: np.ndarray  # (n,)
    max_penetration: np.ndarray  # (n,) deepest contact [m]

    @classmethod
    def empty(cls, n: int) -> "Trajectory":
        return cls(np.zeros(n), np.zeros((n, 7)), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                   np.zeros((n, 6)), np.zeros((n, 6)), np.zeros(n, dtype=int), np.zeros(n))


@dataclass
class RunResult:
    """What a run measured (the ``--json`` record).

    Speed, stride, flight, pitch range and height are measured over the window from
    ``[run] measure_after`` to the end of the run; a window shorter than one gait period
    measures nothing: those fields are None, ``measured`` is false and ``note`` says why.
    """

    forward_speed: float | None
    stride_length: float | None
    min_upright: float
    duration: float
    warnings: list[str]
    failed: bool = False
    error: str = ""
    stride_period: float = 0.0
    flight_fraction: float | None = None
    strides_with_flight: float | None = None
    max_penetration: float = 0.0
    pitch_range_deg: float | None = None
    mean_height: float | None = None
    """Mean COM height [m] over the window."""
    leg_variant: str = ""
    timestep: float = 0.0
    measured: bool = False
    measure_window_s: float = 0.0
    note: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


class RobotSim:
    """One scene, one data, one controller. ``step()`` is one 500 Hz control step."""

    def __init__(self, config: ExperimentConfig, model: mujoco.MjModel | None = None) -> None:
        self.config = config
        p = config.params
        self.model = model if model is not None else compile_scene(p, config.model)
        self.data = mujoco.MjData(self.model)
        self.index = ix = RobotIndex.of(self.model)
        dt = self.model.opt.timestep
        control_dt = 1.0 / p.electronics.control_rate
        self.substeps = max(1, round(control_dt / dt))
        if abs(self.substeps * dt - control_dt) > 1e-9:
            raise HexleapError(f"timestep {dt} s does not divide the control period "
                               f"{control_dt} s")
        self.control_dt = self.substeps * dt
        self._step_dt = dt
        self.pd = PDVoltage(config.gait.kp, config.gait.kd, p.motor.voltage)
        self._warn = self.data.warning.number  # a live view of the warning counters
        sd = self.data.sensordata  # live views: no lookups, no copies in the step loop
        self._hip_q, self._hip_w = sd[ix.hip_angle], sd[ix.hip_speed]
        self._quat, self._com, self._com_vel = sd[ix.imu_quat], sd[ix.com_pos], sd[ix.com_vel]
        self._f6 = np.zeros(6)
        self.trajectory = Trajectory.empty(0)
        self.steps_done = 0
        self.reset()

    # -- state --------------------------------------------------------------------------------
    def forward(self) -> None:
        """Recompute everything derived from the state (after editing ``data`` directly)."""
        mujoco.mj_forward(self.model, self.data)

    def reset(self, seed: int | None = None) -> None:
        """Home pose with the legs at the clock's t = 0 reference, the lowest toe 1 mm up."""
        m, d = self.model, self.data
        seed = self.config.run.seed if seed is None else seed
        mujoco.mj_resetDataKeyframe(m, d, m.key(C.HOME_KEY).id)
        g = self.config.gait
        self.clock = BuehlerClock(g, self.config.run.clock_start(g.period))
        q_ref, _ = self.clock.reference(0.0)
        rng = np.random.default_rng(seed)
        noise = self.config.run.initial_noise
        self.set_hip_angles(q_ref + (rng.normal(0.0, noise, q_ref.shape) if noise else 0.0))
        self.place_on_floor(0.001)
        self._q_ref = q_ref

    def set_hip_angles(self, angles) -> None:
        """Set the six hip angles [rad] (LEGS order) and recompute the state."""
        self.data.qpos[self.index.hip_qpos] = angles
        self.forward()

    def set_root_height(self, z: float) -> None:
        """Put the chassis frame (the middle hips' midpoint) at height ``z`` [m]."""
        self.data.qpos[self.index.root_qpos + 2] = z
        self.forward()

    def set_root_pose(self, position, quat) -> None:
        """Put the chassis frame at ``position`` [m] with orientation ``quat`` (w, x, y, z)."""
        a = self.index.root_qpos
        self.data.qpos[a:a + 3] = position
        self.data.qpos[a + 3:a + 7] = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
        self.forward()

    def place_on_floor(self, clearance: float = 0.0) -> None:
        """Move the robot vertically so its lowest leg point is ``clearance`` [m] above z = 0."""
        self.set_root_height(self.root_position()[2] - (self.lowest_leg_point() - clearance))

    def lowest_leg_point(self) -> float:
        """Height [m] of the lowest vertex of any leg mesh (world)."""
        return lowest_leg_point(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    # -- named physics accessors (world frame unless noted; copies, safe to keep) -------------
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

    def check_warnings(self) -> None:
        if self._warn.any():
            names = active_warnings(self.data)
            t = self.time
            raise SimulationDiverged(
                f"MuJoCo warning {', '.join(names)} at t = {t:.4f} s: the simulation diverged "
                f"(timestep {self.model.opt.timestep} s); the trial is stopped, not reset",
                names, t)

    # -- one control step ---------------------------------------------------------------------
    def voltages(self, controller: Callable[["RobotSim"], np.ndarray] | None = None) -> np.ndarray:
        """The six hip voltages for this step (default: Buehler clock + PD)."""
        if controller is None:
            q_ref, w_ref = self.clock.reference(self.data.time)
            return self.pd(q_ref, w_ref, self._hip_q, self._hip_w)
        return controller(self)

    def step(self, controller: Callable[["RobotSim"], np.ndarray] | None = None) -> None:
        """Set the six voltages (default: Buehler clock + PD) and advance one control period."""
        self.data.ctrl[:] = self.voltages(controller)
        self.advance(self.substeps)

    def advance(self, nsteps: int, watch: Callable[[], None] | None = None) -> None:
        """``nsteps`` physics steps at the current controls, then the warning check.

        dm_control's stepping: the state ends consistent with its sensors (module docstring).
        Instruments that sample between a control step's substeps (the force plate) call this
        with a part of ``substeps``; the trajectory is the same as one ``mj_step(n)``.

        ``watch()``, if given, is called once for every new state the step passes through
        (after each intermediate ``mj_step``, whose position-stage sensors describe the state
        it started from, and after the final ``mj_step1``): an observer of events shorter
        than a control period, such as a graze of the obstacle. It must not change the state;
        the trajectory is the same with or without it (a test checks)."""
        m, d = self.model, self.data
        mujoco.mj_step2(m, d)
        if watch is None:
            if nsteps > 1:
                mujoco.mj_step(m, d, nsteps - 1)
        else:
            for _ in range(nsteps - 1):
                mujoco.mj_step(m, d)
                watch()
        mujoco.mj_step1(m, d)
        if watch is not None:
            watch()
        if self._warn.any():
            self.check_warnings()
        if progress.meter is not None:  # a long command's bar (hexleap.progress)
            progress.meter.add(nsteps * self._step_dt)

    def solve_contact_forces(self) -> None:
        """Solve the constraint forces of the current state (``efc_force``).

        A step ends with ``mj_step1``, which rebuilds the contacts but not their forces;
        ``mj_forwardSkip`` from the acceleration stage integrates nothing, and the next step
        solves the same forces again, so the trajectory is unchanged (a test checks)."""
        mujoco.mj_forwardSkip(self.model, self.data, mujoco.mjtStage.mjSTAGE_VEL, 1)

    # -- a whole run ----------------------------------------------------------------------------
    def run(self, duration: float | None = None) -> Trajectory:
        duration = self.config.run.duration if duration is None else duration
        n = int(round(duration / self.control_dt))
        d, ix = self.data, self.index
        traj = self.trajectory = Trajectory.empty(n)
        xpos = d.xpos[ix.chassis]
        for i in range(n):
            self.step()
            traj.time[i] = d.time
            traj.root_qpos[i, :3] = xpos
            traj.root_qpos[i, 3:] = self._quat
            traj.com[i] = self._com
            traj.hip_angle[i] = self._hip_q
            traj.voltage[i] = d.ctrl
            nc = d.ncon
            traj.n_contacts[i] = nc
            if nc:
                traj.max_penetration[i] = -d.contact.dist[:nc].min()
            self.steps_done = i + 1
        traj.pitch[:] = pitch(traj.root_qpos[:, 3:])
        traj.upright[:] = upright(traj.root_qpos[:, 3:])
        return traj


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


# -- measurements -------------------------------------------------------------------------------


def upright(quat: np.ndarray) -> np.ndarray:
    """Cosine between the body's up axis and world up, for quaternions (..., 4) w-first."""
    w, x, y, z = np.moveaxis(np.asarray(quat), -1, 0)
    return 1.0 - 2.0 * (x * x + y * y)


def pitch(quat: np.ndarray) -> np.ndarray:
    """Body pitch [rad] about +y (the paper's sign: positive = head down), quaternions
    (..., 4) w-first."""
    w, x, y, z = np.moveaxis(np.asarray(quat), -1, 0)
    return np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))


def measure(traj: Trajectory, n: int, config: ExperimentConfig, sim: RobotSim) -> RunResult:
    """Speed, stride, uprightness, flight and penetration over the first ``n`` records.

    Whole-run figures (min upright, max penetration) use all ``n`` records; the rest use the
    window from ``measure_after`` to the last record, which must span one gait period."""
    t = traj.time[:n]
    period = config.gait.period
    stride_period = period / 2
    end = float(t[-1]) if n else 0.0
    start = config.run.measure_after
    result = RunResult(
        forward_speed=None, stride_length=None,
        min_upright=float(traj.upright[:n].min()) if n else 1.0, duration=end, warnings=[],
        stride_period=stride_period,
        max_penetration=float(traj.max_penetration[:n].max()) if n else 0.0,
        leg_variant=config.model.leg_variant, timestep=sim.model.opt.timestep,
        measure_window_s=max(0.0, end - start))
    steady = t >= start
    if end - start < period or steady.sum() < 3:
        result.note = (f"not measured: the run ({end:.3g} s) ends before measure_after "
                       f"({start:g} s) + one gait period ({period:g} s)")
        return result
    ts, com = t[steady], traj.com[:n][steady]
    speed = float((com[-1, 0] - com[0, 0]) / (ts[-1] - ts[0]))
    airborne = traj.n_contacts[:n][steady] == 0
    k = np.floor((ts - ts[0]) / stride_period).astype(int)
    whole = k < k.max()
    with_flight = 0.0
    if whole.any():
        per = np.bincount(k[whole], weights=airborne[whole].astype(float))
        with_flight = float((per > 0).mean())
    result.forward_speed = speed
    result.stride_length = speed * stride_period
    result.flight_fraction = float(airborne.mean())
    result.strides_with_flight = with_flight
    result.pitch_range_deg = float(np.degrees(np.ptp(traj.pitch[:n][steady])))
    result.mean_height = float(com[:, 2].mean())
    result.measured = True
    return result


def run_trial(config: ExperimentConfig, duration: float | None = None) -> RunResult:
    """Run the configured experiment; a divergence gives a failed record, not an exception."""
    sim = RobotSim(config)
    try:
        traj = sim.run(duration)
        result = measure(traj, len(traj.time), config, sim)
    except SimulationDiverged as exc:
        n = sim.steps_done
        traj = sim.trajectory
        if n:  # the records up to the divergence (pitch, upright filled here)
            traj.pitch[:n] = pitch(traj.root_qpos[:n, 3:])
            traj.upright[:n] = upright(traj.root_qpos[:n, 3:])
        result = measure(traj, n, config, sim)
        result.failed, result.error, result.warnings = True, str(exc), exc.warnings
        result.duration = exc.time
    return result
