"""Files in and out: reading the package's TOML files (parameters, studies, calibrations,
experiments, measured data), writing measured data as TOML, and checking output paths, each
with one clear error when it cannot be done."""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any, Mapping

from hexleap.errors import HexleapError


def read_toml(path: str | Path, what: str = "config file",
              error: type[HexleapError] = HexleapError) -> dict[str, Any]:
    """The parsed file; ``error`` names the file when it is missing, unreadable, not UTF-8 or
    not valid TOML."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise error(f"{what} {path} is a directory, not a file") from None
    except PermissionError:
        raise error(f"{what} {path} cannot be read (permission denied)") from None
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is not UTF-8 text (byte {exc.object[exc.start]:#04x} at "
                    f"offset {exc.start}); TOML files must be UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path} is not valid TOML: {exc}") from None


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise HexleapError(f"cannot write the non-finite number {v!r} to TOML")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise HexleapError(f"cannot write {v!r} ({type(v).__name__}) to TOML")


def toml_text(data: Mapping[str, Any], header: str = "") -> str:
    """TOML text of ``data``: top-level keys first, then one ``[table]`` per nested mapping
    (one level; values: bool, int, float, str and lists of them)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if lines:
        lines.append("")
    tables = {k: v for k, v in data.items() if isinstance(v, Mapping)}
    for k, v in data.items():
        if k not in tables:
            lines.append(f"{k} = {_toml_value(v)}")
    for name, table in tables.items():
        if lines and lines[-1] != "":
            lines.append("")
        lines.append(f"[{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def write_toml(path: str | Path, data: Mapping[str, Any], header: str = "") -> None:
    """Write ``data`` as TOML (see :func:`toml_text`); the file reads back to ``data``."""
    path = Path(path)
    check_output_file(path)
    path.write_text(toml_text(data, header), encoding="utf-8")


def check_output_file(path: str | Path, what: str = "output file") -> Path:
    """Say now, before any work, if ``path`` cannot be written: its directory must exist and
    be writable, and the path must not be a directory."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise HexleapError(f"{what} {path} is a directory, not a file")
    if not parent.is_dir():
        raise HexleapError(f"{what} {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path,
                                                                                    os.W_OK)):
        raise HexleapError(f"{what} {path} cannot be written (permission denied)")
    return path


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
