"""``hexleap batch``, ``hexleap report`` and ``hexleap lab ...``: the virtual lab's commands.

:mod:`hexleap.cli` registers this module under three names; :func:`register` adds the
arguments of the one it is called for (the parser's ``prog`` ends with the name).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hexleap.errors import HexleapError

_REPO = Path(__file__).resolve().parents[2]
DEFAULT_LAB_CONFIG = _REPO / "experiments" / "lab_default.toml"
DEFAULT_OUT = Path("out")


def _batch(args: argparse.Namespace) -> int:
    from hexleap.lab.batch import run_batch
    from hexleap.lab.batch_config import load_batch_config

    config = load_batch_config(args.config)
    out = Path(args.out) if args.out else DEFAULT_OUT / config.name
    s = run_batch(config, out, trials=args.trials, workers=args.workers,
                  scheduler=args.scheduler, progress=not args.no_progress)
    print(f"{s.trials} trials in {s.out} ({s.ran} run now, {s.trials - s.ran} already there; "
          f"{s.failed} failed) in {s.wall_s:.1f} s")
    print(f"results table: {s.table}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from hexleap.lab.report import write_report

    out = Path(args.out) if args.out else Path(args.results) / "report"
    html, md = write_report(args.results, out, paper_numbers=args.paper_numbers,
                            filmstrip=not args.no_filmstrip)
    print(f"wrote {html}")
    print(f"wrote {md}")
    return 0


def _lab_run(args: argparse.Namespace) -> int:
    from hexleap.lab.main_job import run_main_job

    run_main_job(args.config, Path(args.out) if args.out else None, trials=args.trials,
                 workers=args.workers, progress=not args.no_progress,
                 paper_numbers=args.paper_numbers)
    return 0


def _lab_bench(args: argparse.Namespace) -> int:
    from hexleap.lab.bench import bench

    print(bench(args.config, trials=args.trials, duration=args.duration,
                repeat=args.repeat).report())
    return 0


PAPER_NUMBERS_HELP = ("the paper's reported numbers (default: ../shared/paper/"
                      "reported-numbers.toml beside the repository; without it the report's "
                      "paper column is empty and the report says so)")


def _batch_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trials", type=int, metavar="N", help="trials 0..N-1 (default: [batch] "
                   "trials); a larger N extends a finished batch")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="K",
                   help="local Dask worker processes (default: %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def register(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``hexleap batch``, ``hexleap report`` or ``hexleap lab``."""
    name = parser.prog.split()[-1]
    if name == "batch":
        parser.description = ("Run a batch config's trials on Dask (a LocalCluster, or "
                              "--scheduler); results resume after a kill.")
        parser.add_argument("config", metavar="CONFIG.toml")
        parser.add_argument("--out", metavar="DIR", help="results directory (default: "
                            "out/<[batch] name, else the config's file name>)")
        _batch_args(parser)
        parser.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler, "
                            "tcp://HOST:PORT (its workers need hexleap installed)")
        parser.set_defaults(func=_batch)
    elif name == "report":
        parser.description = ("Write an HTML report and its Markdown twin, with PNG figures, "
                              "from a batch results directory.")
        parser.add_argument("results", metavar="DIR", help="a `hexleap batch` results directory")
        parser.add_argument("--out", metavar="REPORT_DIR", help="default: DIR/report")
        parser.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
        parser.add_argument("--no-filmstrip", action="store_true",
                            help="skip the MuJoCo filmstrip (needs an OpenGL context)")
        parser.set_defaults(func=_report)
    elif name == "lab":
        sub = parser.add_subparsers(dest="lab_cmd", required=True)
        p = sub.add_parser("run", help="the default lab experiment end to end",
                           description="Batch, report and one recording of a lab experiment "
                           "(default: experiments/lab_default.toml).")
        p.add_argument("config", metavar="CONFIG.toml", nargs="?",
                       default=str(DEFAULT_LAB_CONFIG))
        p.add_argument("--out", metavar="DIR", help="default: out/<config name>")
        _batch_args(p)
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
    else:  # pragma: no cover -- cli.py registers the three names above
        raise HexleapError(f"hexleap.lab.commands cannot register {name!r}")
