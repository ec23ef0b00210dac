"""One way to turn a TOML table (or a CLI flag) into checked, typed settings.

A settings section is a frozen dataclass whose fields are declared with :func:`setting`
(default, one-line doc, unit, bounds, allowed values). :func:`from_table` builds it from a
TOML table -- unknown keys and wrong types are errors -- and :func:`check_fields`, called from
the dataclass' ``__post_init__``, checks every bound, so a section built in code is checked the
same way as one read from a file. :func:`check_number` is the same check for one value (a CLI
flag, a function argument). Every error is a one-line :class:`~hexleap.errors.HexleapError`
naming ``[section] key`` (or the flag) and the bad value.

```python
@dataclass(frozen=True)
class RunSettings:
    duration: float = setting(10.0, "Simulated time.", unit="s", lo=0.0, lo_open=True)

    def __post_init__(self):
        check_fields(self, "run")

RunSettings()                                    # the default
from_table(RunSettings, {"duration": 4}, "run")  # the default plus a diff
```
"""

from __future__ import annotations

import math
import operator
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping

from hexleap.errors import HexleapError

__all__ = ["Setting", "check_fields", "check_number", "describe", "from_table", "params_file",
           "setting"]


@dataclass(frozen=True)
class Setting:
    """What a field means and which values it may take."""

    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    """True: the value must be strictly above ``lo``."""
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None
    length: int | None = None
    """For a tuple of numbers: how many (each is checked against the bounds)."""


def setting(default: Any, doc: str, *, unit: str = "", lo: float | None = None,
            hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
            choices: tuple[Any, ...] | None = None, length: int | None = None):
    """A dataclass field with its documentation and bounds (see the module docstring).
    ``default=MISSING``: a required key (for a float field; the table must give it)."""
    return field(default=default, metadata={"setting": Setting(
        doc, unit, lo, hi, lo_open, hi_open, choices, length)})


def _bounds_text(lo, hi, lo_open, hi_open, unit: str) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return (f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}")
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}{u}"
    return f"{'<' if hi_open else '<='} {hi:g}{u}"


def check_number(name: str, value: object, *, lo: float | None = None,
                 hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
                 unit: str = "", integer: bool = False,
                 error: type[HexleapError] = HexleapError) -> float | int:
    """``value`` as a finite float (an int if ``integer``) within the bounds, else a one-line
    ``error`` (a :class:`HexleapError`) naming ``name`` and the value."""
    if isinstance(value, bool):  # bool is an int subclass; True metres is a caller's bug
        raise error(f"{name} = {value!r} must be a{'n integer' if integer else ' number'}")
    if integer:
        try:
            x: float | int = operator.index(value)  # type: ignore[arg-type]  # not 2.5
        except TypeError:
            raise error(f"{name} = {value!r} must be an integer") from None
    else:
        try:
            x = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise error(f"{name} = {value!r} must be a number") from None
        if not math.isfinite(x):
            raise error(f"{name} = {value!r} must be a finite number")
    bad = ((lo is not None and (x <= lo if lo_open else x < lo))
           or (hi is not None and (x >= hi if hi_open else x > hi)))
    if bad:
        raise error(f"{name} = {value!r} must be "
                           f"{_bounds_text(lo, hi, lo_open, hi_open, unit)}")
    return x


_REQUIRED_SAMPLE = {"float": 0.0, "int": 0, "str": "", "bool": False}
"""A value of a required field's type (by its annotation), so it is checked like a default."""


def _settings(cls) -> dict[str, tuple[Any, Setting | None]]:
    out = {}
    for f in fields(cls):
        if f.default is not MISSING:
            default = f.default
        elif f.default_factory is not MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            default = _REQUIRED_SAMPLE.get(f.type if isinstance(f.type, str)
                                           else getattr(f.type, "__name__", ""))
        out[f.name] = (default, f.metadata.get("setting"))
    return out


def _required(cls) -> list[str]:
    return [f.name for f in fields(cls)
            if f.default is MISSING and f.default_factory is MISSING]  # type: ignore[misc]


