"""The ``hexleap`` command line.

The command line is the top layer: one module per command here (``hexleap.cli.<name>``,
each with ``register(parser)``), and nothing below imports it. This file wires them together,
prints the usage when a command is incomplete, and turns user errors into a one-line message
with exit status 2. An area whose module fails to import is an error, never a silently
missing command. Each command imports the machinery it runs when it runs, so ``hexleap
--help`` and the argument checks do not load MuJoCo, numba or Dask.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from hexleap.errors import HexleapError, Interrupted

# (command, help): the module hexleap.cli.<command> defines register(parser)
AREAS = [
    ("params", "the robot parameter set: values, units, sources"),
    ("model", "the three-leg model: leaps, studies, calibration"),
    ("plan", "planning: stride regulation, the leap design"),
    ("sim", "the MuJoCo robot: build models, run, refine, benchmark"),
    ("batch", "many trials in parallel (Dask), resumable results"),
    ("report", "HTML + Markdown report of a batch (Figs. 10-13)"),
    ("lab", "the virtual lab: the default experiment end to end, bench, the model's replay, "
            "success maps"),
]


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2 (argparse's own convention)."""

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def version_line() -> str:
    """hexleap's version, MuJoCo's and Python's, one line (read from the installed packages'
    metadata: MuJoCo is not imported)."""
    import platform
    from importlib import metadata

    import hexleap

    try:
        mujoco = metadata.version("mujoco")
    except metadata.PackageNotFoundError:
        mujoco = "not installed"
    return (f"hexleap {hexleap.__version__} (MuJoCo {mujoco}, Python "
            f"{platform.python_version()})")


class _Version(argparse.Action):
    """``--version``: print :func:`version_line` and exit 0."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print hexleap's, MuJoCo's and Python's versions and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_line())
        parser.exit(0)


def _usage(parser: argparse.ArgumentParser):
    """A command without its sub-command: print that level's help (exit status 2)."""
    def show(args: argparse.Namespace) -> int:
        parser.print_help(sys.stderr)
        return 2
    return show


def _complete_with_usage(parser: argparse.ArgumentParser) -> None:
    """Everywhere a sub-command is required, print the usage instead of argparse's
    "the following arguments are required: <dest>" (which names an internal variable)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            action.required = False
            parser.set_defaults(func=_usage(parser))
            for child in action.choices.values():
                _complete_with_usage(child)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hexleap", description="Model-based development of dynamic leaping in "
                     "RHex-style hexapod robots: the three-leg model, planning, the MuJoCo robot.")
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="area", parser_class=_Parser, metavar="AREA")
    for name, help_text in AREAS:
        mod = importlib.import_module(f"hexleap.cli.{name}")  # an import error surfaces: no missing area
        area = sub.add_parser(name, help=help_text, description=help_text)
        mod.register(area)
    _complete_with_usage(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except HexleapError as exc:
        print(f"hexleap: error: {exc}", file=sys.stderr)
        return 2
    except OverflowError as exc:  # e.g. --d-m 1e308: no physical input gets here
        print(f"hexleap: error: a value is too large to compute with ({exc})", file=sys.stderr)
        return 2
    except Interrupted as exc:  # stopped cleanly; the message says what is kept
        print(f"hexleap: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("hexleap: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`| head`): stop quietly, as cat does
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
