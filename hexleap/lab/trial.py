"""What one lab trial is and what it produces: the :class:`TrialSpec` it runs from, and a row
of scalars and named arrays of measured data (:class:`TrialOutcome`).

A :class:`TrialOutcome` is the unit the batch runner stores (the row goes to the Parquet results
table, the arrays to the trial's own file) and the report reads. Array names follow one
convention so that every producer and consumer agrees without importing each other:

``<instrument>_<quantity>``, SI units, time first. An instrument's sample times are
``<instrument>_time_s`` (1-D); its other arrays share that first axis:

* ``sim_time_s``, ``sim_com`` (n, 3), ``sim_pitch`` (n,): the simulator's true state at the
  control rate (ground truth, for checking the instruments, never what the lab "measures");
* ``markers_time_s``, ``markers_pos`` (m, 3, 3) raw LED positions, NaN where a marker dropped
  out; ``markers_com`` (m, 3) and ``markers_pitch`` (m,) rebuilt by a rigid-body fit;
  ``markers_hip_front`` / ``markers_hip_rear`` (m, 3) hip paths from the rebuilt pose;
* ``plate_time_s``, ``plate_force`` (k, 3): ground reaction force on the force plate, world
  frame (x fore-aft, z up), newtons;
* ``imu_time_s``, ``imu_gyro`` (n, 3) rad/s, ``imu_accel`` (n, 3) m/s^2;
* ``range_time_s``, ``range_m``: the rangefinder's readings (a leap trial: the IR sensor's
  front distance as its controller used it);
* ``markers_obstacle_distance`` (m,): a leap trial's front of the robot to the obstacle's near
  face, from the markers' rigid fit;
* ``model_time_s``, ``model_x``, ``model_z``, ``model_pitch``, ``model_vx``, ``model_vz``,
  ``model_pitch_rate``: the three-leg model's predicted trajectory, on the trial's clock;
  ``model_grf_time_s``, ``model_grf_vertical``, ``model_grf_fore_aft``: its predicted ground
  reaction force on the whole robot [N], on the same clock (its own time base);
* ``replay_time_s``, ``replay_x``, ``replay_z``, ``replay_vx``, ``replay_vz``,
  ``replay_pitch``, ``replay_pitch_rate``, ``replay_grf_vertical``, ``replay_grf_fore_aft``:
  the sagittal model's replay of a leap trial's own two stances (:mod:`hexleap.lab.replay`).

Further keys :func:`hexleap.lab.instrumented.run_instrumented` adds (same convention):

* ``sim_body_pos`` (n, 3), ``sim_body_quat`` (n, 4, w first): the chassis frame's pose;
  ``sim_vx``, ``sim_vz``: the COM's velocity; ``sim_pitch_rate``: d(pitch)/dt;
  ``sim_angvel`` (n, 3): the body's angular velocity, world frame; ``sim_upright`` (n,);
  ``sim_hip_angle``, ``sim_voltage`` (n, 6); ``sim_contacts`` (n,); ``sim_phase`` (n,) the
  controller's phase (strings, if it has one); ``sim_qpos`` (n, nq) and ``sim_qvel`` (n, nv) only
  when asked for (the whole state at the stamp: a recording's 3-D replay, a model replay);
* ``markers_rotation`` (m, 3, 3): the rebuilt body orientation; ``markers_vx``,
  ``markers_vz``, ``markers_pitch_rate`` (m,): their rates, Savitzky-Golay filtered (11 frames,
  quadratic; NaN within 5 frames of the ends or of a lost frame);
* ``plate_cop`` (k, 2): the centre of pressure on the plate, NaN without load.

Row keys it writes: ``seed``, ``failed``, ``reason``, ``warnings``, ``duration``,
``distance``, the fields of :func:`hexleap.sim.simulation.measure`'s ``RunResult``
(``forward_speed``, ``stride_length``, ``flight_fraction``, ``strides_with_flight``,
``pitch_range_deg``, ``mean_height``, ``min_upright``, ``max_penetration``, ``measured``,
``measure_window_s``, ``note``, ...; a field the run was too short to measure is left out),
``markers_speed`` (the speed over the same window from the markers, NaN if not measured),
``max_plate_fz`` and, with a plate, ``plate_center_x``, ``plate_center_y``, ``plate_size_x``,
``plate_size_y``; plus the controller's ``row()`` if it has one.

Pitch follows the paper's sign (positive = head down), radians.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from hexleap.sim.simulation import RunResult

Scalar = float | int | str | bool


@dataclass(frozen=True)
class TrialSpec:
    """Everything one trial needs, derived from (config, master seed, index) alone; plain data,
    so it travels to any Dask worker."""

    index: int
    seed: int
    kind: str
    duration: float
    start_distance: float
    instruments: tuple[str, ...]
    experiment: dict[str, Any]
    """The experiment file's tables with [set] and [vary] applied (not yet validated)."""
    params_overrides: dict[str, dict[str, Any]]
    """Robot parameter changes ``{section: {key: value}}``."""
    base_dir: str
    """Where relative paths of the experiment (``params = "file.toml"``) are resolved."""
    values: dict[str, Any] = field(default_factory=dict)
    """This trial's drawn values by dotted name (they become result columns)."""

    def row(self) -> dict[str, Any]:
        """The row keys every trial of this spec carries, whatever it measures."""
        drawn = {k: v for k, v in self.values.items() if not k.startswith("trial.")}
        return {"trial": self.index, "seed": self.seed, "kind": self.kind,
                "start_distance": self.start_distance, "planned_duration": self.duration,
                **drawn}



@dataclass
class TrialOutcome:
    """One trial: ``row`` (scalars only; ``failed`` and ``reason`` always present) and
    ``arrays`` (named measured data, see the module docstring)."""

    row: dict[str, Scalar]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    result: "RunResult | None" = field(default=None, compare=False)
    """The simulation's own measurement of a trial that ran a ``RobotSim`` (not stored: the
    row carries its fields)."""

    def __post_init__(self) -> None:
        self.row.setdefault("failed", False)
        self.row.setdefault("reason", "")
        for key, value in self.row.items():
            if not isinstance(value, (float, int, str, bool, np.floating, np.integer, np.bool_)):
                raise TypeError(f"row[{key!r}] = {value!r} is not a scalar")

    @property
    def failed(self) -> bool:
        return bool(self.row["failed"])


def flatten_record(record: dict, prefix: str = "") -> dict:
    """A JSON-like record as row scalars: nested tables become ``outer_inner`` keys
    (``takeoff: {vx}`` -> ``takeoff_vx``), lists become JSON text (``transitions``), None is
    left out. Dotted names are kept for drawn values, so none are made here."""
    row: dict = {}
    for key, value in record.items():
        name = f"{prefix}{key}".replace(".", "_")
        if isinstance(value, dict):
            row.update(flatten_record(value, f"{name}_"))
        elif isinstance(value, (list, tuple)):
            row[name] = json.dumps(value, default=float)
        elif isinstance(value, (bool, int, float, str, np.generic)):
            row[name] = value.item() if isinstance(value, np.generic) else value
    return row
