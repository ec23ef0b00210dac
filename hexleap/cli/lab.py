"""``hexleap lab run``, the main job: a batch, its report, and a rerun recording of one trial
(from its stored full state, not run again), telling the user where each is and how to open
it; and ``hexleap lab bench`` (trials per second on 1 and 2 workers).

```
out/<config name>/              the batch's results directory (``hexleap report`` reads it)
out/<config name>/report/       report.html, report.md and the figures
out/<config name>/trial_NNNN.rrd  the recording (``rerun out/<config name>/trial_NNNN.rrd``)
```
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hexleap.cli.batch import DEFAULT_OUT, add_batch_args
from hexleap.cli.report import PAPER_NUMBERS_HELP

_REPO = Path(__file__).resolve().parents[2]
DEFAULT_LAB_CONFIG = _REPO / "experiments" / "lab_default.toml"


def run_main_job(config_path: str | Path, out: Path | None = None, trials: int | None = None,
                 workers: int = 2, progress: bool = True, filmstrip: bool = True,
                 paper_numbers: str | Path | None = None) -> dict:
    """Batch, report, recording; returns where each went."""
    from hexleap.lab.batch import run_batch
    from hexleap.lab.batch_config import load_batch_config
    from hexleap.lab.recording import record_stored_trial
    from hexleap.lab.store import ResultStore
    from hexleap.report.lab_report import write_report
    from hexleap.report.paper_numbers import load_paper_numbers

    config = load_batch_config(config_path)
    load_paper_numbers(paper_numbers)  # a bad file is said now, not after the batch
    out = Path(out) if out else DEFAULT_OUT / config.name
    summary = run_batch(config, out, trials=trials, workers=workers, progress=progress)
    print(f"batch:     {summary.trials} trials of kind '{config.kind}' in {out} "
          f"({summary.ran} run now, {summary.failed} failed) in {summary.wall_s:.0f} s; "
          f"table {summary.table}")
    html, md = write_report(out, out / "report", paper_numbers=paper_numbers,
                            filmstrip=filmstrip)
    print(f"report:    {html}  (open it in a browser: {html.resolve().as_uri()}; Markdown "
          f"twin {md.name})")
    store = ResultStore(out)
    ok = [r["trial"] for r in store.rows() if not r.get("failed")]
    rrd = None
    if ok:
        first = ok[0]
        rrd = record_stored_trial(config.spec(first), store.load(first),
                                  out / f"trial_{first:04d}.rrd")
    if rrd is not None:
        print(f"recording: {rrd}  (view it: rerun {rrd})")
    else:
        print("recording: not made -- " + ("every trial failed (see the report)" if not ok else
              f"'{config.kind}' trials have no MuJoCo scene to record"))
    return {"out": out, "report": html, "markdown": md, "recording": rrd,
            "summary": summary}


def _lab_run(args: argparse.Namespace) -> int:
    run_main_job(args.config, Path(args.out) if args.out else None, trials=args.trials,
                 workers=args.workers, progress=not args.no_progress,
                 paper_numbers=args.paper_numbers)
    return 0


def _lab_bench(args: argparse.Namespace) -> int:
    from hexleap.lab.bench import bench

    print(bench(args.config, trials=args.trials, duration=args.duration,
                repeat=args.repeat).report())
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="lab_cmd", required=True)
    p = sub.add_parser("run", help="the default lab experiment end to end",
                       description="Batch, report and one recording of a lab experiment "
                       "(default: experiments/lab_default.toml).")
    p.add_argument("config", metavar="CONFIG.toml", nargs="?",
                   default=str(DEFAULT_LAB_CONFIG))
    p.add_argument("--out", metavar="DIR", help="default: out/<config name>")
    add_batch_args(p)
    p.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
    p.set_defaults(func=_lab_run)
    p = sub.add_parser("bench", help="trials per second with 1 and 2 Dask workers",
                       description="Run the same trials on 1 and on 2 local workers; print "
                       "trials per second, their ratio, the CPU.")
    p.add_argument("config", metavar="CONFIG.toml", nargs="?",
                   default=str(DEFAULT_LAB_CONFIG))
    p.add_argument("--trials", type=int, default=6, metavar="N")
    p.add_argument("--duration", type=float, metavar="S", help="override [trial] duration")
    p.add_argument("--repeat", type=int, default=2, metavar="R",
                   help="runs of each setting; the best rate counts (default: 2)")
    p.set_defaults(func=_lab_bench)
