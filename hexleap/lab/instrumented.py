"""One instrumented lab trial: the robot runs, every instrument samples on its own clock, and
the trial comes back as a :class:`~hexleap.lab.trial.TrialOutcome` (row + named arrays).

Clocks: control and IMU at 500 Hz (one sample per control step), markers at 250 Hz, the force
plate at 1 kHz (the control period's physics substeps are run in chunks so the plate sees the
contact forces in between, solved for the current state). Every sample is stamped with the
time of the physics state it read: a step ends consistent with its sensors
(:meth:`RobotSim.advance`). A divergence (:class:`SimulationDiverged`) ends the trial as a failed
row carrying its reason and whatever was recorded up to then; it never raises.

This is the lab's recorder of the simulator's true state for trials whose control loop the lab
runs (plain running, any controller callable); the autonomous leap keeps its own loop and is
observed through its hook with the same recorder (:mod:`hexleap.lab.leap_kind`). Its true state
is the simulation's own :class:`~hexleap.sim.simulation.Trajectory`, so the row's speed, stride,
pitch range and height are :func:`hexleap.sim.simulation.measure`'s (the outcome's ``result``,
the same :class:`RunResult` ``hexleap sim run`` prints); the markers' speed is the lab's own.

Any controller plugs in the way :meth:`RobotSim.step` takes one: a callable ``sim -> six
voltages``. If it has a ``phase`` attribute (a string: the leap state machine's state), the
phase is recorded every control step as ``sim_phase``; if it has a ``row()`` method, the dict
it returns at the end (nested tables flattened by :func:`~hexleap.lab.trial.flatten_record`)
joins the trial's row (a leap's ``cleared``, ``d_j``, ``second_takeoff_s``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import mujoco
import numpy as np

from hexleap.config_tables import check_number
from hexleap.config_tables import from_table as _from_table
from hexleap.errors import HexleapError
from hexleap.lab.trial import TrialOutcome, flatten_record
from hexleap.sensors.force_plate import ForcePlate, PlateSpec
from hexleap.sensors.imu import Imu, ImuSpec
from hexleap.sensors.markers import MarkerSpec, marker_logger
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import (
    RobotSim,
    RunResult,
    SimulationDiverged,
    Trajectory,
    measure,
    pitch,
    upright,
)

Controller = Callable[[RobotSim], np.ndarray]


@dataclass(frozen=True)
class Instruments:
    """Which instruments a trial carries (None: not fitted) and how they are set up."""

    markers: MarkerSpec | None = field(default_factory=MarkerSpec)
    plate: PlateSpec | None = field(default_factory=PlateSpec)
    imu: ImuSpec | None = field(default_factory=ImuSpec)
    rangefinder: bool = True
    full_state: bool = False
    """Also keep ``sim_qpos`` (n, nq) and ``sim_qvel`` (n, nv), every joint: the robot's whole
    state at the row's stamp, for a 3-D replay (a recording, the filmstrip) and for starting
    a model from the robot's own state (:mod:`hexleap.lab.replay`)."""


