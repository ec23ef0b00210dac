"""The result store of a batch: one directory that a killed batch resumes from.

```
DIR/batch.json              the manifest: config text and hash, master seed, package version,
                            git revision; written once, before any trial; a later run of a
                            different config into DIR is refused
DIR/trials/trial_0007.npz   one finished trial: its arrays (``hexleap.lab.trial`` names) and its
                            row (JSON, under ``__row__``); written to a temporary name and
                            renamed, so a file under this name is always complete
DIR/results.parquet         the results table (one row per finished trial, sorted by trial),
                            rebuilt from the trial files; the manifest is in its schema metadata
```

The results table (``results.parquet``), one row per finished trial, sorted by ``trial``:

============================  =======  ====================================================
column                        type     what
============================  =======  ====================================================
``trial``                     int64    the trial's index (0 .. N-1)
``seed``                      int64    the trial's own seed, from (master seed, index)
``kind``                      string   the trial kind (``run``, ``hurdle``, ``synthetic``)
``failed``                    bool     diverged, raised, or could not be stored
``reason``                    string   why it failed ("" if it did not)
``start_distance``            double   m, COM to the obstacle at t = 0
``planned_duration``          double   s, the simulated time asked for
``<section>.<key>`` ...       double   each value drawn per trial ([vary]), by its dotted name
                                       (``params.ground.friction``, ``gait.slow_angle_deg``)
every other row key           (typed)  what the trial kind measured (e.g. ``forward_speed``,
                                       ``cleared``, ``d_j``); null where a trial lacks it
============================  =======  ====================================================

Its schema metadata holds, under ``hexleap``, the manifest as JSON: ``config_name``,
``config_path``, ``config_text`` (the config with its base merged in), ``config_hash``,
``config_bases`` (the files its base came from), ``seed``, ``kind``, ``hexleap_version``,
``git_revision``, ``mujoco_version``, ``python``, ``created_utc``.

A trial counts as finished exactly when its ``trial_NNNN.npz`` exists: the trial files are the
truth, the Parquet table is derived from them (and rewritten atomically), so killing the batch
at any moment loses at most the trials still running.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from hexleap.errors import HexleapError
from hexleap.lab.trial import TrialOutcome

MANIFEST = "batch.json"
TRIALS_DIR = "trials"
RESULTS = "results.parquet"
ROW_KEY = "__row__"
METADATA_KEY = b"hexleap"
"""Schema metadata key of the Parquet table: the manifest as JSON."""
_TRIAL_RE = re.compile(r"^trial_(\d{4,})\.npz$")
FIRST_COLUMNS = ("trial", "seed", "kind", "failed", "reason")
"""Columns that lead the table; the drawn values and the trial's own row keys follow, sorted."""


def trial_path(root: Path, index: int) -> Path:
    return root / TRIALS_DIR / f"trial_{index:04d}.npz"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()  # what open() would give (mkstemp makes files private)


