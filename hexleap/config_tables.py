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

Two more kinds of field: an optional one (``x: float | None = setting(None, ...)``; None, the
default, means "not given" -- the TOML leaves the key out; an empty string or list is an
error saying so -- and any other value is checked as the annotated type), and a
sub-table (a field whose default is itself a settings dataclass, read from the TOML table
``[section.key]``; a type with its own ``read_table(table, section, error)`` classmethod reads a
table whose keys are not fixed).
"""

from __future__ import annotations

import functools
import math
import operator
import types
import typing
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Mapping

from hexleap.errors import HexleapError

__all__ = ["Setting", "allowed", "check_fields", "check_number", "check_value", "describe",
           "describe_values", "from_table", "params_file", "setting"]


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
    old_not_given: tuple[Any, str] | None = None
    """An optional field's old spelling of "not given" (a value) and what leaving the key out
    means: that value is an error saying so."""


def setting(default: Any, doc: str, *, unit: str = "", lo: float | None = None,
            hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
            choices: tuple[Any, ...] | None = None, length: int | None = None,
            old_not_given: tuple[Any, str] | None = None):
    """A dataclass field with its documentation and bounds (see the module docstring).
    ``default=MISSING``: a required key (for a float field; the table must give it)."""
    return field(default=default, metadata={"setting": Setting(
        doc, unit, lo, hi, lo_open, hi_open, choices, length, old_not_given)})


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


_TYPE_SAMPLES = {float: 0.0, int: 0, str: "", bool: False, tuple: ()}
"""A value of each field type, so a required or optional field is checked like a default."""


@dataclass(frozen=True)
class _Field:
    sample: Any
    """The default, or (no default, or None) a value of the annotated type: what a given
    value is checked against."""
    meta: Setting | None
    required: bool
    optional: bool
    """The default is None ("not given"), which the field may keep."""
    table: type | None
    """A sub-table's settings class (the field's default, or its annotated type, is one)."""
    length: int | None = None
    """A tuple's length: the setting's, else the default's unless annotated
    ``tuple[float, ...]``; None: any length."""
    integers: bool = False
    """A tuple of whole numbers (annotated ``tuple[int, ...]``)."""


def _annotations(cls) -> dict[str, Any]:
    try:
        return typing.get_type_hints(cls)
    except (NameError, TypeError):  # an annotation this module cannot resolve: the string
        return {f.name: f.type for f in fields(cls)}


def _tuple_of_ints(annotation: Any) -> bool:
    """Whether the annotation is ``tuple[int, ...]`` (or that or None)."""
    if isinstance(annotation, str):
        return annotation.replace(" ", "").startswith("tuple[int,...]")
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return any(_tuple_of_ints(a) for a in typing.get_args(annotation))
    return origin is tuple and typing.get_args(annotation)[:1] == (int,)


def _type_sample(annotation: Any) -> tuple[Any, bool]:
    """(a value of the annotated type -- ``float | None``: a float --, whether it names None)."""
    if isinstance(annotation, str):  # unresolved: "float", "float | None"
        parts = [a.strip() for a in annotation.split("|")]
        names = {"float": 0.0, "int": 0, "str": "", "bool": False}
        real = [a for a in parts if a != "None"]
        return (names.get(real[0]) if len(real) == 1 else None), len(real) < len(parts)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        real = [a for a in typing.get_args(annotation) if a is not type(None)]
        sample = _type_sample(real[0])[0] if len(real) == 1 else None
        return sample, len(real) < len(typing.get_args(annotation))
    return _TYPE_SAMPLES.get(origin or annotation), False


@functools.cache
def _settings(cls) -> dict[str, _Field]:
    """Each field of the settings class ``cls``: how a value of it is checked."""
    out = {}
    hints = _annotations(cls)
    for f in fields(cls):
        if f.default is not MISSING:
            default = f.default
        elif f.default_factory is not MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            default = MISSING
        hint = hints.get(f.name, f.type)
        sample = _type_sample(hint)[0]
        if default is not MISSING and default is not None:
            sample = default
        if is_dataclass(default):
            table = type(default)
        elif isinstance(hint, type) and is_dataclass(hint):  # a required sub-table
            table = hint
        else:
            table = None
        meta = f.metadata.get("setting")
        length = None
        if meta is not None and meta.length is not None:
            length = meta.length
        elif isinstance(sample, tuple) and Ellipsis not in typing.get_args(hint):
            length = len(sample) or None  # an empty default: any length (e.g. a sweep)
        # a None default always means "not given", whatever the annotation says
        out[f.name] = _Field(sample, meta, default is MISSING, default is None, table, length,
                             _tuple_of_ints(hint))
    return out


def _coerce(name: str, value: Any, default: Any, meta: Setting | None,
            error: type[HexleapError] = HexleapError, length: int | None = None,
            integers: bool = False) -> Any:
    """``value`` with the default's type (ints accepted for floats, lists for tuples of
    ``length`` numbers, None: any number; ``integers``: of whole numbers; a string is never
    a number)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise error(f"{name} = {value!r} must be true or false")
        return value
    if isinstance(default, (int, float)) and isinstance(value, (str, bytes)):
        # a quoted number in a TOML file is a typo, not a number (check_number alone would
        # parse it, as it does a command-line flag's text)
        kind = "an integer" if isinstance(default, int) else "a number"
        raise error(f"{name} = {value!r} must be {kind}")
    if isinstance(default, int):
        return check_number(name, value, integer=True, **_bounds(meta), error=error)
    if isinstance(default, float):
        return float(check_number(name, value, **_bounds(meta), error=error))
    if isinstance(default, tuple):
        n = length
        if not isinstance(value, (list, tuple)):
            raise error(f"{name} = {value!r} must be a list of "
                        f"{'' if n is None else f'{n} '}numbers")
        if n is not None and len(value) != n:
            raise error(f"{name} = {list(value)!r} must have {n} numbers")
        for i, v in enumerate(value):
            if isinstance(v, (str, bytes)):
                raise error(f"{name}[{i}] = {v!r} must be a number")
        if integers:
            return tuple(int(check_number(f"{name}[{i}]", v, **_bounds(meta), integer=True,
                                          error=error)) for i, v in enumerate(value))
        return tuple(float(check_number(f"{name}[{i}]", v, **_bounds(meta), error=error))
                     for i, v in enumerate(value))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise error(f"{name} = {value!r} must be a string")
        if meta and meta.choices is not None and value not in meta.choices:
            raise error(f"{name} = {value!r}; known: {', '.join(map(str, meta.choices))}")
        return value
    return value


