"""The paper's reported numbers (``hexleap/data/reported_numbers.toml``, transcribed once
from the article): the report's "paper" columns and the figures' paper marks read them here.
They are facts about the paper's robot and model, never values our code must output."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from hexleap.errors import HexleapError
from hexleap.files import read_toml

PAPER_NUMBERS = Path(str(resources.files("hexleap.data") / "reported_numbers.toml"))
"""The copy shipped with the package."""


REPORT_SECTIONS = ("stride_regulation", "experiments", "first_step", "second_step",
                   "model_vs_robot")
"""The tables the report reads: a file without them is not the paper's numbers."""


def load_paper_numbers(path: str | Path | None = None) -> dict[str, Any]:
    """The paper's numbers: the shipped copy, or the file the user names (``--paper-numbers``),
    which must be a UTF-8 TOML file with the tables the report reads. Call it before any work:
    a bad file is a one-line error, never a report with empty paper columns."""
    if path is None:
        return read_toml(PAPER_NUMBERS, "the package's reported_numbers.toml")
    data = read_toml(path, "--paper-numbers file")
    missing = [s for s in REPORT_SECTIONS if not isinstance(data.get(s), dict)]
    if missing:
        raise HexleapError(f"--paper-numbers {path} is not the paper's reported numbers: it has "
                           f"no [{'], ['.join(missing)}] table"
                           + ("s" if len(missing) > 1 else "")
                           + f" (the shipped file: {PAPER_NUMBERS})")
    return data


def paper_value(paper: dict, section: str, key: str):
    """A number of the paper's, or None where it gives none."""
    v = paper.get(section, {}).get(key)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None
