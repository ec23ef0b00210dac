"""The paper's Sec. III studies of the three-leg model, run from a TOML config.

Two kinds of study:

* ``leap_sweep`` (Figs. 3, 4, 6): one base touch-down state, one key varied over a list; every
  leap is simulated, a CSV gets one row per case and the figure
  (:func:`hexleap.report.model_figures.plot_leap_sweep`) shows forward and vertical velocity,
  pitch and the COM trajectory against time, with take-off (red) and landing (magenta) dots
  as in the paper's figures. The CSV's numbers come from one batch call over all cases
  (:func:`hexleap.model.leap_batch.simulate_batch`, no trajectories kept); the PNG's curves from
  the single path (:func:`hexleap.model.leap.simulate_leap`), run for the curves plotted.
* ``leg_forces`` (Fig. 5): horizontal and vertical hip force of one leg against its absolute
  leg angle, at fixed spring deflections and a fixed motor torque (the leg statics alone).

A config is the default plus a short diff, for example::

    [study]
    kind = "leap_sweep"
    title = "Fig. 4: second step, initial pitch varied"
    step = 2
    [study.base]
    z0 = 0.095
    pitch_deg = -10.0
    [study.vary]
    pitch_deg = [-7.0, -8.0, -9.0, -10.0, -11.0, -12.0]

The parameter file, if not the package default, is named as in every config: a top-level
``params = "path"`` (relative to the config) before the first table. Each table is a frozen
settings dataclass read by :func:`hexleap.config_tables.from_table` -- ``[study]`` is a
:class:`LeapSweep` or a :class:`LegForces` (by its ``kind``), ``[study.base]`` a
:class:`TouchdownBase`, ``[study.vary]`` a :class:`Sweep` -- so an unknown key, a wrong type or
a value out of bounds is a one-line error naming the file, the table, the key and the value
(docs/three_leg_model.md tabulates every key).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hexleap.config_tables import (
    Setting,
    check_fields,
    check_value,
    from_table,
    params_file,
    setting,
)
from hexleap.errors import HexleapError
from hexleap.files import output_dir, writing
from hexleap.files import read_config as read_config_file
from hexleap.model.leap import simulate_leap
from hexleap.model.leap_batch import LeapSpec, LeapSummary, simulate_batch
from hexleap.model.leap_result import LeapResult
from hexleap.model.leg import LegGeometry, ground_force
from hexleap.model.stance_dynamics import DEFAULT_MODE, MODES
from hexleap.model.touchdown import (
    MAX_PITCH_DEG,
    MAX_PITCH_RATE_DEG_S,
    MAX_VX,
    TouchdownState,
    touchdown_state,
)
from hexleap.model.two_step import SECOND_Z0, second_touchdown_state
from hexleap.params import RobotParams, load_params

MAX_LEG_ANGLE_DEG = 180.0
"""Largest |absolute leg angle| and |spring deflection| [deg] a ``leg_forces`` study takes:
an angle within half a turn either way."""
MAX_LEG_FORCE_ANGLES = 100_000
"""Most leg angles one ``leg_forces`` study evaluates (a finer step only waits longer)."""

_MODE_DOC = ("Model mode: physical (leg + rotor inertia, Coulomb stick-slip, current limit) or "
             "paper (the paper's model: massless legs, pure rolling, eq. (8) unlimited).")
_TITLE_DOC = "Plot title; not set: the config's file name."


@dataclass(frozen=True)
class TouchdownBase:
    """``[study.base]``: the touch-down state every case of a ``leap_sweep`` starts from (the
    key ``[study.vary]`` names replaced). The bounds are the model's own
    (:func:`hexleap.model.touchdown.touchdown_state`)."""

    z0: float | None = setting(
        None, "Z_c0: COM height at touch-down; required unless [study.vary] varies it.",
        unit="m", lo=0.0, lo_open=True)
    pitch_deg: float = setting(
        0.0, "alpha_0: body pitch at touch-down (negative = head up).", unit="deg",
        lo=-MAX_PITCH_DEG, hi=MAX_PITCH_DEG, lo_open=True, hi_open=True)
    vx: float | None = setting(
        None, "dX_c0: forward COM speed at touch-down; not set: the parameter set's [running] "
        "forward_speed, or, at step 2 with neither vx nor vz given (here or as the sweep), the "
        "first step's flight velocity where it comes down to the case's z0 (the two-step "
        "leap).", unit="m/s", lo=-MAX_VX, hi=MAX_VX)
    vz: float | None = setting(
        None, "dZ_c0: vertical COM speed at touch-down (negative = falling); not set: "
        "[running] vertical_speed, or the first step's flight velocity as for vx.",
        unit="m/s", lo=-MAX_VX, hi=MAX_VX)
    pitch_rate_deg_s: float | None = setting(
        None, "dalpha_0: pitch rate at touch-down; not set: 0, or the first flight's where "
        "step 2 chains the two-step leap.", unit="deg/s", lo=-MAX_PITCH_RATE_DEG_S,
        hi=MAX_PITCH_RATE_DEG_S)
    voltage: float | None = setting(
        None, "V_i: motor voltage of eq. (8) in stance; not set: the supply ([motor] voltage), "
        "which it may not exceed.", unit="V", lo=0.0)

    def __post_init__(self):
        check_fields(self, "study.base")


def _touchdown_setting(key: str) -> Setting:
    return TouchdownBase.__dataclass_fields__[key].metadata["setting"]


@dataclass(frozen=True)
class Sweep:
    """``[study.vary]``: the one ``[study.base]`` key varied and its values, each checked as
    that key."""

    key: str
    values: tuple[float, ...]

    def __post_init__(self):
        known = [f.name for f in fields(TouchdownBase)]
        if self.key not in known:
            raise HexleapError(f"[study.vary] {self.key!r} is not a touch-down key; known: "
                               f"{', '.join(known)}")
        if not isinstance(self.values, (list, tuple)) or not self.values:
            raise HexleapError(f"[study.vary] {self.key} = {self.values!r} must be a non-empty "
                               "list")
        values = tuple(check_value(TouchdownBase, self.key, v, f"[study.vary] {self.key}[{i}]")
                       for i, v in enumerate(self.values))
        if None in values:
            raise HexleapError(f"[study.vary] {self.key} = {list(self.values)!r} must be numbers")
        object.__setattr__(self, "values", values)

    @classmethod
    def read_table(cls, table: Any, section: str, error: type[HexleapError]) -> "Sweep":
        """The sweep from its TOML table: exactly one key, with a list of values."""
        if not isinstance(table, Mapping) or len(table) != 1:
            given = f"; got {', '.join(table)}" if isinstance(table, Mapping) and table else ""
            raise error(f"[{section}] must name exactly one key with a list of values{given}")
        (key, values), = table.items()
        return cls(key, values)


@dataclass(frozen=True)
class LeapSweep:
    """``[study]`` of kind ``leap_sweep`` (Figs. 3, 4, 6): one base touch-down state, one key
    varied over a list; each case is a full leap."""

    kind: str = setting("leap_sweep", "The kind of study.", choices=("leap_sweep",))
    title: str | None = setting(None, _TITLE_DOC)
    step: int = setting(
        1, "Step of the two-step leap: 1 = the first (one motor per model leg: a tripod), "
        "2 = the second (two: all six legs thrust, the paper's doubled torque).", lo=1, hi=2)
    mode: str = setting(DEFAULT_MODE, _MODE_DOC, choices=MODES)
    base: TouchdownBase = field(default_factory=TouchdownBase, metadata={"setting": Setting(
        "The [study.base] table: the touch-down state the cases share.")})
    vary: Sweep = field(kw_only=True, metadata={"setting": Setting(
        "The [study.vary] table: one [study.base] key = the list of its values.")})

    def __post_init__(self):
        check_fields(self, "study")
        if self.base.z0 is None and self.vary.key != "z0":
            raise HexleapError("[study.base] needs z0 (COM height at touch-down, m)")

    def given(self, key: str) -> bool:
        """Whether the config sets the touch-down ``key`` (in the base or as the sweep)."""
        return self.vary.key == key or getattr(self.base, key) is not None

    @property
    def chained(self) -> bool:
        """Step 2 without a given touch-down velocity: each case starts where the first
        step's flight comes down (the two-step leap)."""
        return self.step == 2 and not (self.given("vx") or self.given("vz"))


