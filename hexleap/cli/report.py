"""``hexleap report``: the HTML + Markdown report of a batch results directory."""

from __future__ import annotations

import argparse
from pathlib import Path

PAPER_NUMBERS_HELP = ("the paper's reported numbers (default: the copy shipped with the "
                      "package, hexleap/data/reported_numbers.toml)")


def _report(args: argparse.Namespace) -> int:
    from hexleap.report.lab_report import write_report

    out = Path(args.out) if args.out else Path(args.results) / "report"
    html, md = write_report(args.results, out, paper_numbers=args.paper_numbers,
                            filmstrip=not args.no_filmstrip)
    print(f"wrote {html}")
    print(f"wrote {md}")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    parser.description = ("Write an HTML report and its Markdown twin, with PNG figures, "
                          "from a batch results directory.")
    parser.add_argument("results", metavar="DIR", help="a `hexleap batch` results directory")
    parser.add_argument("--out", metavar="REPORT_DIR", help="default: DIR/report")
    parser.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
    parser.add_argument("--no-filmstrip", action="store_true",
                        help="skip the MuJoCo filmstrip (needs an OpenGL context)")
    parser.set_defaults(func=_report)
