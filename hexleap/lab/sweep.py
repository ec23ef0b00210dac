"""A leap sweep run as a batch: the same records as :func:`hexleap.sim.leap_sweep.run_sweep`.

:func:`run_sweep_batch` runs a batch (:mod:`hexleap.lab.batch`) of bare ``leap`` trials
(:mod:`hexleap.lab.kinds`), trial i from ``sweep_starts[i]`` with ``sweep_seeds[i]``, on the
batch's Dask code path (a local cluster of ``workers`` processes, or ``scheduler``). A trial
that raises or whose worker dies is a failed record with its reason; the others are kept. Its
results directory (``out``, else a temporary one) is a batch's: a sweep killed and run again
into the same ``out`` runs only the trials not stored; an ``out`` of another sweep or batch is
refused.
"""

from __future__ import annotations

import copy
import tempfile
from pathlib import Path
from typing import Callable

from hexleap.errors import HexleapError
from hexleap.sim.leap_sweep import sweep_summary


SWEEP_KIND = "leap"
"""The batch trial kind a sweep's trials are: the bare leap, its record (``hexleap sim run``'s)."""


def sweep_batch_config(path: str | Path, duration: float | None = None):
    """The sweep config ``path`` as a batch config: trial i of kind :data:`SWEEP_KIND` from
    ``sweep_starts[i]`` with ``sweep_seeds[i]`` (else ``[run] seed``), ``duration`` (default
    ``[run] duration``) long; every mistake a one-line error naming the file."""
    from hexleap.files import read_config_files
    from hexleap.lab.batch_config import batch_config_from_dict
    from hexleap.sim.leap_config import leap_config_from_dict

    path = Path(path)
    data, files = read_config_files(path, "config file")
    try:
        config, leap = leap_config_from_dict(copy.deepcopy(data), path.parent)
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    starts = leap.sweep_starts
    if not starts:
        raise HexleapError(f"{path}: [leap] sweep_starts: not set, so the config is not a sweep")
    seeds = leap.sweep_seeds or tuple([config.run.seed] * len(starts))
    data["leap"] = {k: v for k, v in data["leap"].items()
                    if k not in ("sweep_starts", "sweep_seeds")}  # the batch draws them
    data["trial"] = {"kind": SWEEP_KIND, "start_distance": starts[0], "instruments": [],
                     "duration": config.run.duration if duration is None else duration}
    data["vary"] = {"trial.start_distance": {"values": [float(sd) for sd in starts]},
                    "trial.seed": {"values": [int(seed) for seed in seeds]}}
    data["batch"] = {"trials": len(starts)}
    try:
        return batch_config_from_dict(data, path, files[1:])
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None


def sweep_record(row: dict, record: dict | None) -> dict:
    """A stored sweep trial as :func:`run_sweep`'s record: the leap's record and its seed, or,
    for a trial that raised before it had one, its start, seed, and why it failed."""
    if record is None:
        return {"start_distance": row["start_distance"], "seed": row["seed"], "failed": True,
                "error": row.get("reason") or "?", "cleared": False}
    return record | {"seed": row["seed"]}


def run_sweep_batch(path: str | Path, duration: float | None = None,
                    out: str | Path | None = None, workers: int = 2,
                    scheduler: str | None = None, progress: bool = True,
                    on_result: Callable | None = None) -> dict:
    """The sweep config ``path`` run as a batch (:func:`sweep_batch_config`) into ``out``
    (resumed if it holds this sweep's trials; None: a temporary directory, removed after):
    :func:`run_sweep`'s records and summary, and ``out`` and the batch's counts."""
    from hexleap.lab.batch import run_batch
    from hexleap.lab.kinds import leap_record
    from hexleap.lab.store import ResultStore

    batch = sweep_batch_config(path, duration)
    with tempfile.TemporaryDirectory(prefix="hexleap-sweep-") as tmp:
        root = Path(out) if out is not None else Path(tmp) / "sweep"
        summary = run_batch(batch, root, workers=workers, scheduler=scheduler,
                            progress=progress, on_result=on_result)
        store = ResultStore(root)
        rows = []
        for i in range(batch.trials):
            stored = store.load(i)
            rows.append(sweep_record(stored.row, leap_record(stored)))
    starts = [batch.spec(i).start_distance for i in range(batch.trials)]
    return {"summary": sweep_summary(rows, starts), "trials": rows,
            "out": str(root) if out is not None else None, "ran": summary.ran}