def _coerce(name: str, value: Any, default: Any, meta: Setting | None,
            error: type[HexleapError] = HexleapError) -> Any:
    """``value`` with the default's type (ints accepted for floats, lists for tuples)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise error(f"{name} = {value!r} must be true or false")
        return value
    if isinstance(default, int):
        return check_number(name, value, integer=True, **_bounds(meta), error=error)
    if isinstance(default, float):
        return float(check_number(name, value, **_bounds(meta), error=error))
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise error(f"{name} = {value!r} must be a list of {len(default)} numbers")
        # an empty default without a stated length is a list of any length (e.g. a sweep)
        n = meta.length if meta and meta.length is not None else (len(default) or None)
        if n is not None and len(value) != n:
            raise error(f"{name} = {list(value)!r} must have {n} numbers")
        return tuple(float(check_number(f"{name}[{i}]", v, **_bounds(meta), error=error))
                     for i, v in enumerate(value))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise error(f"{name} = {value!r} must be a string")
        if meta and meta.choices is not None and value not in meta.choices:
            raise error(f"{name} = {value!r}; known: {', '.join(map(str, meta.choices))}")
        return value
    return value


def _bounds(meta: Setting | None) -> dict[str, Any]:
    if meta is None:
        return {}
    return dict(lo=meta.lo, hi=meta.hi, lo_open=meta.lo_open, hi_open=meta.hi_open,
                unit=meta.unit)


def check_fields(obj, section: str, error: type[HexleapError] = HexleapError) -> None:
    """Check (and normalise: ints to floats, lists to tuples) every field of the frozen
    dataclass ``obj`` against its :func:`setting`; call it from ``__post_init__``."""
    for name, (default, meta) in _settings(type(obj)).items():
        value = getattr(obj, name)
        clean = _coerce(f"[{section}] {name}", value, default, meta, error)
        if clean is not value:
            object.__setattr__(obj, name, clean)


def from_table(cls, table: Mapping[str, Any] | None, section: str, base=None,
               error: type[HexleapError] = HexleapError):
    """A ``cls`` settings dataclass from a TOML table: the default (or ``base``) with the
    table's keys replaced. Unknown keys, wrong types and values out of bounds are errors, and
    so is a missing key that has no default (and no ``base``)."""
    if table is None:
        table = {}
    if not isinstance(table, Mapping):
        raise error(f"[{section}] must be a table of key = value, got {table!r}")
    known = _settings(cls)
    for key in table:
        if key not in known:
            raise error(f"unknown key [{section}] {key!r}; known keys: {', '.join(known)}")
    kwargs = {key: _coerce(f"[{section}] {key}", value, known[key][0], known[key][1], error)
              for key, value in table.items()}
    if base is None:
        for name in _required(cls):
            if name not in kwargs:
                raise error(f"missing key [{section}] {name}")
        return cls(**kwargs)
    return replace(base, **kwargs)


def params_file(data: Mapping[str, Any], base_dir: Path | None = None,
                error: type[HexleapError] = HexleapError) -> Path | None:
    """The one way a config names its parameter file: a top-level ``params = "path"``,
    relative to the config's folder ``base_dir``; None when the config names none (the
    package default). The old ``[params] file = "..."`` table is an error saying so."""
    if "params" not in data:
        return None
    value = data["params"]
    if isinstance(value, Mapping):
        name = value.get("file", "path")
        raise error(f"[params] table is the old form; name the parameter file with a "
                    f'top-level params = "{name}" before any [table] (overrides go in '
                    "that partial parameter file)")
    if not isinstance(value, str):
        raise error(f"params = {value!r} must be a path (a string)")
    path = Path(value)
    if base_dir is not None and not path.is_absolute():
        path = Path(base_dir) / path
    return path


def describe(cls, section: str) -> str:
    """A Markdown table of the section's keys: default, unit, bounds and doc."""
    rows = [f"| [{section}] key | default | unit | allowed | meaning |", "|---|---|---|---|---|"]
    required = _required(cls)
    for name, (default, meta) in _settings(cls).items():
        if meta is None:
            continue
        allowed = ""
        if meta.choices is not None:
            allowed = ", ".join(map(str, meta.choices))
        elif meta.lo is not None or meta.hi is not None:
            allowed = _bounds_text(meta.lo, meta.hi, meta.lo_open, meta.hi_open, "")
        shown = "(required)" if name in required else repr(default)
        rows.append(f"| {name} | {shown} | {meta.unit} | {allowed} | {meta.doc} |")
    return "\n".join(rows)
