"""A leap sweep: one trial per start distance (and seed) of a leap config's ``sweep_starts``,
and the summary of the set (cleared count, d_j spread, landing pitch range, by lead tripod and
by what the regulation did).

Two ways to run it, the same records (each trial's ``hexleap sim run`` record and its seed):

* :func:`run_sweep`: in this process, one trial after another on one compiled scene (what
  ``hexleap sim run SWEEP.toml`` does without ``--workers``, ``--scheduler`` or ``--out``);
* :func:`run_sweep_batch`: as a batch (:mod:`hexleap.lab.batch`) of bare ``leap`` trials
  (:mod:`hexleap.lab.kinds`), trial i from ``sweep_starts[i]`` with ``sweep_seeds[i]``, on
  the batch's Dask code path (a local cluster of ``workers`` processes, or ``scheduler``).
  A trial that raises or whose worker dies is a failed record with its reason; the others
  are kept. Its results directory (``out``, else a temporary one) is a batch's: a sweep
  killed and run again into the same ``out`` runs only the trials not stored; an ``out`` of
  another sweep or batch is refused.
"""

from __future__ import annotations

import copy
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from hexleap.errors import HexleapError
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_analysis import plain
from hexleap.sim.leap_config import LeapSettings, leap_sequence
from hexleap.sim.leap_trial import LeapTrial


def run_sweep(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
              duration: float | None = None) -> dict:
    """One trial per sweep start (and seed): the records and a summary (cleared count, d_j
    mean and spread, landing pitch range)."""
    starts = leap.sweep_starts
    if not starts:
        raise HexleapError("[leap] sweep_starts: not set, so the config is not a sweep")
    seeds = leap.sweep_seeds or tuple([config.run.seed] * len(starts))  # (LeapSettings
    # checks one seed per start)
    seq, seq_b = leap_sequence(config, leap, base), leap_sequence(config, leap, base, "B")
    model = None
    rows = []
    for sd, seed in zip(starts, seeds):
        c = config.with_changes(run={"seed": seed})
        trial = LeapTrial(c, replace(leap, start_distance=sd), base, seq, model, seq_b)
        model = trial.sim.model  # one compiled scene for the whole sweep
        trial.advance(int(round((c.run.duration if duration is None else duration)
                                / trial.sim.control_dt)))
        rows.append(trial.result(predict=True).to_dict() | {"seed": seed})
    return {"summary": sweep_summary(rows, starts), "trials": rows}


def sweep_summary(rows: list[dict], starts) -> dict:
    """The summary of a sweep's records ``rows`` (a failed record without a leap counts as not
    cleared and adds nothing else)."""
    leaps = [r for r in rows if "d_j" in r]  # a trial that raised has no leap record
    dj = np.array([r["d_j"] for r in leaps if r["d_j"] is not None])
    # d_j against the target its own plan regulated to (two leads, two targets)
    err = np.array([r["d_j"] - r["regulation"]["target_d_j"] for r in leaps
                    if r["d_j"] is not None and r["regulation"].get("target_d_j") is not None])
    lp = [r["landing_pitch_deg"] for r in leaps if r["landing_pitch_deg"] is not None]
    summary = {"trials": len(rows), "cleared": sum(r["cleared"] for r in leaps),
               "failed": sum(bool(r.get("failed")) for r in rows),
               "resumed_running": sum(r["resumed_running"] for r in leaps),
               "d_j_mean": float(dj.mean()) if len(dj) else None,
               "d_j_std": float(dj.std(ddof=1)) if len(dj) > 1 else None,
               "d_j_error_std": float(err.std(ddof=1)) if len(err) > 1 else None,
               "d_j_error_max": float(np.abs(err).max()) if len(err) else None,
               "start_span": float(max(starts) - min(starts)),
               "cleared_by_lead": {lead: [sum(r["cleared"] for r in leaps
                                              if r["lead_tripod"] == lead),
                                          sum(r["lead_tripod"] == lead for r in leaps)]
                                   for lead in ("A", "B")},
               "cleared_by_regulation": {
                   change: [sum(r["cleared"] for r in leaps
                                if r["regulation"].get("change") == change),
                            sum(r["regulation"].get("change") == change for r in leaps)]
                   for change in ("shortened", "lengthened", "nominal")},
               "landing_pitch_deg_range": [min(lp), max(lp)] if lp else None}
    return plain(summary)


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
