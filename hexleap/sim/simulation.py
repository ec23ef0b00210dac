"""The closed-loop simulation of the robot: 500 Hz control, physics substeps, warning checks.

:class:`RobotSim` owns one compiled scene and its data. Every control step it reads the hip
angles and speeds, asks the controller for six voltages, runs ``substeps`` physics steps in one
``mujoco.mj_step`` call (C), and checks MuJoCo's warning counters. Any warning (bad qacc,
bad qpos/qvel, contact or constraint buffer full, bad control) raises
:class:`SimulationDiverged`: MuJoCo's auto-reset is disabled in the model, and the run never
continues from a reset or diverged state. :func:`run_trial` turns that into a failed
:class:`RunResult` (a failed-trial record) instead of an exception.

All model lookups by name happen once in :class:`RobotIndex`; the per-step Python work is a
few numpy operations on preallocated arrays.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Callable

import mujoco
import numpy as np

from hexleap.control.buehler_clock import BuehlerClock, PDVoltage
from hexleap.errors import HexleapError
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene
from hexleap.sim.config import ExperimentConfig

WARNING_NAMES = tuple(mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING))


class SimulationDiverged(HexleapError):
    """MuJoCo raised a warning: the state can no longer be trusted; the trial is stopped."""

    def __init__(self, message: str, warnings: list[str], time: float) -> None:
        super().__init__(message)
        self.warnings = warnings
        self.time = time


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

    @classmethod
    def of(cls, m: mujoco.MjModel) -> "RobotIndex":
        joints = [m.joint(C.hip_joint(leg)).id for leg in C.LEGS]
        motors = np.array([m.actuator(C.motor(leg)).id for leg in C.LEGS])
        if not np.array_equal(motors, np.arange(len(C.LEGS))):
            raise HexleapError("the model's actuators are not the six hip motors in LEGS order")
        root = m.joint(C.ROOT_JOINT).id
        return cls(np.array([m.jnt_qposadr[j] for j in joints]),
                   np.array([m.jnt_dofadr[j] for j in joints]), motors,
                   m.body(C.CHASSIS).id, int(m.jnt_qposadr[root]), int(m.jnt_dofadr[root]),
                   m.geom(C.FLOOR).id)


@dataclass
class Trajectory:
    """Per control step records (arrays of length n)."""

    time: np.ndarray
    root_qpos: np.ndarray  # (n, 7): chassis position and quaternion
    hip_angle: np.ndarray  # (n, 6)
    voltage: np.ndarray  # (n, 6)
    n_contacts: np.ndarray  # (n,)
    max_penetration: np.ndarray  # (n,) deepest contact [m]


@dataclass
class RunResult:
    """What a run measured (the ``--json`` record)."""

    forward_speed: float
    stride_length: float
    min_upright: float
    duration: float
    warnings: list[str]
    failed: bool = False
    error: str = ""
    stride_period: float = 0.0
    flight_fraction: float = 0.0
    strides_with_flight: float = 0.0
    max_penetration: float = 0.0
    pitch_range_deg: float = 0.0
    mean_height: float = 0.0
    leg_variant: str = ""
    timestep: float = 0.0
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


class RobotSim:
    """One scene, one data, one controller. ``step()`` is one 500 Hz control step."""

    def __init__(self, config: ExperimentConfig, model: mujoco.MjModel | None = None) -> None:
        self.config = config
        p = config.params
        self.model = model if model is not None else compile_scene(p, config.model)
        self.data = mujoco.MjData(self.model)
        self.index = RobotIndex.of(self.model)
        dt = self.model.opt.timestep
        control_dt = 1.0 / p.electronics.control_rate
        self.substeps = max(1, round(control_dt / dt))
        if abs(self.substeps * dt - control_dt) > 1e-9:
            raise HexleapError(f"timestep {dt} s does not divide the control period "
                               f"{control_dt} s")
        self.control_dt = self.substeps * dt
        self.pd = PDVoltage(config.gait.kp, config.gait.kd, p.motor.voltage)
        self._warn = self.data.warning.number  # a live view of the warning counters
        self.reset()

    # -- state --------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Home pose with the legs at the clock's t = 0 reference, tripod A's toes just down."""
        m, d, ix = self.model, self.data, self.index
        seed = self.config.run.seed if seed is None else seed
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        self.clock = BuehlerClock(self.config.gait)
        q_ref, _ = self.clock.reference(0.0)
        rng = np.random.default_rng(seed)
        noise = self.config.run.initial_noise
        d.qpos[ix.hip_qpos] = q_ref + (rng.normal(0.0, noise, q_ref.shape) if noise else 0.0)
        mujoco.mj_forward(m, d)
        # drop the robot so that its lowest leg point is 1 mm above the floor
        lowest = self._lowest_leg_point()
        d.qpos[ix.root_qpos + 2] -= lowest - 0.001
        mujoco.mj_forward(m, d)
        self._q_ref = q_ref

    def _lowest_leg_point(self) -> float:
        m, d = self.model, self.data
        low = math.inf
        for g in range(m.ngeom):
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_contype[g]:
                mesh = m.geom_dataid[g]
                a, n = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
                v = m.mesh_vert[a:a + n] @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
                low = min(low, float(v[:, 2].min()))
        return low

    # -- named accessors (the architecture issue's names; the leap reads these) ----------------
    def com_position(self) -> np.ndarray:
        """World position of the whole robot's centre of mass [m]."""
        return self.data.subtree_com[self.index.chassis].copy()

    def height(self) -> float:
        """Chassis frame origin height above z = 0 [m]."""
        return float(self.data.qpos[self.index.root_qpos + 2])

    def pitch(self) -> float:
        """Body pitch [rad], paper sign (positive = head down); as :func:`pitch`, in floats
        (this runs every control tick)."""
        a = self.index.root_qpos + 3
        w, x, y, z = self.data.qpos[a:a + 4].tolist()
        return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))

    def upright(self) -> float:
        """Cosine between body up and world up (as :func:`upright`)."""
        a = self.index.root_qpos + 3
        _, x, y, _ = self.data.qpos[a:a + 4].tolist()
        return 1.0 - 2.0 * (x * x + y * y)

    def forward_speed(self) -> float:
        return float(self.data.qvel[self.index.root_dof])

    def vertical_speed(self) -> float:
        return float(self.data.qvel[self.index.root_dof + 2])

    def pitch_rate(self) -> float:
        """d pitch / dt [rad/s], paper sign (world angular velocity about +y)."""
        return float(self.data.qvel[self.index.root_dof + 4])

    def hip_angles(self) -> np.ndarray:
        return self.data.qpos[self.index.hip_qpos]

    def hip_speeds(self) -> np.ndarray:
        return self.data.qvel[self.index.hip_dof]

    def rangefinder(self) -> float:
        """Raw ``ir_range`` distance [m] along the beam, -1 when nothing is hit."""
        adr = getattr(self, "_ir_adr", None)
        if adr is None:
            adr = self._ir_adr = int(self.model.sensor_adr[self.model.sensor(C.IR_SENSOR).id])
        return float(self.data.sensordata[adr])

    @property
    def time(self) -> float:
        return float(self.data.time)

    def check_warnings(self) -> None:
        if self._warn.any():
            names = [WARNING_NAMES[i] for i in np.flatnonzero(self._warn)]
            t = self.time
            raise SimulationDiverged(
                f"MuJoCo warning {', '.join(names)} at t = {t:.4f} s: the simulation diverged "
                f"(timestep {self.model.opt.timestep} s); the trial is stopped, not reset",
                names, t)

    # -- one control step ---------------------------------------------------------------------
    def step(self, controller: Callable[["RobotSim"], np.ndarray] | None = None) -> None:
        """Set the six voltages (default: Buehler clock + PD) and advance one control period."""
        d, ix = self.data, self.index
        if controller is None:
            q_ref, w_ref = self.clock.reference(d.time)
            d.ctrl[:] = self.pd(q_ref, w_ref, d.qpos[ix.hip_qpos], d.qvel[ix.hip_dof])
        else:
            d.ctrl[:] = controller(self)
        mujoco.mj_step(self.model, d, self.substeps)
        if self._warn.any():
            self.check_warnings()

    # -- a whole run ----------------------------------------------------------------------------
    def run(self, duration: float | None = None) -> Trajectory:
        duration = self.config.run.duration if duration is None else duration
        n = int(round(duration / self.control_dt))
        d, ix = self.data, self.index
        traj = Trajectory(np.zeros(n), np.zeros((n, 7)), np.zeros((n, 6)), np.zeros((n, 6)),
                          np.zeros(n, dtype=int), np.zeros(n))
        root = slice(ix.root_qpos, ix.root_qpos + 7)
        hips = ix.hip_qpos
        self.trajectory = traj
        for i in range(n):
            self.step()
            traj.time[i] = d.time
            traj.root_qpos[i] = d.qpos[root]
            traj.hip_angle[i] = d.qpos[hips]
            traj.voltage[i] = d.ctrl
            nc = d.ncon
            traj.n_contacts[i] = nc
            if nc:
                traj.max_penetration[i] = -d.contact.dist[:nc].min()
            self.steps_done = i + 1
        return traj


