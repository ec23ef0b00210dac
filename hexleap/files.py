"""Files in and out: reading the package's TOML files (parameters, studies, calibrations,
experiments) and creating output directories, each with one clear error when it cannot be done."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from hexleap.errors import HexleapError


def read_toml(path: str | Path, what: str = "config file",
              error: type[HexleapError] = HexleapError) -> dict[str, Any]:
    """The parsed file; ``error`` names the file when it is missing or not valid TOML."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise error(f"{what} {path} is a directory, not a file") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path} is not valid TOML: {exc}") from None


def output_dir(path: str | Path) -> Path:
    """Create the output directory ``path`` (and its parents) or say why it cannot be."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise HexleapError(f"output directory {path} is an existing file") from None
    except OSError as exc:
        raise HexleapError(f"cannot create output directory {path}: {exc.strerror}") from None
    return path