@dataclass(frozen=True)
class LegForces:
    """``[study]`` of kind ``leg_forces`` (Fig. 5): the hip force of one leg against its
    absolute angle, at fixed spring deflections and a fixed motor torque (the statics)."""

    kind: str = setting("leg_forces", "The kind of study.", choices=("leg_forces",))
    title: str | None = setting(None, _TITLE_DOC)
    leg_angle_deg_range: tuple[float, float, float] = setting(
        (-70.0, 0.1, 1.0), "phi_abs = phi + alpha: absolute leg angles [start, stop, step], "
        "stop excluded (negative = leg reaching forward).", unit="deg",
        lo=-MAX_LEG_ANGLE_DEG, hi=MAX_LEG_ANGLE_DEG)
    deflections_deg: tuple[float, ...] = setting(
        (5.0, 10.0, 20.0), "delta (the paper's psi): spring deflections, one curve each "
        "(positive = compressed).",
        unit="deg", lo=-MAX_LEG_ANGLE_DEG, hi=MAX_LEG_ANGLE_DEG)
    torque: float = setting(0.0, "tau_i: motor torque at the hip (output shaft).", unit="N m")
    legs_per_model_leg: int = setting(
        1, "Real legs per model leg: 1 (a tripod) or 2 (all six); multiplies K_t.", lo=1, hi=2)

    def __post_init__(self):
        check_fields(self, "study")
        start, stop, inc = self.leg_angle_deg_range
        if inc <= 0 or stop <= start:
            raise HexleapError(f"[study] leg_angle_deg_range = {list(self.leg_angle_deg_range)!r}"
                               " must rise: start < stop, step > 0")
        if (stop - start) / inc > MAX_LEG_FORCE_ANGLES:
            raise HexleapError(f"[study] leg_angle_deg_range = {list(self.leg_angle_deg_range)!r}"
                               f" gives more than {MAX_LEG_FORCE_ANGLES} angles")
        if not self.deflections_deg:
            raise HexleapError("[study] deflections_deg = [] must be a non-empty list")


