"""The closed-loop simulation of the robot: 500 Hz control, physics substeps, warning checks,
and named physics accessors.

:class:`RobotSim` owns one compiled scene and its data. Every control step it asks the
controller for six voltages, runs ``substeps`` physics steps in C, and checks MuJoCo's warning
counters. Any warning (bad qacc, bad qpos/qvel, contact or constraint buffer full, bad control)
raises :class:`SimulationDiverged`: MuJoCo's auto-reset is disabled in the model, and the run
never continues from a reset or diverged state. :func:`run_trial` turns that into a failed
:class:`RunResult` (a failed-trial record) instead of an exception.

**Accessors** (the dm_control ``Physics`` way): controllers, measurements and tests read the
robot through the named methods of :class:`~hexleap.sim.readout.RobotReadout` --
``height()``, ``pitch()``, ``forward_speed()``, ``hip_angles()``, ``rangefinder()``, ... --
which read the model's named sensors, never ``qpos`` columns. A control step ends with ``mj_step1`` (dm_control's stepping: ``mj_step2``, then
``substeps - 1`` full steps, then ``mj_step1``; the same trajectory as ``mj_step``), so the
position and velocity sensors always describe the current state; the IMU accelerometer is
that of the last physics step. Code that edits ``data`` directly must call
:meth:`RobotSim.forward` before reading or stepping; the ``set_*`` methods do.

All model lookups by name happen once in :class:`~hexleap.sim.readout.RobotIndex`; the
per-step Python work is a few numpy operations on preallocated arrays and views.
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
from hexleap.sim.readout import (
    RobotIndex,
    RobotReadout,
    lowest_leg_point,
    pitch,
    upright,
)

__all__ = ["RobotIndex", "RobotSim", "RunResult", "SimulationDiverged", "Trajectory",
           "WARNING_NAMES", "lowest_leg_point", "measure", "pitch", "run_trial", "upright"]


class SimulationDiverged(HexleapError):
    """MuJoCo raised a warning: the state can no longer be trusted; the trial is stopped."""

    def __init__(self, message: str, warnings: list[str], time: float) -> None:
        super().__init__(message)
        self.warnings = warnings
        self.time = time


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


class RobotSim(RobotReadout):
    """One scene, one data, one controller. ``step()`` is one 500 Hz control step; the named
    accessors are :class:`~hexleap.sim.readout.RobotReadout`'s."""

    def __init__(self, config: ExperimentConfig, model: mujoco.MjModel | None = None) -> None:
        self.config = config
        p = config.params
        self.model = model if model is not None else compile_scene(p, config.model)
        super().__init__(self.model, mujoco.MjData(self.model))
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
        self.trajectory = Trajectory.empty(0)
        self.steps_done = 0
        self.reset()

    # -- state --------------------------------------------------------------------------------
    def forward(self) -> None:
        """Recompute everything derived from the state (after editing ``data`` directly)."""
        mujoco.mj_forward(self.model, self.data)

    def reset(self, seed: int | None = None) -> None:
        """Home pose with the legs at the clock's t = 0 reference, turned by ``[run]
        start_yaw_deg`` about the vertical, the lowest toe 1 mm up."""
        m, d = self.model, self.data
        seed = self.config.run.seed if seed is None else seed
        mujoco.mj_resetDataKeyframe(m, d, m.key(C.HOME_KEY).id)
        g = self.config.gait
        self.clock = BuehlerClock(g, self.config.run.clock_start(g.period))
        q_ref, _ = self.clock.reference(0.0)
        rng = np.random.default_rng(seed)
        noise = self.config.run.initial_noise
        self.set_hip_angles(q_ref + (rng.normal(0.0, noise, q_ref.shape) if noise else 0.0))
        yaw = math.radians(self.config.run.start_yaw_deg)
        if yaw:  # turned about the vertical through the chassis frame (the home pose is level)
            self.set_root_pose(self.root_position(), [math.cos(yaw / 2), 0.0, 0.0,
                                                      math.sin(yaw / 2)])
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

    def advance(self, nsteps: int, watch: Callable[[], None] | None = None,
                forces: Callable[[], None] | None = None) -> None:
        """``nsteps`` physics steps at the current controls, then the warning check.

        dm_control's stepping: the state ends consistent with its sensors (module docstring).
        The trajectory is the same as one ``mj_step(n)``, whatever is watched.

        ``forces()``, if given, is called once for every physics step right after it (its
        ``mj_step2``, or the whole ``mj_step``), while ``data``'s contacts and constraint forces
        are the ones that step integrated: an instrument that integrates forces (the force
        plate, :meth:`~hexleap.sensors.force_plate.ForcePlate.add_step`).

        ``watch()``, if given, is called once for every new state the step passes through
        (after each intermediate ``mj_step``, whose position-stage sensors describe the state
        it started from, and after the final ``mj_step1``): an observer of events shorter
        than a control period, such as a graze of the obstacle. It must not change the state;
        the trajectory is the same with or without it (a test checks)."""
        m, d = self.model, self.data
        mujoco.mj_step2(m, d)
        if forces is not None:
            forces()
        if watch is None and forces is None:
            if nsteps > 1:
                mujoco.mj_step(m, d, nsteps - 1)
        else:
            for _ in range(nsteps - 1):
                mujoco.mj_step(m, d)
                if forces is not None:
                    forces()
                if watch is not None:
                    watch()
        mujoco.mj_step1(m, d)
        if watch is not None:
            watch()
        if self._warn.any():
            self.check_warnings()
        if progress.meter is not None:  # a long command's bar (hexleap.progress)
            progress.meter.add(nsteps * self._step_dt)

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
