"""Calibration config: the ``[free]``, ``[discrete]``, ``[tied]``, ``[protocol]``, ``[targets]``
and ``[optimiser]`` tables, read and checked (see the package docstring)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from hexleap.config_tables import (
    check_fields,
    check_number,
    from_table,
    params_file,
    setting,
)
from hexleap.errors import HexleapError
from hexleap.files import read_config
from hexleap.model.calibration.protocol import OBSERVABLES, Protocol
from hexleap.params import RobotParams, load_params

FAIL_RESIDUAL = 10.0
"""Residual of a target whose leap is not clean (the observable does not exist)."""

TARGET_KINDS = ("equal", "at_least", "at_most")
"""How a target's residual counts: both ways, only below the value, only above it."""

@dataclass(frozen=True)
class Target:
    name: str
    value: float
    scale: float
    weight: float = 1.0
    kind: str = "equal"

    def residual(self, achieved: float) -> float:
        if not math.isfinite(achieved):
            return FAIL_RESIDUAL * self.weight
        d = (achieved - self.value) / self.scale
        if self.kind == "at_least":
            d = min(d, 0.0)
        elif self.kind == "at_most":
            d = max(d, 0.0)
        return d * self.weight


@dataclass(frozen=True)
class OptimiserSettings:
    """The ``[optimiser]`` table: how hard the fit searches."""

    seed: int = setting(1, "Seed of the global search (differential evolution).")
    maxiter: int = setting(40, "Global-search generations.", lo=1, hi=1000)
    popsize: int = setting(10, "Global-search population per free parameter.", lo=1, hi=100)
    workers: int = setting(1, "Processes for the global search.", lo=1, hi=64)
    polish_nfev: int = setting(200, "Most evaluations of the least-squares polish.", lo=1,
                               hi=10000)

    def __post_init__(self):
        check_fields(self, "optimiser")


@dataclass
class CalibrationConfig:
    base: RobotParams
    free: dict[str, tuple[float, float]]
    tied: dict[str, str]
    protocol: Protocol
    targets: list[Target]
    optimiser: OptimiserSettings | Mapping[str, Any] = field(default_factory=OptimiserSettings)
    """The ``[optimiser]`` settings (a table of them is checked when the fit starts)."""
    discrete: dict[str, tuple[float, ...]] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return list(self.free)

    def params_for(self, x) -> RobotParams:
        over: dict[str, dict[str, float]] = {}
        values = dict(zip(self.free, map(float, x)))
        for dst, src in self.tied.items():
            values[dst] = values[src] if src in values else _get(self.base, src)
        for key, v in values.items():
            sec, name = key.split(".")
            over.setdefault(sec, {})[name] = v
        return self.base.with_overrides(over)

    def evaluate(self, x) -> tuple[RobotParams, dict[str, float]]:
        from hexleap.model.calibration.protocol import observe
        p = self.params_for(x)
        return p, observe(p, self.protocol)


def _get(p: RobotParams, key: str) -> float:
    sec, name = key.split(".")
    return getattr(getattr(p, sec), name)


def load_config(path: str | Path) -> CalibrationConfig:
    path = Path(path)
    cfg = read_config(path, "calibration config")
    known = {"params", "free", "tied", "protocol", "targets", "optimiser", "discrete"}
    if set(cfg) - known:
        raise HexleapError(f"{path}: unknown table(s) {sorted(set(cfg) - known)}")
    try:
        pfile = params_file(cfg, path.parent)
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    base = load_params(pfile)
    free = {}
    for key, b in cfg.get("free", {}).items():
        _check_key(base, key, path)
        if not (isinstance(b, list) and len(b) == 2):
            raise HexleapError(f"{path}: [free] {key} = {b!r} must be [lo, hi] with lo < hi")
        lo, hi = (_number(f"{path}: [free] {key}[{i}]", v) for i, v in enumerate(b))
        if not lo < hi:
            raise HexleapError(f"{path}: [free] {key} = {b!r} must be [lo, hi] with lo < hi")
        free[key] = (lo, hi)
    if not free:
        raise HexleapError(f"{path}: [free] names no parameter to fit")
    tied = {}
    for dst, src in cfg.get("tied", {}).items():
        _check_key(base, dst, path)
        _check_key(base, src, path)
        tied[dst] = src
    try:
        prot = from_table(Protocol, cfg.get("protocol"), "protocol")
        optimiser = from_table(OptimiserSettings, cfg.get("optimiser"), "optimiser")
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    targets = []
    for name, t in cfg.get("targets", {}).items():
        if name not in OBSERVABLES:
            raise HexleapError(f"{path}: [targets] {name!r} is not an observable; known: "
                               f"{', '.join(OBSERVABLES)}")
        try:
            tg = Target(name=name, **t)
        except TypeError as exc:
            raise HexleapError(f"{path}: [targets] {name}: {exc}") from None
        _number(f"{path}: [targets] {name} value", tg.value)
        _number(f"{path}: [targets] {name} scale", tg.scale, lo=0.0, lo_open=True)
        _number(f"{path}: [targets] {name} weight", tg.weight)
        if tg.kind not in TARGET_KINDS:
            raise HexleapError(f"{path}: [targets] {name} kind = {tg.kind!r}; known: "
                               f"{', '.join(TARGET_KINDS)}")
        targets.append(tg)
    if not targets:
        raise HexleapError(f"{path}: [targets] is empty")
    discrete = {}
    for key, vals in cfg.get("discrete", {}).items():
        _check_key(base, key, path)
        if key in free:
            raise HexleapError(f"{path}: {key} is both [free] and [discrete]")
        if not (isinstance(vals, list) and vals):
            raise HexleapError(f"{path}: [discrete] {key} = {vals!r} must be a list of numbers")
        discrete[key] = tuple(_number(f"{path}: [discrete] {key}", v) for v in vals)
    if len(discrete) > 1:
        raise HexleapError(f"{path}: [discrete] may name one parameter (a catalogue choice)")
    return CalibrationConfig(base, free, tied, prot, targets, optimiser, discrete)


def _number(name: str, v, **bounds) -> float:
    return float(check_number(name, v, **bounds))


def _check_key(p: RobotParams, key: str, path: Path) -> None:
    try:
        sec, name = key.split(".")
        _get(p, key)
    except (ValueError, AttributeError):
        raise HexleapError(f"{path}: {key!r} is not a parameter 'section.key'") from None