STUDY_KINDS = {"leap_sweep": LeapSweep, "leg_forces": LegForces}
"""The ``[study] kind`` values and the settings each reads."""


@dataclass(frozen=True)
class Study:
    """A study config, read and checked: its name (the file's stem), parameter set and
    ``[study]`` settings."""

    name: str
    params: RobotParams
    settings: LeapSweep | LegForces


@dataclass(frozen=True)
class LeapCase:
    z0: float
    pitch_deg: float
    vx: float
    vz: float
    pitch_rate_deg_s: float = 0.0
    voltage: float | None = None
    leg_rate: float | None = None
    """The legs' rate relative to the body at touch-down [rad/s] (a chained second step:
    :data:`hexleap.model.two_step.SECOND_LEG_RATE`); None: turning as rolling needs."""

    def touchdown(self) -> TouchdownState:
        """The case's touch-down state, validated (HexleapError when out of bounds)."""
        return touchdown_state(self.z0, self.pitch_deg, self.vx, self.vz, self.pitch_rate_deg_s,
                               leg_rate=self.leg_rate)

    def spec(self, params: RobotParams, step: int, mode: str = "physical") -> LeapSpec:
        """The case as a batch leap (:func:`hexleap.model.leap_batch.simulate_batch`)."""
        return LeapSpec(params, self.touchdown(), step, self.voltage, mode)

    def run(self, params: RobotParams, step: int, mode: str = "physical") -> LeapResult:
        """The case as a single leap, whole trajectory kept."""
        return simulate_leap(params, self.touchdown(), step=step, voltage=self.voltage,
                             mode=mode)


def _chained(case: LeapCase, first: LeapResult, keep_rate: bool) -> LeapCase:
    """``case`` with the velocity (and, unless the config sets it, the pitch rate) the first
    flight brings to the case's own touch-down height, and the chain's leg rate."""
    td = second_touchdown_state(first, case.z0, case.pitch_deg)
    rate = case.pitch_rate_deg_s if keep_rate else math.degrees(td.pitch_rate)
    return replace(case, vx=td.vx, vz=td.vz, pitch_rate_deg_s=rate, leg_rate=td.leg_rate)