# -- measurements -------------------------------------------------------------------------------


def upright(quat: np.ndarray) -> np.ndarray:
    """Cosine between the body's up axis and world up, for quaternions (n, 4) w-first."""
    w, x, y, z = quat.T
    return 1.0 - 2.0 * (x * x + y * y)


def pitch(quat: np.ndarray) -> np.ndarray:
    """Body pitch [rad] about +y (the paper's sign: positive = head down)."""
    w, x, y, z = quat.T
    return np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))


def measure(traj: Trajectory, n: int, config: ExperimentConfig, sim: RobotSim) -> RunResult:
    """Speed, stride, uprightness, flight and penetration over the first ``n`` records."""
    t = traj.time[:n]
    q = traj.root_qpos[:n]
    up = upright(q[:, 3:7])
    T = config.gait.period
    stride_period = T / 2
    steady = t >= min(config.run.measure_after, 0.5 * t[-1]) if n else t > 0
    speed = stride = flight = with_flight = 0.0
    if steady.sum() > 2:
        ts, xs = t[steady], q[steady, 0]
        speed = float((xs[-1] - xs[0]) / (ts[-1] - ts[0]))
        stride = speed * stride_period
        airborne = traj.n_contacts[:n][steady] == 0
        flight = float(airborne.mean())
        k = np.floor((ts - ts[0]) / stride_period).astype(int)
        whole = k < k.max()
        if whole.any():
            per = np.bincount(k[whole], weights=airborne[whole].astype(float))
            with_flight = float((per > 0).mean())
    pen = traj.max_penetration[:n]
    return RunResult(
        forward_speed=speed, stride_length=stride,
        min_upright=float(up.min()) if n else 1.0, duration=float(t[-1]) if n else 0.0,
        warnings=[], stride_period=stride_period, flight_fraction=flight,
        strides_with_flight=with_flight, max_penetration=float(pen.max()) if n else 0.0,
        pitch_range_deg=float(np.degrees(np.ptp(pitch(q[steady, 3:7])))) if steady.any() else 0,
        mean_height=float(q[steady, 2].mean()) if steady.any() else 0.0,
        leg_variant=config.model.leg_variant, timestep=sim.model.opt.timestep)


def run_trial(config: ExperimentConfig, duration: float | None = None) -> RunResult:
    """Run the configured experiment; a divergence gives a failed record, not an exception."""
    sim = RobotSim(config)
    try:
        traj = sim.run(duration)
        n = len(traj.time)
        result = measure(traj, n, config, sim)
    except SimulationDiverged as exc:
        n = getattr(sim, "steps_done", 0)
        result = measure(sim.trajectory, n, config, sim) if n > 2 else RunResult(
            0.0, 0.0, 1.0, exc.time, [], leg_variant=config.model.leg_variant,
            timestep=sim.model.opt.timestep)
        result.failed, result.error, result.warnings = True, str(exc), exc.warnings
        result.duration = exc.time
    return result
