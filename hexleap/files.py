"""Files in and out: reading the package's TOML files (parameters, studies, calibrations,
experiments, measured data), writing measured data as TOML, and checking output paths, each
with one clear error when it cannot be done.

Every config (an experiment, a batch, a refinement, a model study, a calibration) is read by
:func:`read_config`, which resolves its ``base``: a config may say at the top level
``base = "hurdle.toml"`` (relative to its own folder) and then give only its diff.

```toml
base = "hurdle.toml"        # every table of hurdle.toml (and of hurdle.toml's own base) ...
[run]
initial_noise = 0.01        # ... with this key changed
```

The base is read recursively; tables are merged key by key (sub-tables such as
``[study.base]`` too), the config's own values win, and every path value
(:data:`PATH_KEYS`) resolves relative to the file that wrote it.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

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


PATH_KEYS: tuple[tuple[str, ...], ...] = (
    ("params",), ("leap", "sequence"), ("leap", "sequence_b"), ("leap", "grippy_sequence"),
    ("leap", "model_design"))
"""The config keys whose values are file paths, as (table, ..., key): each is relative to the
folder of the file that writes it, so a base's paths still name its files when a config in
another folder bases itself on it."""


def read_config(path: str | Path, what: str = "config file",
                error: type[HexleapError] = HexleapError) -> dict[str, Any]:
    """The config's tables with its ``base`` resolved (see the module docstring): the one
    way every config is read. Its relative paths are relative to ``path``'s folder."""
    return read_config_files(path, what, error)[0]


def read_config_files(path: str | Path, what: str = "config file",
                      error: type[HexleapError] = HexleapError
                      ) -> tuple[dict[str, Any], tuple[Path, ...]]:
    """:func:`read_config`'s tables and the files they came from (``path``, then its base,
    its base's base, ...)."""
    path = Path(path)
    return _resolve(read_toml(path, what, error), path, (), error)


def with_base(data: Mapping[str, Any], path: str | Path,
              error: type[HexleapError] = HexleapError) -> dict[str, Any]:
    """An already parsed config (the text of the file ``path``) with its ``base`` resolved
    (relative to ``path``'s folder), as :func:`read_config` reads it."""
    return _resolve(dict(data), Path(path), (), error)[0]


def _resolve(data: dict[str, Any], path: Path, chain: tuple[Path, ...],
             error: type[HexleapError]) -> tuple[dict[str, Any], tuple[Path, ...]]:
    here = Path(os.path.abspath(path))
    chain = (*chain, here)
    if "base" not in data:
        return data, chain
    data = dict(data)
    name = data.pop("base")
    if not isinstance(name, str) or not name:
        raise error(f"{path}: base = {name!r} must be the path (a string) of the config "
                    "this one changes")
    base_path = Path(name) if Path(name).is_absolute() else path.parent / name
    where = Path(os.path.abspath(base_path))
    if where in chain:
        loop = " -> ".join(p.name for p in (*chain[chain.index(where):], where))
        raise error(f"{path}: base = {name!r} makes a cycle ({loop})")
    try:
        base = read_toml(base_path, "base config", error)
        base, files = _resolve(base, base_path, chain, error)
    except HexleapError as exc:
        raise error(f"{path}: base = {name!r}: {exc}") from None
    _rebase_paths(base, base_path.parent, path.parent)
    return _merged(base, data), files


def _rebase_paths(data: dict[str, Any], frm: Path, to: Path) -> None:
    """Make the relative path values of ``data`` (a config in the folder ``frm``) relative
    to the folder ``to`` instead, in place."""
    for keys in PATH_KEYS:
        table = data
        for k in keys[:-1]:
            table = table.get(k) if isinstance(table, dict) else None
        if not isinstance(table, dict):
            continue
        value = table.get(keys[-1])
        if isinstance(value, str) and value and not Path(value).is_absolute():
            target = os.path.abspath(Path(frm) / value)
            try:
                table[keys[-1]] = Path(os.path.relpath(target, os.path.abspath(to))).as_posix()
            except ValueError:  # another drive: no relative path
                table[keys[-1]] = target