def pitch_rate(quat: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """d(pitch)/dt [rad/s] from w-first quaternions (n, 4) and world angular velocity (n, 3).

    Pitch is the middle angle of the yaw-pitch-roll (z-y'-x'') sequence; its axis is the
    yawed y axis (-sin yaw, cos yaw, 0), perpendicular to both the yaw and the roll axis, so
    the pitch rate is the angular velocity's component along it."""
    w, x, y, z = np.asarray(quat).T
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return -np.sin(yaw) * omega[:, 0] + np.cos(yaw) * omega[:, 1]


_SPECS = {"markers": MarkerSpec, "plate": PlateSpec, "imu": ImuSpec}
INSTRUMENT_NAMES = (*_SPECS, "rangefinder")
"""The instruments a trial can carry, by the names configs use (``[trial] instruments``)."""


def instruments_named(names, full_state: bool = False) -> Instruments:
    """The named instruments (default set-ups), the others left off; unknown names are a
    one-line error."""
    names = set(names)
    unknown = names - set(INSTRUMENT_NAMES)
    if unknown:
        raise HexleapError(f"[trial] instruments: unknown {sorted(unknown)!r}; known: "
                           f"{', '.join(INSTRUMENT_NAMES)}")
    default = Instruments()
    return Instruments(**{k: getattr(default, k) if k in names else None for k in _SPECS},
                       rangefinder="rangefinder" in names, full_state=full_state)


def instruments_from_table(table: Mapping[str, Any], section: str = "instruments") -> Instruments:
    """:class:`Instruments` from a TOML table: ``[instruments.markers]`` / ``.plate`` /
    ``.imu`` tables (their spec's keys) or ``false`` to leave one off; ``rangefinder`` and
    ``full_state`` booleans. Unknown keys and wrong types are one-line errors."""
    if not isinstance(table, Mapping):
        raise HexleapError(f"[{section}] must be a table of key = value")
    known = (*_SPECS, "rangefinder", "full_state")
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key not in known:
            raise HexleapError(f"unknown key [{section}] {key!r}; known keys: {', '.join(known)}")
        if key in _SPECS:
            if value is False:
                kwargs[key] = None
            elif isinstance(value, Mapping):
                kwargs[key] = _from_table(_SPECS[key], value, f"{section}.{key}")
            else:
                raise HexleapError(f"[{section}] {key} = {value!r} must be a table or false")
        elif not isinstance(value, bool):
            raise HexleapError(f"[{section}] {key} = {value!r} must be true or false")
        else:
            kwargs[key] = value
    return Instruments(**kwargs)


class _Truth:
    """The simulator's true state, one row per control step: the simulation's own
    :class:`~hexleap.sim.simulation.Trajectory` (what :meth:`RobotSim.run` records, so
    :func:`~hexleap.sim.simulation.measure` reads it) plus what the lab keeps beside it."""

    def __init__(self, n: int, phases: bool, nq: int = 0, nv: int = 0) -> None:
        self.n = 0
        self.traj = Trajectory.empty(n)
        self.qpos = np.zeros((n, nq)) if nq else None
        self.qvel = np.zeros((n, nv)) if nq else None
        self.vel = np.zeros((n, 2))  # COM vx, vz
        self.omega = np.zeros((n, 3))  # body angular velocity, world frame
        self.range = np.zeros(n)
        self.phase: list[str] | None = [] if phases else None

    def record(self, sim: RobotSim, controller, rangefinder: bool) -> None:
        """Append the current state (call after each control step)."""
        i, d, tr = self.n, sim.data, self.traj
        tr.time[i] = d.time
        tr.root_qpos[i, :3] = sim.root_position()
        tr.root_qpos[i, 3:] = sim.body_quat()
        tr.com[i] = sim.com_position()
        tr.hip_angle[i] = sim.hip_angles()
        tr.voltage[i] = d.ctrl
        nc = tr.n_contacts[i] = d.ncon
        if nc:
            tr.max_penetration[i] = -d.contact.dist[:nc].min()
        v = sim.com_velocity()
        self.vel[i] = v[0], v[2]
        self.omega[i] = d.cvel[sim.index.chassis, :3]
        if self.qpos is not None:
            self.qpos[i] = d.qpos
            self.qvel[i] = d.qvel
        if rangefinder:
            self.range[i] = sim.rangefinder()
        if self.phase is not None:
            self.phase.append(str(controller.phase))
        self.n = i + 1

    def finish(self) -> Trajectory:
        """The recorded part of the trajectory, pitch and upright filled."""
        k, tr = self.n, self.traj
        q = tr.root_qpos[:k, 3:]
        tr.pitch[:k] = pitch(q)
        tr.upright[:k] = upright(q)
        return tr

    def arrays(self, with_range: bool) -> dict[str, np.ndarray]:
        k, tr = self.n, self.finish()
        q = tr.root_qpos[:k, 3:]
        out = {"sim_time_s": tr.time[:k].copy(), "sim_com": tr.com[:k].copy(),
               "sim_pitch": tr.pitch[:k].copy(), "sim_body_pos": tr.root_qpos[:k, :3].copy(),
               "sim_body_quat": q.copy(), "sim_vx": self.vel[:k, 0].copy(),
               "sim_vz": self.vel[:k, 1].copy(), "sim_pitch_rate": pitch_rate(q, self.omega[:k]),
               "sim_angvel": self.omega[:k].copy(),
               "sim_upright": tr.upright[:k].copy(), "sim_hip_angle": tr.hip_angle[:k].copy(),
               "sim_voltage": tr.voltage[:k].copy(),
               "sim_contacts": tr.n_contacts[:k].astype(np.int32)}
        if self.qpos is not None:
            out["sim_qpos"] = self.qpos[:k].copy()
            out["sim_qvel"] = self.qvel[:k].copy()
        if self.phase is not None:
            out["sim_phase"] = np.array(self.phase, dtype=str)
        if with_range:
            out["range_time_s"] = out["sim_time_s"].copy()
            out["range_m"] = self.range[:k].copy()
        return out


_RESULT_NOT_IN_ROW = ("duration", "warnings", "failed", "error")
"""RunResult fields the row carries in its own form (``duration`` is the last record's time,
``warnings`` comma-joined, ``failed``/``reason``)."""


def _row(arrays: dict[str, np.ndarray], result: RunResult, config: ExperimentConfig,
         seed: int, failed: bool, reason: str) -> dict:
    """The trial's row: the simulation's own measurement (:func:`measure`: ``forward_speed``,
    ``stride_length``, ``pitch_range_deg``, ``mean_height``, ... over ``[run] measure_after``
    to the end; left out when the run is too short to measure, with ``measured`` false and
    ``note`` saying why) plus what only the lab measures."""
    t, com = arrays["sim_time_s"], arrays["sim_com"]
    row = {"seed": int(seed), "failed": failed, "reason": reason,
           "duration": float(t[-1]) if len(t) else 0.0, "markers_speed": math.nan,
           "distance": float(com[-1, 0] - com[0, 0]) if len(t) else 0.0,
           "max_plate_fz": math.nan}
    row.update(flatten_record({k: v for k, v in result.to_dict().items()
                               if k not in _RESULT_NOT_IN_ROW}))
    if result.measured and "markers_com" in arrays:
        # the lab's speed: least-squares slope of the rebuilt COM x over measure()'s window
        tm, xm = arrays["markers_time_s"], arrays["markers_com"][:, 0]
        ok = (tm >= config.run.measure_after) & np.isfinite(xm)
        if ok.sum() > 2:
            row["markers_speed"] = float(np.polyfit(tm[ok], xm[ok], 1)[0])
    if "plate_force" in arrays and len(arrays["plate_force"]):
        row["max_plate_fz"] = float(arrays["plate_force"][:, 2].max())
    return row


def run_instrumented(config: ExperimentConfig, seed: int | None = None,
                     instruments: Instruments | None = None, duration: float | None = None,
                     controller: Controller | None = None,
                     model: mujoco.MjModel | None = None) -> TrialOutcome:
    """Run one trial of ``config`` (``duration`` default ``[run] duration``; ``seed`` default
    ``[run] seed``) with ``instruments`` (default: all) and ``controller`` (default: the
    Buehler clock). ``model`` lets a caller pass a prebuilt scene (e.g. with an obstacle)."""
    instruments = Instruments() if instruments is None else instruments
    seed = config.run.seed if seed is None else int(seed)
    duration = config.run.duration if duration is None else duration
    check_number("trial duration", duration, lo=0.0, lo_open=True, unit="s")
    sim = RobotSim(config, model)
    sim.reset(seed)
    m, d = sim.model, sim.data
    n = int(round(duration / sim.control_dt))
    # independent streams per instrument, all from the trial's seed
    s_markers, s_imu = np.random.SeedSequence([seed, 0x1AB]).spawn(2)
    markers = (marker_logger(sim, instruments.markers, np.random.default_rng(s_markers))
               if instruments.markers else None)
    imu = Imu(instruments.imu, np.random.default_rng(s_imu)) if instruments.imu else None
    plate = ForcePlate(m, instruments.plate) if instruments.plate else None
    truth = _Truth(n, phases=hasattr(controller, "phase"),
                   nq=m.nq if instruments.full_state else 0, nv=m.nv)
    substeps = sim.substeps
    plate_step = (lambda: plate.add_step(d)) if plate else None
    failed, reason, warnings = False, "", ""
    diverged: SimulationDiverged | None = None
    try:
        for i in range(n):
            d.ctrl[:] = sim.voltages(controller)
            sim.advance(substeps, forces=plate_step)
            truth.record(sim, controller, instruments.rangefinder)
            t = d.time
            if markers and markers.due(t):
                markers.sample(t, sim.marker_positions())
            if imu and imu.due(t):
                imu.sample(t, sim.imu_gyro(), sim.imu_accel())
    except SimulationDiverged as exc:
        failed, reason, warnings = True, str(exc), ",".join(exc.warnings)
        diverged = exc
    result = measure(truth.finish(), truth.n, config, sim)
    if diverged is not None:  # as run_trial records a divergence
        result.failed, result.error = True, reason
        result.warnings, result.duration = list(diverged.warnings), diverged.time
    arrays = truth.arrays(instruments.rangefinder)
    for inst in (markers, plate, imu):
        if inst is not None:
            arrays.update(inst.arrays())
    row = _row(arrays, result, config, seed, failed, reason)
    row["warnings"] = warnings
    if plate:
        row.update(plate_center_x=plate.spec.center[0], plate_center_y=plate.spec.center[1],
                   plate_size_x=plate.spec.size[0], plate_size_y=plate.spec.size[1])
    if callable(getattr(controller, "row", None)):  # the controller's own measurements
        row.update(flatten_record(controller.row()))
    return TrialOutcome(row, arrays, result)
