"""Batch experiments on Dask distributed: many trials, in parallel, resumable.

:func:`run_batch` derives every trial's spec from the config (:mod:`hexleap.lab.batch_config`),
skips the trials the results directory already holds, and runs the rest on a Dask cluster: a
``LocalCluster`` of single-threaded worker processes by default, or the scheduler at
``scheduler`` (``tcp://HOST:PORT``) -- one code path. Each result is written by this process
(the client) as it arrives (:mod:`hexleap.lab.store`), so workers need no access to the results
directory. :func:`execute` is what a worker runs: it never raises, a trial that diverges or
raises is a failed row with its reason. :func:`hexleap.cluster.dask_client` is the client set-up
every Dask command shares.
"""

from __future__ import annotations

import os
import platform
import sys
import time
import traceback
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError, Interrupted
from hexleap.lab.batch_config import BatchConfig, check_trials
from hexleap.cluster import dask_client, git_revision
from hexleap.progress import bar_stream
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.lab.store import ResultStore
from hexleap.lab.trial import TrialOutcome, TrialSpec

MAX_WORKERS = 256
"""Most local Dask worker processes a batch starts (--workers)."""

TABLE_REWRITE_S = 2.0
"""Rewrite the Parquet table at most this often while trials arrive [s] (and at the end)."""



def execute(spec: TrialSpec) -> TrialOutcome:
    """Run one trial on whichever process this is; every exception becomes a failed row."""

    try:
        outcome = TRIAL_KINDS[spec.kind].run(spec)
        if not isinstance(outcome, TrialOutcome):
            raise TypeError(f"trial kind {spec.kind!r} returned {type(outcome).__name__}, not "
                            "a TrialOutcome")
        for key, value in spec.row().items():
            outcome.row.setdefault(key, value)
        return outcome
    except Exception as exc:  # noqa: BLE001 -- a trial must never take the batch down
        last = traceback.extract_tb(exc.__traceback__)[-1:] or [None]
        where = f" ({Path(last[0].filename).name}:{last[0].lineno})" if last[0] else ""
        return TrialOutcome({**spec.row(), "failed": True,
                             "reason": f"{type(exc).__name__}: {exc}{where}"})


def manifest(config: BatchConfig) -> dict:
    """Run metadata: stored as ``batch.json`` and in the Parquet schema metadata."""
    import mujoco

    import hexleap

    return {"config_name": config.name, "config_path": str(config.path.resolve()),
            "config_text": config.text, "config_hash": config.config_hash,
            "config_bases": ", ".join(str(p.resolve()) for p in config.bases),
            "seed": config.seed, "kind": config.kind, "hexleap_version": hexleap.__version__,
            "git_revision": git_revision(), "mujoco_version": mujoco.__version__,
            "python": platform.python_version(),
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}


@dataclass
class BatchSummary:
    out: Path
    trials: int
    ran: int
    """Trials run by this call (the others were already in the results directory)."""
    failed: int
    """Failed trials among all finished ones."""
    wall_s: float
    table: Path


def run_batch(config: BatchConfig, out: str | Path, trials: int | None = None,
              workers: int = 2, scheduler: str | None = None, progress: bool = True,
              on_result: Callable[[int, TrialOutcome], None] | None = None) -> BatchSummary:
    """Run trials ``0 .. trials-1`` of ``config`` into ``out`` (resuming what is there)."""

    n = check_trials(config.trials if trials is None else trials)
    check_number("--workers", workers, lo=1, hi=MAX_WORKERS, integer=True)
    specs = [config.spec(i) for i in range(n)]
    kind = TRIAL_KINDS[config.kind]
    for spec in specs:  # a mistake in a drawn value is the config's, not a failed trial
        try:
            kind.validate(spec)
        except HexleapError as exc:
            drawn = ", ".join(f"{k} = {v}" for k, v in spec.values.items())
            raise HexleapError(f"{config.path}: trial {spec.index}"
                               f"{f' ({drawn})' if drawn else ''}: {exc}") from None
    if scheduler:  # a bounded look: Dask's own connect can hang on a peer that is not one
        from hexleap.cluster import check_scheduler
        scheduler = check_scheduler(scheduler)
    store = ResultStore(out)
    meta = manifest(config)
    store.open(meta)
    done = set(store.finished())
    old = store.manifest()
    if done and old.get("git_revision") != meta["git_revision"]:
        print(f"hexleap: note: resuming {len(done)} trials made by git revision "
              f"{old.get('git_revision') or 'unknown'} with {meta['git_revision'] or 'unknown'}",
              file=sys.stderr)
    todo = [s for s in specs if s.index not in done]
    t0 = time.perf_counter()
    rows = {i: r for i, r in zip(sorted(done), store.rows(sorted(done)))}
    if todo:
        _run_todo(todo, store, rows, n, workers, scheduler, progress, on_result)
    table = store.write_table(rows.values())
    failed = sum(bool(r.get("failed")) for r in rows.values())
    return BatchSummary(store.root, n, len(todo), failed, time.perf_counter() - t0, table)