def _merged(base: Mapping[str, Any], own: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``own``'s keys replaced, tables key by key (recursively)."""
    out = copy.deepcopy(dict(base))
    for key, value in own.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _toml_string(k)


def _toml_string(v: str) -> str:
    # JSON's escapes are TOML basic-string escapes; TOML wants DEL escaped too
    return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")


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
        return _toml_string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise HexleapError(f"cannot write {v!r} ({type(v).__name__}) to TOML")


def toml_text(data: Mapping[str, Any], header: str = "") -> str:
    """TOML text of ``data``: top-level keys first, then one ``[table]`` per nested mapping
    (deeper mappings as inline tables; values: bool, int, float, str and lists of them).
    ``tomllib.loads`` of the text gives ``data`` back."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if lines:
        lines.append("")
    tables = {k: v for k, v in data.items() if isinstance(v, Mapping)}
    for k, v in data.items():
        if k not in tables:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for name, table in tables.items():
        if lines and lines[-1] != "":
            lines.append("")
        lines.append(f"[{_toml_key(name)}]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def write_toml(path: str | Path, data: Mapping[str, Any], header: str = "") -> None:
    """Write ``data`` as TOML (see :func:`toml_text`); the file reads back to ``data``."""
    path = check_output_file(path)
    write_text(path, toml_text(data, header))


def write_text(path: str | Path, text: str, what: str = "output file") -> Path:
    """Write ``text`` to ``path`` (UTF-8) after the work, an ``OSError`` as the one-line
    error of :func:`writing` (check the path before the work: :func:`check_output_file`)."""
    path = Path(path)
    with writing(path, what):
        path.write_text(text, encoding="utf-8")
    return path


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _probe_file(path: Path, what: str) -> None:
    """Open ``path`` for writing as the write after the work will: an existing file for
    appending and zero bytes written to it (nothing changed), a new one created and removed
    again. Only trying tells: ``os.access`` says yes to root for places such as ``/proc``
    where nothing can be created."""
    try:
        if path.exists():
            fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_NONBLOCK)
            try:
                os.write(fd, b"")  # no change to a file; a pseudo-file (/proc) says no here
            finally:
                os.close(fd)
        else:
            os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            os.unlink(path)
    except OSError as exc:
        raise HexleapError(f"{what} {path} cannot be written ({_reason(exc)})") from None


def check_output_file(path: str | Path, what: str = "output file") -> Path:
    """Say now, before any work, if ``path`` cannot be written: it must not be a directory,
    its directory must exist, and the file must open for writing there (tried: an existing
    file is kept as it is, a new one removed again). ``what`` names it in the error (e.g. the
    flag, ``--plot``). Write it at the end inside :func:`writing`."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise HexleapError(f"{what} {path} is a directory, not a file")
    if not parent.is_dir():
        if parent.exists():
            raise HexleapError(f"{what} {path}: directory {parent} does not exist (a file "
                               "of that name does)")
        raise HexleapError(f"{what} {path}: directory {parent} does not exist")
    _probe_file(path, what)
    return path


@contextmanager
def writing(path: str | Path, what: str = "output file") -> Iterator[Path]:
    """Around the write of an output after the work (checked before it with
    :func:`check_output_file`): an ``OSError`` (the disk filled, the directory went away)
    becomes the same one-line error."""
    try:
        yield Path(path)
    except OSError as exc:
        raise HexleapError(f"{what} {path} cannot be written ({_reason(exc)})") from None


def save_figure(fig: Any, path: str | Path, what: str = "output file", **savefig: Any) -> Path:
    """``fig.savefig(path, **savefig)`` inside :func:`writing`; the figure is closed either
    way."""
    import matplotlib.pyplot as plt

    try:
        with writing(path, what):
            fig.savefig(path, **savefig)
    finally:
        plt.close(fig)
    return Path(path)


def output_dir(path: str | Path, files: Iterable[str] = (),
               what: str = "output directory") -> Path:
    """Create the output directory ``path`` (and its parents) and check, by trying, that
    files can be written in it -- each of ``files`` (names in it) with
    :func:`check_output_file` -- or say why not. Call it before the work."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise HexleapError(f"{what} {path} is an existing file") from None
    except OSError as exc:
        raise HexleapError(f"cannot create {what} {path}: {_reason(exc)}") from None
    names = list(files)
    if not names:
        try:
            fd, probe = tempfile.mkstemp(dir=path, prefix=".hexleap-probe-")
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise HexleapError(f"{what} {path} cannot be written in ({_reason(exc)})") from None
    for name in names:
        check_output_file(path / name)
    return path