def read_config(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    cfg = read_config_file(path, "study config")
    if "study" not in cfg:
        raise HexleapError(f"{path}: missing [study] table")
    unknown = set(cfg) - {"study", "params"}
    if unknown:
        raise HexleapError(f"{path}: unknown table(s) {sorted(unknown)}; known: study, "
                           'and a top-level params = "file"')
    return cfg


def study_settings(table: Any) -> LeapSweep | LegForces:
    """The ``[study]`` table as the settings of its kind (one-line errors naming the key)."""
    if not isinstance(table, Mapping):
        raise HexleapError(f"[study] must be a table, got {table!r}")
    kinds = ", ".join(map(repr, STUDY_KINDS))
    if "kind" not in table:
        raise HexleapError(f"missing key [study] kind; known kinds: {kinds}")
    cls = STUDY_KINDS.get(table["kind"]) if isinstance(table["kind"], str) else None
    if cls is None:
        raise HexleapError(f"[study] kind = {table['kind']!r}; known: {kinds}")
    return from_table(cls, table, "study")


def load_study(config: str | Path) -> Study:
    """Read and check a study config: every error is one line naming the file."""
    config = Path(config)
    cfg = read_config(config)
    try:
        settings = study_settings(cfg["study"])
        params = load_params(params_file(cfg, config.parent))
        if isinstance(settings, LeapSweep):
            _check_voltage(settings, params)
    except HexleapError as exc:
        raise HexleapError(f"{config}: {exc}") from None
    return Study(config.stem, params, settings)


def _check_voltage(s: LeapSweep, params: RobotParams) -> None:
    """No motor voltage above the supply (eq. (8)'s largest |V_i|)."""
    supply = params.motor.voltage
    given = [("[study.base] voltage", s.base.voltage)]
    if s.vary.key == "voltage":
        given += [("[study.vary] voltage", v) for v in s.vary.values]
    for where, v in given:
        if v is not None and v > supply:
            raise HexleapError(f"{where} = {v!r} must be <= {supply:g} V (the supply, "
                               "[motor] voltage of the parameter set)")


@dataclass
class StudyOutput:
    """What a study computed: its CSV (written) and the data of its figure (drawn by
    :mod:`hexleap.report.model_figures` to ``png``)."""

    kind: str
    title: str
    csv: Path
    png: Path
    curves: dict[str, Any]


def run_study(config: str | Path, out_dir: str | Path) -> StudyOutput:
    """Run the study in ``config``; write ``<name>.csv`` in ``out_dir`` (checked, with the
    figure's ``<name>.png``, before the work) and return the figure's data."""
    study = load_study(config)
    out = output_dir(out_dir, (f"{study.name}.csv", f"{study.name}.png"))  # before the work
    if isinstance(study.settings, LeapSweep):
        return _leap_sweep(study.params, study.settings, out, study.name)
    return _leg_forces(study.params, study.settings, out, study.name)


SUMMARY_COLUMNS = ("apex_z", "flight_distance", "step_distance", "landing_pitch_deg",
                   "motor_work_j", "peak_friction_ratio")
"""The per-leap numbers of a ``leap_sweep`` CSV row after its lift-offs and take-off state."""


@dataclass
class SweepRun:
    """A ``leap_sweep``'s cases and CSV rows. ``cases[j]`` is row j's value of the varied key
    and its case (None: it failed before it had a touch-down state, or its touch-down is out
    of the legs' reach, so there is no trajectory); ``vx``, ``vz`` the touch-down velocity of
    the title."""

    rows: list[dict]
    cases: list[tuple[float, LeapCase | None]]
    vx: float
    vz: float


def _failed_row(key: str, v: float, exc: Exception) -> dict:
    reason = str(exc) if isinstance(exc, HexleapError) else f"{type(exc).__name__}: {exc}"
    return {key: v, "ok": False, "reason": reason}


def _summary_row(key: str, v: float, mode: str, b: LeapSummary) -> dict:
    if not b.in_reach:  # no stance: the row of a case that failed before its leap
        return {key: v, "ok": False, "reason": b.reason}
    row = {key: v, "mode": mode, "ok": b.ok, "reason": b.reason}
    row.update({f"liftoff_{k}_s": val for k, val in b.liftoff_s.items()})
    row.update({f"takeoff_{k}": val for k, val in b.takeoff.items()})
    row.update({k: getattr(b, k) for k in SUMMARY_COLUMNS})
    return row


def sweep_rows(params: RobotParams, s: LeapSweep) -> SweepRun:
    """Every case of the sweep ``s`` and its CSV row. The numbers come from ONE
    :func:`hexleap.model.leap_batch.simulate_batch` call over all cases (chained second-step
    cases included), which keeps no trajectories; a case that fails -- out of bounds, a first
    flight that never comes down to its z0, a touch-down out of reach, a stance or flight that
    is not a clean leap -- is a row with its reason, never fatal."""
    base, key, mode = s.base, s.vary.key, s.mode
    first = None
    if s.chained:
        # the second step of the two-step leap: each case's body arrives with the first
        # flight's velocity and pitch rate where its COM falls to that case's z0
        # (hexleap.model.two_step.second_touchdown_state)
        from hexleap.model.two_step import first_step, second_touchdown_state
        first = first_step(params, mode=mode)
        if not first.ok:
            raise HexleapError(f"the first step of the two-step leap is not clean "
                               f"({first.reason}): give [study.base] vx and vz")
        td = second_touchdown_state(first, SECOND_Z0 if base.z0 is None else base.z0)
        vx, vz = td.vx, td.vz   # for the title; each case is chained itself
    else:
        vx = params.running.forward_speed if base.vx is None else base.vx
        vz = params.running.vertical_speed if base.vz is None else base.vz
    rate = 0.0 if base.pitch_rate_deg_s is None else base.pitch_rate_deg_s
    shared = dict(z0=base.z0, pitch_deg=base.pitch_deg, vx=vx, vz=vz, pitch_rate_deg_s=rate,
                  voltage=base.voltage)
    rows: list[dict | None] = []
    cases: list[tuple[float, LeapCase | None]] = []
    specs, batched = [], []   # the leaps of the batch and the rows they fill
    for v in s.vary.values:
        case = LeapCase(**{**shared, key: v})
        try:
            if first is not None:
                case = _chained(case, first, s.given("pitch_rate_deg_s"))
            specs.append(case.spec(params, s.step, mode))
        except Exception as exc:  # a failing case is recorded with its reason, never fatal
            rows.append(_failed_row(key, v, exc))
            cases.append((v, None))
            continue
        batched.append(len(rows))
        rows.append(None)
        cases.append((v, case))
    try:
        summaries = simulate_batch(specs)
    except Exception as exc:  # still never fatal: every batched case gets the reason
        summaries = [exc] * len(specs)
    for j, b in zip(batched, summaries):
        v = cases[j][0]
        if isinstance(b, Exception):
            rows[j] = _failed_row(key, v, b)
        else:
            rows[j] = _summary_row(key, v, mode, b)
        if isinstance(b, Exception) or not b.in_reach:
            cases[j] = (v, None)
    return SweepRun(rows, cases, vx, vz)


def _leap_sweep(params: RobotParams, s: LeapSweep, out: Path, name: str) -> StudyOutput:
    """The CSV's numbers come from the batch (:func:`sweep_rows`); the figure's curves, which
    need whole trajectories, from the single path (:meth:`LeapCase.run`), run only for the
    cases plotted (today every case that has a touch-down)."""
    run = sweep_rows(params, s)
    csv_path = out / f"{name}.csv"
    write_csv(csv_path, run.rows)
    results = []
    for v, case in run.cases:
        try:
            res = None if case is None else case.run(params, s.step, s.mode)
        except Exception:  # noqa: BLE001 -- the CSV row has its reason; no curve
            res = None
        results.append((v, res))
    title = ((s.title or name) + f" [{s.mode} mode] (touch-down vx {run.vx:.2f}, vz "
             f"{run.vz:.2f} m/s)")
    return StudyOutput("leap_sweep", title, csv_path, out / f"{name}.png",
                       {"key": s.vary.key, "unit": _touchdown_setting(s.vary.key).unit,
                        "results": results, "step": s.step})


def write_csv(path: Path, rows: list[dict]) -> None:
    """One row per dict, the union of their keys as columns, floats to 6 digits."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with writing(path), open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def leg_forces(params: RobotParams, leg_angles_deg, deflection_deg: float,
               torque: float, legs: int = 1) -> np.ndarray:
    """Hip force (f, N) of one leg held at absolute angle beta with deflection delta.

    Rows: [beta_deg, f, N]. Fig. 5's question: how the split between horizontal and vertical
    force changes with the leg's absolute angle (so with body pitch and COM height).
    """
    g = LegGeometry.from_params(params).as_array()
    k = legs * params.leg.spring_stiffness
    d = math.radians(deflection_deg)
    rows = []
    for b in leg_angles_deg:
        beta = math.radians(b)
        f, n = ground_force(g, beta, beta + d, torque, k, 0.0)
        rows.append((b, f, n))
    return np.array(rows)


def _leg_forces(params: RobotParams, s: LegForces, out: Path, name: str) -> StudyOutput:
    angles = np.arange(*s.leg_angle_deg_range)
    torque = s.torque
    rows = []
    curves = {}
    for d in s.deflections_deg:
        data = leg_forces(params, angles, d, torque, s.legs_per_model_leg)
        curves[d] = data
        for b, f, n in data:
            rows.append({"deflection_deg": d, "leg_angle_deg": b, "f": f, "N": n})
    csv_path = out / f"{name}.csv"
    write_csv(csv_path, rows)
    return StudyOutput("leg_forces", (s.title or name) + f"\n(motor torque {torque:g} N m)",
                       csv_path, out / f"{name}.png", {"curves": curves})
