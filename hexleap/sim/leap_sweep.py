"""A leap sweep: one trial per start distance (and seed) of a leap config's ``sweep_starts``,
and the summary of the set (cleared count, d_j spread, landing pitch range, by lead tripod and
by what the regulation did).

:func:`run_sweep` runs it in this process, one trial after another on one compiled scene
(what ``hexleap sim run SWEEP.toml`` does without ``--workers``, ``--scheduler`` or
``--out``); :func:`hexleap.lab.sweep.run_sweep_batch` runs the same trials as a batch on
Dask, to the same records (each trial's ``hexleap sim run`` record and its seed), summed up
by the same :func:`sweep_summary`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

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