def _coerce_field(section: str, key: str, value: Any, spec: _Field,
                  error: type[HexleapError]) -> Any:
    """One field's value: None kept where the field is optional, a sub-table read as
    ``[section.key]``, anything else checked against the field's type and bounds."""
    if spec.optional and value is None:
        return None
    if spec.optional and isinstance(value, (str, list, tuple)) and not len(value) \
            and isinstance(spec.sample, (str, tuple)):
        raise error(f"[{section}] {key} = {value!r}: to say 'not given' leave the key out")
    old = spec.meta.old_not_given if spec.meta is not None else None
    if old is not None and not isinstance(value, bool) and value == old[0]:
        raise error(f"[{section}] {key} = {value!r}: to say 'not given' leave the key out "
                    f"({old[1]})")
    if spec.table is not None:
        if isinstance(value, spec.table):
            return value
        reader = getattr(spec.table, "read_table", None)
        if reader is not None:
            return reader(value, f"{section}.{key}", error)
        return from_table(spec.table, value, f"{section}.{key}", error=error)
    return _coerce(f"[{section}] {key}", value, spec.sample, spec.meta, error, spec.length,
                   spec.integers)


def _bounds(meta: Setting | None) -> dict[str, Any]:
    if meta is None:
        return {}
    return dict(lo=meta.lo, hi=meta.hi, lo_open=meta.lo_open, hi_open=meta.hi_open,
                unit=meta.unit)


def check_fields(obj, section: str, error: type[HexleapError] = HexleapError) -> None:
    """Check (and normalise: ints to floats, lists to tuples) every field of the frozen
    dataclass ``obj`` against its :func:`setting`; call it from ``__post_init__``."""
    for name, spec in _settings(type(obj)).items():
        value = getattr(obj, name)
        clean = _coerce_field(section, name, value, spec, error)
        if clean is not value:
            object.__setattr__(obj, name, clean)


def check_value(cls, key: str, value: Any, name: str,
                error: type[HexleapError] = HexleapError) -> Any:
    """``value`` checked (and normalised) as the field ``key`` of the settings class ``cls``,
    the error naming ``name`` (e.g. one element of a sweep over that key)."""
    spec = _settings(cls)[key]
    if spec.optional and value is None:
        return None
    return _coerce(name, value, spec.sample, spec.meta, error, spec.length, spec.integers)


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
    kwargs = {key: _coerce_field(section, key, value, known[key], error)
              for key, value in table.items()}
    if base is None:
        for name, spec in known.items():
            if spec.required and name not in kwargs:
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
    for name, spec in _settings(cls).items():
        meta = spec.meta
        if meta is None and spec.table is not None:
            meta = Setting(f"The [{section}.{name}] table.")
        if meta is None:
            continue
        shown = ("(table)" if spec.table is not None else "(required)" if spec.required
                 else "(not set)" if spec.optional else repr(spec.sample))
        rows.append(f"| {name} | {shown} | {meta.unit} | {allowed(meta)} | {meta.doc} |")
    return "\n".join(rows)


def describe_values(obj, section: str) -> str:
    """The settings dataclass ``obj`` as text: ``[section]``, then a line per key with its
    value, unit, allowed values and doc (the metadata :func:`describe` tabulates)."""
    lines = [f"[{section}]"]
    for name, spec in _settings(type(obj)).items():
        value, meta = getattr(obj, name), spec.meta
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        unit, rng, doc = (meta.unit, allowed(meta), meta.doc) if meta else ("", "", "")
        lines.append(f"  {name:<22} = {shown:<12} {unit:<10} {rng:<16} {doc}".rstrip())
    return "\n".join(lines)


def allowed(meta: Setting) -> str:
    """The values a field may take, in words: its choices or its bounds (without the unit)."""
    if meta.choices is not None:
        return ", ".join(map(str, meta.choices))
    if meta.lo is not None or meta.hi is not None:
        return _bounds_text(meta.lo, meta.hi, meta.lo_open, meta.hi_open, "")
    return ""