def _run_todo(todo: list[TrialSpec], store: ResultStore, rows: dict, n: int, workers: int,
              scheduler: str | None, progress: bool,
              on_result: Callable[[int, TrialOutcome], None] | None) -> None:
    """Run ``todo`` on a fresh client; a Ctrl-C stops it cleanly: the trials stored stay
    stored (each file is whole or absent), the table is rewritten from them, and
    :class:`~hexleap.errors.Interrupted` says how many there are and how to resume."""

    def interrupted() -> Interrupted:
        stored = len(store.finished())
        try:
            store.write_table(store.rows(store.finished()))
        except Exception:  # noqa: BLE001 -- the table is rebuilt on the next run anyway
            pass
        return Interrupted(f"interrupted: {stored} of {n} trials stored in {store.root}; "
                           "run the same command again to resume")

    with dask_client(min(workers, len(todo)), scheduler, interrupted) as client:
        run_on_client(client, todo, store, rows, progress, n - len(todo), n, on_result)


def _save(store: ResultStore, spec: TrialSpec, outcome: TrialOutcome) -> TrialOutcome:
    """Save the trial; an outcome that cannot be stored (e.g. an object array) is saved as a
    failed row instead. A full or unwritable disk stops the batch (finished trials stay)."""
    try:
        store.save(spec.index, outcome)
        return outcome
    except OSError as exc:
        raise HexleapError(f"cannot write trial {spec.index} into {store.root}: "
                           f"{exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 -- one bad record must not lose the others
        failed = TrialOutcome({**spec.row(), "failed": True,
                               "reason": f"result not storable: {type(exc).__name__}: {exc}"})
        store.save(spec.index, failed)
        return failed


def run_on_client(client, todo: list[TrialSpec], store: ResultStore, rows: dict,
                  progress: bool = False, initial: int = 0, total: int | None = None,
                  on_result: Callable[[int, TrialOutcome], None] | None = None) -> None:
    """Run ``todo`` on a Dask ``client``; save each outcome (and its row into ``rows``) as it
    arrives."""
    from distributed import as_completed
    from tqdm import tqdm

    total = len(todo) + initial if total is None else total
    bar = tqdm(total=total, initial=initial, unit="trial", disable=not progress,
               file=bar_stream(), dynamic_ncols=True)
    last_table = time.perf_counter()
    try:
        futures = {client.submit(execute, spec, pure=False,
                                 key=f"hexleap-trial-{spec.index}-{os.getpid()}"): spec
                   for spec in todo}
        for future in as_completed(futures):
            spec = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 -- e.g. the worker process died
                outcome = TrialOutcome({**spec.row(), "failed": True,
                                        "reason": f"worker lost: {type(exc).__name__}: {exc}"})
            outcome = _save(store, spec, outcome)
            rows[spec.index] = outcome.row
            if on_result:
                on_result(spec.index, outcome)
            bar.update(1)
            if outcome.failed:
                bar.set_postfix_str(f"trial {spec.index} failed")
            if time.perf_counter() - last_table > TABLE_REWRITE_S:
                store.write_table(rows.values())
                last_table = time.perf_counter()
            future.release()
    finally:
        bar.close()
