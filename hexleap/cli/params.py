"""``hexleap params``: the robot parameter set in effect, every value with its unit, bounds
and source (:func:`hexleap.params.describe`)."""

from __future__ import annotations

import argparse


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", help="robot parameter TOML, a partial file overriding the "
                        "package default key by key (default: the package's)")
    parser.set_defaults(func=_show)


def _show(args) -> int:
    from hexleap.params import describe, load_params

    print(describe(load_params(args.params)))
    return 0
