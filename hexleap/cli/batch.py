"""``hexleap batch``: many trials of one config on Dask, resumable results."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

DEFAULT_OUT = Path("out")
"""Results go to ``out/<config name>`` unless ``--out`` says otherwise."""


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


def add_batch_args(p: argparse.ArgumentParser) -> None:
    """The options ``hexleap batch`` and ``hexleap lab run`` share."""
    p.add_argument("--trials", type=int, metavar="N", help="trials 0..N-1 (default: [batch] "
                   "trials); a larger N extends a finished batch")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="K",
                   help="local Dask worker processes (default: %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def register(parser: argparse.ArgumentParser) -> None:
    parser.description = ("Run a batch config's trials on Dask (a LocalCluster, or "
                          "--scheduler); results resume after a kill.")
    parser.add_argument("config", metavar="CONFIG.toml")
    parser.add_argument("--out", metavar="DIR", help="results directory (default: "
                        "out/<[batch] name, else the config's file name>)")
    add_batch_args(parser)
    parser.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler, "
                        "tcp://HOST:PORT (its workers need hexleap installed); its handshake "
                        "is checked, within 5 s, before the batch starts")
    parser.set_defaults(func=_batch)
