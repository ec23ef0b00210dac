"""Success maps: how many trials clear, over a grid of two settings, run as one batch.

``hexleap lab map CONFIG --x KEY=LO:HI:N --y KEY=LO:HI:N --trials-per-cell K --out DIR``

A map is a batch (:mod:`hexleap.lab.batch`) of N x M x K trials. Trial ``i`` is the
``i mod K``-th trial of cell ``(ix, iy) = ((i // K) mod N, i // (N K))``; the axes are two
``[vary]`` lists of the batch config (:mod:`hexleap.lab.batch_config`), x's ``every = K``,
y's ``every = N K``, so each trial has its fixed x and y values and its own seed (from the
master seed and its index, as in any batch). It runs on the batch's Dask code path (a local
cluster, or ``--scheduler``), stores what a batch stores in DIR and resumes like one: a map
killed and run again runs only the trials not stored; a DIR of another map or batch is refused
(:func:`check_out`). A failed trial counts as not cleared; its reason is in the results table
and in the cell's ``failures``.

An axis is ``KEY=LO:HI:N``: N values evenly from LO to HI (both included, LO below HI; one
value, N = 1, is the midpoint, and LO may equal HI). KEY is any dotted name a batch config's
``[vary]`` accepts (``trial.start_distance`` or, the same in a leap trial,
``leap.start_distance``; ``params.ground.friction``, ``params.body.mass``,
``gait.slow_angle_deg``, ...); an axis replaces the config's ``[set]`` or ``[vary]`` of the
same name. Every bad axis is a one-line error before any trial runs.

CONFIG is either

* a **leap experiment** (a ``[leap]`` table, no batch tables; ``experiments/hurdle.toml``):
  the map's trials are of kind ``leap`` (the bare leap, its record: :mod:`hexleap.lab.kinds`),
  ``[run] duration`` long (longer by the time to cover a farther start distance of an axis,
  at :data:`APPROACH_SPEED_SHARE` of the gait's speed), from ``[leap] start_distance``,
  master seed 0; or
* a **batch config** (``[batch]``, ``[trial]``, ``[set]`` or ``[vary]``) whose trials have a
  success key (kinds ``leap``, ``hurdle``, ``synthetic``: ``cleared``): its trials (an
  instrumented ``hurdle`` trial costs more time and disk), its master seed, its other draws.

Beside the batch's files DIR holds ``success_map.csv`` (:func:`write_map_csv`, one row per
cell) and ``success_map.png`` (drawn by :mod:`hexleap.report.map_figure`).
"""

from __future__ import annotations

import copy
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import read_config_files
from hexleap.lab.analysis import Interval, success_interval
from hexleap.lab.batch import BatchSummary, run_batch
from hexleap.lab.batch_config import (BATCH_TABLES, MAX_TRIALS, BatchConfig, _check_name,
                                      batch_config_from_dict, canonical_name)
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.lab.store import MANIFEST, ResultStore
from hexleap.lab.trial import TrialOutcome

MAX_AXIS_VALUES = 100
"""Most values along one axis (N, M)."""
MAX_PER_CELL = 10_000
"""Most trials in one cell (K)."""
CSV_NAME = "success_map.csv"
PNG_NAME = "success_map.png"
MAP_KIND = "leap"
"""The trial kind a leap experiment's map runs."""
_EXAMPLE = "params.ground.friction=0.7:1.3:4"
_FORM = f"KEY=LO:HI:N (e.g. {_EXAMPLE})"


@dataclass(frozen=True)
class Axis:
    """One axis of a map: ``n`` values of ``key`` from ``lo`` to ``hi``."""

    flag: str
    """The option that gave it (``--x``, ``--y``), for errors."""
    key: str
    lo: float
    hi: float
    n: int

    @property
    def values(self) -> tuple[float, ...]:
        if self.n == 1:
            return (0.5 * (self.lo + self.hi),)
        return tuple(float(v) for v in np.linspace(self.lo, self.hi, self.n))

    @property
    def text(self) -> str:
        return f"{self.key}={self.lo:g}:{self.hi:g}:{self.n}"