def _atomic_write(path: Path, write) -> None:
    """``write(fh)`` into a temporary file beside ``path``, fsync, rename over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _FILE_MODE)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python scalar JSON and Parquet store exactly."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def row_json(row: Mapping[str, Any]) -> str:
    # json writes floats with repr: a float survives the round trip bit for bit
    return json.dumps({k: _plain(v) for k, v in row.items()}, sort_keys=True)


class ResultStore:
    """A batch's results directory (see the module docstring)."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    # -- opening ------------------------------------------------------------------------------
    def open(self, manifest: Mapping[str, Any]) -> None:
        """Create the directory or reopen it to resume; refuse one that holds another batch.

        Never deletes anything but this store's own leftover temporary files."""
        root = self.root
        if root.exists() and not root.is_dir():
            raise HexleapError(f"--out {root} is an existing file, not a directory")
        existing = root / MANIFEST
        if existing.is_file():
            old = self.manifest()
            if old.get("config_hash") != manifest["config_hash"]:
                raise HexleapError(
                    f"{root} holds results of another config ({old.get('config_name')!r}, hash "
                    f"{str(old.get('config_hash'))[:12]}; this one is "
                    f"{manifest['config_hash'][:12]}); choose another --out (nothing was "
                    "deleted)")
        elif root.is_dir() and any(root.iterdir()):
            raise HexleapError(f"--out {root} is a non-empty directory without {MANIFEST}: not a "
                               "hexleap results directory; choose another --out (nothing was "
                               "deleted)")
        try:
            (root / TRIALS_DIR).mkdir(parents=True, exist_ok=True)
            if not existing.is_file():
                text = json.dumps(dict(manifest), indent=1, sort_keys=True).encode()
                _atomic_write(existing, lambda fh: fh.write(text))
        except OSError as exc:
            raise HexleapError(f"cannot write the results directory {root}: "
                               f"{exc.strerror or exc}") from None
        for tmp in (root / TRIALS_DIR).glob(".trial_*.tmp"):
            tmp.unlink(missing_ok=True)  # a write the kill interrupted: never counted

    def manifest(self) -> dict[str, Any]:
        path = self.root / MANIFEST
        try:
            return json.loads(path.read_text())
        except FileNotFoundError:
            raise HexleapError(f"{self.root} is not a batch results directory (no {MANIFEST})") \
                from None
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise HexleapError(f"{path} is not a valid batch manifest") from None

    # -- trials -------------------------------------------------------------------------------
    def finished(self) -> list[int]:
        """Indices of the finished trials (those whose trial file exists), sorted."""
        out = []
        for path in (self.root / TRIALS_DIR).glob("trial_*.npz"):
            m = _TRIAL_RE.match(path.name)
            if m:
                out.append(int(m.group(1)))
        return sorted(out)

    def save(self, index: int, outcome: TrialOutcome) -> None:
        """Write one trial's file atomically (row + arrays)."""
        arrays = {k: np.asarray(v) for k, v in outcome.arrays.items()}
        bad = [k for k, v in arrays.items() if v.dtype.hasobject]
        if bad:
            raise TypeError(f"array {bad[0]!r} holds Python objects; store numbers or strings")
        if ROW_KEY in arrays:
            raise HexleapError(f"array name {ROW_KEY!r} is reserved")
        arrays[ROW_KEY] = np.array(row_json(outcome.row))
        _atomic_write(trial_path(self.root, index), lambda fh: np.savez_compressed(fh, **arrays))

    def load(self, index: int, arrays: bool = True) -> TrialOutcome:
        path = trial_path(self.root, index)
        with np.load(path, allow_pickle=False) as z:
            row = json.loads(str(z[ROW_KEY]))
            data = {k: z[k] for k in z.files if k != ROW_KEY} if arrays else {}
        return TrialOutcome(row, data)

    def rows(self, indices: Iterable[int] | None = None) -> list[dict[str, Any]]:
        return [self.load(i, arrays=False).row
                for i in (self.finished() if indices is None else indices)]

    # -- the table ----------------------------------------------------------------------------
    def write_table(self, rows: Iterable[Mapping[str, Any]] | None = None) -> Path:
        """Rewrite ``results.parquet`` from ``rows`` (default: every trial file), atomically."""
        import pyarrow.parquet as pq

        table = results_table(self.rows() if rows is None else list(rows), self.manifest())
        path = self.root / RESULTS
        _atomic_write(path, lambda fh: pq.write_table(table, fh))
        return path

    def read_table(self):
        import pyarrow.parquet as pq

        return pq.read_table(self.root / RESULTS)


def _column_type(values: list[Any]):
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64()
    if present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.float64()
    return pa.string()


def results_table(rows: list[Mapping[str, Any]], manifest: Mapping[str, Any]):
    """The Parquet table: one row per trial, sorted by ``trial``; a key a trial lacks is null.

    Columns: ``FIRST_COLUMNS``, then every other key in sorted order (the drawn values under
    their dotted names, e.g. ``params.ground.friction``, and the trial's measurements)."""
    import pyarrow as pa

    rows = sorted((dict((k, _plain(v)) for k, v in r.items()) for r in rows),
                  key=lambda r: r["trial"])
    keys = {k for r in rows for k in r}
    names = [k for k in FIRST_COLUMNS if k in keys] + sorted(keys - set(FIRST_COLUMNS))
    columns = {}
    for name in names:
        values = [r.get(name) for r in rows]
        typ = _column_type(values)
        if typ == pa.string():
            values = [None if v is None else str(v) for v in values]
        elif typ == pa.float64():
            values = [None if v is None else float(v) for v in values]
        columns[name] = pa.array(values, type=typ)
    table = pa.table(columns) if columns else pa.table({"trial": pa.array([], pa.int64())})
    meta = json.dumps(dict(manifest), sort_keys=True).encode()
    return table.replace_schema_metadata({METADATA_KEY: meta})


def table_manifest(table) -> dict[str, Any]:
    """The manifest stored in a results table's schema metadata."""
    meta = table.schema.metadata or {}
    return json.loads(meta[METADATA_KEY]) if METADATA_KEY in meta else {}