def parse_axis(flag: str, text: Any) -> Axis:
    """``KEY=LO:HI:N`` as an :class:`Axis`, or a one-line error naming ``flag``."""
    where = f"{flag} {text!r}"
    if not isinstance(text, str) or "=" not in text:
        raise HexleapError(f"{where} must be {_FORM}")
    key, _, spec = text.partition("=")
    key = key.strip()
    parts = spec.split(":")
    if len(parts) != 3:
        raise HexleapError(f"{where}: {spec!r} must be LO:HI:N, three fields (e.g. "
                           f"{_EXAMPLE})")
    try:
        _check_name(key, flag)
    except HexleapError as exc:
        raise HexleapError(str(exc).replace(f"{flag} {key!r}", f"{where}: the key {key!r}"))
    if key == "trial.seed":
        raise HexleapError(f"{where}: a map's trials have their own seeds; trial.seed is not "
                           "an axis")
    bounds = []
    for name, field in zip(("LO", "HI"), parts[:2]):
        try:
            value = float(field)
        except ValueError:
            raise HexleapError(f"{where}: {name} {field.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise HexleapError(f"{where}: {name} {field.strip()!r} is not a finite number")
        bounds.append(value)
    lo, hi = bounds
    try:
        n = int(parts[2])
    except ValueError:
        raise HexleapError(f"{where}: N {parts[2].strip()!r} is not a whole number") from None
    if not 1 <= n <= MAX_AXIS_VALUES:
        raise HexleapError(f"{where}: N {n} must be in [1, {MAX_AXIS_VALUES}]")
    if lo > hi or (lo == hi and n > 1):
        raise HexleapError(f"{where}: LO {lo:g} must be below HI {hi:g}"
                           + (" (an axis runs upward)" if lo > hi else
                              " (one value: N = 1)"))
    return Axis(flag, key, lo, hi, n)


@dataclass(frozen=True)
class SuccessMap:
    """A map as the batch it runs: :attr:`config` (N x M x K trials) and its axes."""

    config: BatchConfig
    x: Axis
    y: Axis
    per_cell: int
    source: str
    """What CONFIG was: ``"leap experiment"`` or ``"batch config"``."""
    success: str
    """The row key counted (``cleared``)."""

    @property
    def trials(self) -> int:
        return self.x.n * self.y.n * self.per_cell

    def cell(self, index: int) -> tuple[int, int]:
        """(ix, iy) of trial ``index``."""
        k = self.per_cell
        return (index // k) % self.x.n, index // (k * self.x.n)


def _tables(path: Path) -> tuple[dict, tuple[Path, ...], str, tuple[float, float] | None]:
    """The config's tables, its files, what it is, and for a leap experiment its start
    distance and a slow approach speed [m, m/s] (:func:`_leap_duration`)."""
    data, files = read_config_files(path, "map config")
    if any(t in data for t in BATCH_TABLES):
        return data, files, "batch config", None
    if "leap" not in data:
        raise HexleapError(f"{path}: neither a leap experiment (a [leap] table) nor a batch "
                           f"config ({', '.join(f'[{t}]' for t in BATCH_TABLES)}): nothing "
                           "to map")
    from hexleap.sim.leap_config import leap_config_from_dict, nominal_speed

    try:
        config, leap = leap_config_from_dict(copy.deepcopy(data), path.parent)
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    if leap.sweep_starts:
        raise HexleapError(f"{path}: [leap] sweep_starts makes it a sweep, whose starts and "
                           "seeds are its own; map the experiment it is based on")
    data["trial"] = {"kind": MAP_KIND, "duration": config.run.duration,
                     "start_distance": leap.start_distance, "instruments": []}
    run_on = (leap.start_distance, APPROACH_SPEED_SHARE * nominal_speed(leap, config.gait))
    return data, files, "leap experiment", run_on

APPROACH_SPEED_SHARE = 0.7
"""The approach from rest, regulated strides included, covers ground at no less than this
share of the gait's running speed: a leap map's trial from d m further runs d / (this x the
speed) s longer than the experiment's ``[run] duration``."""


def _leap_duration(data: dict, axes, run_on: tuple[float, float] | None) -> None:
    """Lengthen a leap experiment's trials (``run_on``: its start distance and approach
    speed) for the farthest start an axis asks for, so each reaches its leap."""
    if run_on is None:
        return
    start, speed = run_on
    far = max([a.hi for a in axes if canonical_name(MAP_KIND, a.key) == "trial.start_distance"],
              default=start)
    if far > start:
        data["trial"]["duration"] = round(data["trial"]["duration"] + (far - start) / speed, 2)


def _with_axes(data: dict, kind: str, axes: list[tuple[Axis, int]], trials: int) -> dict:
    """``data`` with its batch tables set for ``axes`` ((axis, every) pairs)."""
    data = copy.deepcopy(data)
    ours = {canonical_name(kind, a.key) for a, _ in axes}
    for table in ("set", "vary"):
        data[table] = {k: v for k, v in data.get(table, {}).items()
                       if canonical_name(kind, k) not in ours}
    for axis, every in axes:
        data["vary"][axis.key] = {"values": list(axis.values), "every": every}
    data["batch"] = {**data.get("batch", {}), "trials": trials}
    return data


def _validate(config: BatchConfig, indices) -> None:
    kind = TRIAL_KINDS[config.kind]
    for i in indices:
        kind.validate(config.spec(i))


def map_config(path: str | Path, x: Axis, y: Axis, per_cell: int) -> SuccessMap:
    """The map of CONFIG ``path`` over ``x`` and ``y``, ``per_cell`` trials a cell; every
    mistake (the config's, an axis's) a one-line error, before any trial."""
    path = Path(path)
    if not isinstance(per_cell, int) or isinstance(per_cell, bool) or \
            not 1 <= per_cell <= MAX_PER_CELL:
        raise HexleapError(f"--trials-per-cell {per_cell!r} must be a whole number in "
                           f"[1, {MAX_PER_CELL}]")
    data, files, source, run_on = _tables(path)
    _leap_duration(data, (x, y), run_on)
    kind = data.get("trial", {}).get("kind", "run") if isinstance(data.get("trial"), dict) \
        else "run"
    if canonical_name(kind, x.key) == canonical_name(kind, y.key):
        raise HexleapError(f"--x {x.key} and --y {y.key} are the same setting: a map needs two")
    trials = x.n * y.n * per_cell
    if trials > MAX_TRIALS:
        raise HexleapError(f"{x.n} x {y.n} cells x {per_cell} trials = {trials} trials; at "
                           f"most {MAX_TRIALS}")

    def build(axes, n) -> BatchConfig:
        try:
            return batch_config_from_dict(_with_axes(data, kind, axes, n), path, files[1:])
        except HexleapError as exc:
            raise HexleapError(f"{path}: {exc}") from None

    base = build([], 1)
    try:
        _validate(base, [0])
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    spec0 = base.spec(0)
    success = TRIAL_KINDS[base.kind].success
    key = success(spec0) if success is not None else None
    if key is None:
        raise HexleapError(f"{path}: its '{base.kind}' trials say nothing of success (no "
                           "'cleared'): map a leap experiment, or a batch of kind 'leap' or "
                           "'hurdle' that runs each leap to its end")
    for axis in (x, y):  # each axis alone at both ends: its mistakes named by its flag
        lone = Axis(axis.flag, axis.key, axis.lo, axis.hi, 2)
        try:
            _validate(build([(lone, 1)], 2), [0, 1])
        except HexleapError as exc:
            raise HexleapError(f"{axis.flag} {axis.text}: {exc}") from None
    config = build([(x, per_cell), (y, per_cell * x.n)], trials)
    return SuccessMap(config, x, y, per_cell, source, key)


# -- the cells ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    ix: int
    iy: int
    x: float
    y: float
    trials: int
    cleared: int
    failed: int
    failures: tuple[str, ...]
    """``trial N: reason`` of each failed trial."""

    @property
    def interval(self) -> Interval:
        """The cleared share's 95 % interval (Clopper-Pearson; :mod:`hexleap.lab.analysis`)."""
        return success_interval(self.cleared, self.trials)

    @property
    def share(self) -> float:
        return self.cleared / self.trials if self.trials else math.nan


def map_cells(smap: SuccessMap, rows) -> list[Cell]:
    """The cells (y-major: every x of the first y, then the next) from the map's result rows:
    a trial counts when its row says ``smap.success`` true; a failed trial is not cleared,
    its reason kept."""
    counts = np.zeros((smap.y.n, smap.x.n, 2), int)
    failures: dict[tuple[int, int], list[str]] = {}
    for row in rows:
        i = int(row["trial"])
        if not 0 <= i < smap.trials:
            continue  # (a batch's own directory never holds more; be safe)
        ix, iy = smap.cell(i)
        counts[iy, ix, 0] += 1
        if row.get("failed"):
            failures.setdefault((ix, iy), []).append(f"trial {i}: {row.get('reason') or '?'}")
        elif row.get(smap.success) is None:
            failures.setdefault((ix, iy), []).append(f"trial {i}: no {smap.success!r} in its "
                                                     "row")
        elif bool(row[smap.success]):
            counts[iy, ix, 1] += 1
    return [Cell(ix, iy, xv, yv, int(counts[iy, ix, 0]), int(counts[iy, ix, 1]),
                 len(failures.get((ix, iy), [])), tuple(failures.get((ix, iy), [])))
            for iy, yv in enumerate(smap.y.values) for ix, xv in enumerate(smap.x.values)]


CSV_COLUMNS = ("trials", "cleared", "failed", "share", "ci_low", "ci_high", "failures")
"""After the two axis values (columns named by their keys): the cell's trial count, cleared
count, failed count (counted not cleared), cleared / trials, its 95 % Clopper-Pearson
interval, and each failed trial's ``trial N: reason`` joined by `` | ``."""


def write_map_csv(smap: SuccessMap, cells: list[Cell], path: str | Path) -> Path:
    """``success_map.csv``: one row per cell (:data:`CSV_COLUMNS`)."""
    from hexleap.files import writing

    path = Path(path)
    with writing(path, "success map"), open(path, "w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh)
        out.writerow([smap.x.key, smap.y.key, *CSV_COLUMNS])
        for c in cells:
            ci = c.interval
            out.writerow([repr(c.x), repr(c.y), c.trials, c.cleared, c.failed,
                          f"{c.share:.4f}" if c.trials else "", f"{ci.low:.4f}",
                          f"{ci.high:.4f}", " | ".join(c.failures)])
    return path


def read_map_csv(path: str | Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@dataclass
class MapResult:
    smap: SuccessMap
    cells: list[Cell]
    csv: Path
    batch: BatchSummary


def check_out(smap: SuccessMap, out: str | Path) -> None:
    """Refuse (a one-line error, before any trial) a results directory that holds another map
    or batch, or where the CSV or the figure cannot be written; one of this map's own is
    resumed. (A directory that is not there yet is created and checked by the batch.)"""
    from hexleap.files import check_output_file

    store = ResultStore(out)
    if store.root.is_dir():
        for name in (CSV_NAME, PNG_NAME):
            check_output_file(store.root / name, "--out")
    if not (store.root / MANIFEST).is_file():
        return
    if store.manifest().get("config_hash") != smap.config.config_hash:
        raise HexleapError(f"{store.root} holds another map or batch (its config, axes or "
                           "trials per cell differ); choose another --out, or give that map's "
                           "own command to resume it (nothing was deleted)")


def run_map(smap: SuccessMap, out: str | Path, workers: int = 2, scheduler: str | None = None,
            progress: bool = True,
            on_result: Callable[[int, TrialOutcome], None] | None = None) -> MapResult:
    """Run (or resume) the map's batch into ``out`` and write its CSV there."""
    check_out(smap, out)
    summary = run_batch(smap.config, out, workers=workers, scheduler=scheduler,
                        progress=progress, on_result=on_result)
    store = ResultStore(out)
    cells = map_cells(smap, store.rows(range(smap.trials)))
    path = write_map_csv(smap, cells, store.root / CSV_NAME)
    return MapResult(smap, cells, path, summary)
