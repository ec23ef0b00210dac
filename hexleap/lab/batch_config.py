"""Batch experiment configuration: which trial, how many, and what is drawn per trial.

A batch config is a TOML file: an experiment (its ``base`` and any tables of its own: the
robot's ``[model]`` / ``[gait]`` / ``[run]``, a leap's ``[leap]``) with the batch's tables.
Every trial is that experiment plus the batch's fixed changes plus the values drawn for it:

```toml
base = "run.toml"            # the experiment each trial starts from (relative to this file)

[batch]
trials = 7                   # default count (--trials overrides; more trials extend a batch)
seed = 2026                  # master seed: trial i's seed and draws depend on (seed, i) only

[trial]
kind = "run"                 # a trial kind of hexleap.lab.kinds: "run", "hurdle"
duration = 3.0               # simulated seconds per trial
start_distance = 1.2         # m from the COM to the obstacle at t = 0
instruments = ["markers", "plate", "imu"]

[set]                        # fixed changes to the experiment, same dotted names as [vary]
"run.initial_noise" = 0.02

[vary]                       # one distribution per dotted name
"trial.start_distance" = { linspace = [1.0, 1.18, 7] }     # trial i takes entry i mod 7
"params.ground.friction" = { uniform = [0.8, 1.2] }
"params.motor.voltage" = { normal = [24.0, 0.5], min = 22.0, max = 26.0 }
"gait.slow_angle_deg" = { values = [55.0, 60.0] }          # cycles with the trial index
"gait.kp" = { values = [90.0, 110.0], every = 7 }          # trials 0-6 take 90, 7-13 110, ...
"scene.hurdle_height" = { choice = [0.09, 0.095, 0.10] }   # drawn at random (kind "hurdle")
```

Dotted names: ``trial.<key>`` is the trial's own setting (``start_distance``, ``duration``,
``seed``: the trial's own seed, a whole number, instead of the one drawn from the master
seed); ``params.<section>.<key>`` a robot parameter (``hexleap/params.py``); any other
``<section>.<key>`` a key of the experiment's table (validated by the trial kind). A trial
kind may give a name another meaning (:attr:`~hexleap.lab.kinds.TrialKind.aliases`): in a
leap trial ``leap.start_distance`` is ``trial.start_distance``.
``linspace`` and ``values`` cycle with the trial index, ``every`` trials per entry (default
1: trial i takes entry ``(i // every) mod count``); a success map
(:mod:`hexleap.lab.success_map`) is a batch whose two axes are such lists.
Each (trial, name) pair has its own random stream, so adding a drawn name never changes the
values the others draw.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
import zlib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hexleap.config_tables import check_fields, check_number, from_table, setting
from hexleap.errors import HexleapError
from hexleap.files import read_config_files, read_toml, toml_text, with_base
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.lab.trial import TrialSpec

_DISTRIBUTIONS = ("uniform", "normal", "linspace", "values", "choice")
BATCH_TABLES = ("batch", "trial", "set", "vary")
"""The batch's own tables; every other table of a batch config is the experiment's."""
_VARIABLE_TRIAL_KEYS = ("duration", "start_distance", "seed")
_CYCLING = ("linspace", "values")
"""The distributions that cycle with the trial index (``every`` trials per entry)."""
MAX_SEED = 2 ** 31 - 1
MAX_TRIALS = 1_000_000
_MAX_REDRAWS = 1000


def _number(value: Any, what: str) -> float:
    return float(check_number(what, value))


@dataclass(frozen=True)
class BatchSettings:
    """The ``[batch]`` table."""

    trials: int = setting(1, "Default trial count (--trials overrides; more trials extend a "
                          "batch).", lo=1, hi=MAX_TRIALS)
    seed: int = setting(0, "Master seed: trial i's seed and draws depend on (seed, i) only.",
                        lo=0)
    name: str | None = setting(None, "The batch's name; not set: the config file's name.")

    def __post_init__(self) -> None:
        check_fields(self, "batch")


@dataclass(frozen=True)
class TrialSettings:
    """The ``[trial]`` table (``instruments``, a list of names, is read beside it)."""

    kind: str = setting("run", "A trial kind of hexleap.lab.kinds.")
    duration: float = setting(3.0, "Simulated time per trial.", unit="s", lo=0.0, lo_open=True,
                              hi=3600.0)
    start_distance: float = setting(1.0, "COM to the obstacle at t = 0.", unit="m")

    def __post_init__(self) -> None:
        check_fields(self, "trial")


@dataclass(frozen=True)
class Distribution:
    """One drawn name: ``kind`` is one of uniform, normal, linspace, values, choice."""

    name: str
    kind: str
    args: tuple
    low: float = -math.inf
    high: float = math.inf
    every: int = 1
    """``linspace`` and ``values``: trials per entry (trial i takes ``(i // every) mod n``)."""

    @classmethod
    def parse(cls, name: str, spec: Any) -> "Distribution":
        where = f"[vary] {name!r}"
        if not isinstance(spec, Mapping):
            raise HexleapError(f"{where} = {spec!r} must be a table like {{ uniform = [a, b] }}")
        kinds = [k for k in spec if k in _DISTRIBUTIONS]
        unknown = [k for k in spec if k not in (*_DISTRIBUTIONS, "min", "max", "every")]
        if unknown:
            raise HexleapError(f"{where}: unknown key {unknown[0]!r}; known: "
                               f"{', '.join(_DISTRIBUTIONS)}, min, max, every")
        if len(kinds) != 1:
            raise HexleapError(f"{where} needs exactly one of {', '.join(_DISTRIBUTIONS)}")
        kind = kinds[0]
        raw = spec[kind]
        if not isinstance(raw, list) or not raw:
            raise HexleapError(f"{where} {kind} = {raw!r} must be a non-empty list")
        low = _number(spec.get("min", -math.inf), f"{where} min") if "min" in spec else -math.inf
        high = _number(spec.get("max", math.inf), f"{where} max") if "max" in spec else math.inf
        if kind in ("uniform", "normal"):
            if len(raw) != 2:
                raise HexleapError(f"{where} {kind} = {raw!r} must be two numbers")
            a, b = (_number(x, f"{where} {kind}") for x in raw)
            if kind == "uniform" and not a < b:
                raise HexleapError(f"{where} uniform = {raw!r}: low must be below high")
            if kind == "normal" and b < 0:
                raise HexleapError(f"{where} normal = {raw!r}: the std must be >= 0")
            if kind == "normal" and not (low <= a <= high):
                raise HexleapError(f"{where}: the mean {a} lies outside [min, max]")
            args: tuple = (a, b)
        elif kind == "linspace":
            if len(raw) != 3 or isinstance(raw[2], bool) or not isinstance(raw[2], int) \
                    or raw[2] < 1:
                raise HexleapError(f"{where} linspace = {raw!r} must be [first, last, count>=1]")
            a, b = (_number(x, f"{where} linspace") for x in raw[:2])
            args = tuple(float(x) for x in np.linspace(a, b, raw[2]))
        else:
            if all(isinstance(x, str) for x in raw):
                args = tuple(raw)
            else:
                args = tuple(_number(x, f"{where} {kind}") for x in raw)
        if (kind in ("uniform", "normal")) and ("min" in spec or "max" in spec) and not low < high:
            raise HexleapError(f"{where}: min must be below max")
        every = spec.get("every", 1)
        if "every" in spec and kind not in _CYCLING:
            raise HexleapError(f"{where}: every = {every!r} is for {' and '.join(_CYCLING)} "
                               f"(they cycle with the trial index), not {kind}")
        every = int(check_number(f"{where} every", every, lo=1, hi=MAX_TRIALS, integer=True))
        return cls(name, kind, args, low, high, every)

    def draw(self, master_seed: int, index: int) -> float | str:
        kind, args = self.kind, self.args
        if kind in _CYCLING:
            return args[(index // self.every) % len(args)]
        rng = np.random.default_rng(np.random.SeedSequence(
            master_seed, spawn_key=(index, zlib.crc32(self.name.encode()))))
        if kind == "choice":
            return args[int(rng.integers(len(args)))]
        for _ in range(_MAX_REDRAWS):  # truncated to [min, max] by redrawing
            x = float(rng.uniform(*args) if kind == "uniform" else rng.normal(*args))
            if self.low <= x <= self.high:
                return x
        raise HexleapError(f"[vary] {self.name!r}: no draw within [min, max] in "
                           f"{_MAX_REDRAWS} tries")


@dataclass(frozen=True)
class BatchConfig:
    path: Path
    name: str
    trials: int
    seed: int
    kind: str
    experiment: dict[str, Any]
    """The experiment's tables (the config's, its base resolved, but the batch's own)."""
    duration: float
    start_distance: float
    instruments: tuple[str, ...]
    fixed: dict[str, Any]
    vary: tuple[Distribution, ...]
    data: dict[str, Any]
    """The whole config, its base resolved (relative paths from the config's folder)."""
    bases: tuple[Path, ...] = ()
    """The files the config's base came from (its base, the base's base, ...)."""

    @property
    def text(self) -> str:
        """The config with its base resolved, as TOML (stored with the results: it rebuilds
        this config without the files it came from, :func:`batch_config_from_dict`)."""
        names = ", ".join(p.name for p in self.bases)
        header = (f"{self.path.name}" + (f" with its base ({names}) merged in" if names else "")
                  + ";\nrelative paths are from its folder.")
        return toml_text(self.data, header)

    @property
    def config_hash(self) -> str:
        """What the results depend on: the config with its base resolved (comments and
        [batch] trials aside) and the text of a parameter file it names."""
        data = copy.deepcopy(self.data)
        data.get("batch", {}).pop("trials", None)
        ident = {"config": data}
        params = self.experiment.get("params")
        if isinstance(params, str):
            p = Path(params)
            p = p if p.is_absolute() else self._experiment_dir / p
            ident["params_text"] = p.read_text() if p.is_file() else None
        blob = json.dumps(ident, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()

    def _params_file_tables(self) -> dict[str, dict[str, Any]]:
        name = self.experiment.get("params")
        if not name:
            return {}
        if not isinstance(name, str):
            raise HexleapError(f"params = {name!r} must be a path (a string)")
        path = Path(name)
        path = path if path.is_absolute() else self._experiment_dir / path
        return read_toml(path, "parameter file")

    @property
    def _experiment_dir(self) -> Path:
        return self.path.parent

    def spec(self, index: int) -> TrialSpec:
        """Trial ``index``'s spec: a function of the config and (seed, index) only."""
        seed = int(np.random.SeedSequence(self.seed, spawn_key=(index,)).generate_state(1)[0]
                   & 0x7FFFFFFF)
        values = {d.name: d.draw(self.seed, index) for d in self.vary}
        changes = {**self.fixed, **values}
        trial = {"duration": self.duration, "start_distance": self.start_distance}
        experiment = copy.deepcopy(self.experiment)
        # a parameter file is read here, not on the worker: a cluster's workers need no files
        params: dict[str, dict[str, Any]] = copy.deepcopy(self._params_file_tables())
        experiment.pop("params", None)
        for name, value in changes.items():
            parts = name.split(".")
            if parts[0] == "trial":
                trial[parts[1]] = value
            elif parts[0] == "params":
                params.setdefault(parts[1], {})[parts[2]] = value
            else:
                table = experiment.setdefault(parts[0], {})
                if not isinstance(table, dict):
                    raise HexleapError(f"{name!r}: the experiment's {parts[0]!r} is not a table")
                table[parts[1]] = value
        if "seed" in trial:  # the trial's own seed (checked whole and in range when parsed)
            seed = int(trial["seed"])
        return TrialSpec(index, seed, self.kind, float(trial["duration"]),
                         float(trial["start_distance"]), self.instruments, experiment, params,
                         str(self._experiment_dir), values)


def _check_name(name: str, where: str) -> None:
    parts = name.split(".")
    ok = (parts[0] == "params" and len(parts) == 3) or (parts[0] != "params" and len(parts) == 2)
    if not ok or not all(parts):
        raise HexleapError(f"{where} {name!r} must be 'trial.KEY', 'params.SECTION.KEY' or "
                           "'SECTION.KEY'")
    if parts[0] == "trial" and parts[1] not in _VARIABLE_TRIAL_KEYS:
        raise HexleapError(f"{where} {name!r}: the trial settings that can change are "
                           f"{', '.join('trial.' + k for k in _VARIABLE_TRIAL_KEYS)}")


def _check_seed_values(name: str, where: str, values: tuple) -> None:
    """``trial.seed`` values: whole numbers in [0, MAX_SEED]."""
    for v in values:
        number = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if not (number and v == int(v) and 0 <= v <= MAX_SEED):
            raise HexleapError(f"{where} {name!r}: {v!r} is not a seed (a whole number in "
                               f"[0, {MAX_SEED}])")


def canonical_name(kind: str, name: str) -> str:
    """The dotted name ``name`` means in a batch of ``kind`` (a kind's alias resolved)."""
    return TRIAL_KINDS[kind].aliases.get(name, name) if kind in TRIAL_KINDS else name


def batch_config_from_dict(data: Mapping[str, Any], path: Path,
                           bases: tuple[Path, ...] = ()) -> BatchConfig:
    """A batch config from its tables (as :func:`load_batch_config` reads them from the file
    ``path``; a ``base`` still in them is resolved relative to ``path``)."""
    if "base" in data:
        data = with_base(data, path)
    data = dict(data)
    for sec in BATCH_TABLES:
        if not isinstance(data.get(sec, {}), Mapping):
            raise HexleapError(f"[{sec}] must be a table")
    if "experiment" in data.get("trial", {}):
        raise HexleapError(f"[trial] experiment = {data['trial']['experiment']!r} is the old "
                           f"form; write base = \"{data['trial']['experiment']}\" at the top "
                           "of the batch config (its other tables then change the base's)")
    batch = from_table(BatchSettings, data.get("batch", {}), "batch")
    trial_table = dict(data.get("trial", {}))
    instruments = trial_table.pop("instruments", ["markers", "plate", "imu"])
    trial = from_table(TrialSettings, trial_table, "trial")
    kind, duration, start = trial.kind, trial.duration, trial.start_distance
    if kind not in TRIAL_KINDS:
        raise HexleapError(f"[trial] kind = {kind!r}; known: {', '.join(TRIAL_KINDS)}")
    if not isinstance(instruments, list) or not all(isinstance(i, str) for i in instruments):
        raise HexleapError(f"[trial] instruments = {instruments!r} must be a list of names")
    experiment = {k: copy.deepcopy(v) for k, v in data.items() if k not in BATCH_TABLES}
    tables = TRIAL_KINDS[kind].tables
    unknown = [k for k in experiment if tables is not None and k not in tables]
    if unknown:
        raise HexleapError(f"unknown section {unknown[0]!r}; known: "
                           f"{', '.join((*BATCH_TABLES, *(tables or ())))} (kind = {kind!r})")
    fixed: dict[str, Any] = {}
    said: dict[str, str] = {}  # canonical name -> as the config wrote it

    def canonical(name: str, where: str) -> str:
        _check_name(name, where)
        canon = canonical_name(kind, name)
        if canon in said:
            raise HexleapError(f"{where} {name!r}: {said[canon]!r} already sets it"
                               + (f" ({name!r} is {canon!r} in a {kind!r} trial)"
                                  if canon != name else ""))
        said[canon] = name
        return canon

    for name, value in data.get("set", {}).items():
        canon = canonical(name, "[set]")
        if canon == "trial.seed":
            _check_seed_values(name, "[set]", (value,))
            value = int(value)
        fixed[canon] = value
    vary = []
    for name, spec in data.get("vary", {}).items():
        canon = canonical(name, "[vary]")
        dist = Distribution.parse(name, spec)
        if canon == "trial.seed":
            if dist.kind not in ("values", "choice"):
                raise HexleapError(f"[vary] {name!r}: a seed is given by values or choice, "
                                   f"not {dist.kind}")
            _check_seed_values(name, "[vary]", dist.args)
        vary.append(dist if canon == name else replace(dist, name=canon))
    name = batch.name or path.stem
    return BatchConfig(path, name, batch.trials, batch.seed, kind, experiment, duration, start,
                       tuple(instruments), fixed, tuple(vary), data, tuple(bases))


def stored_batch_config(manifest: Mapping[str, Any]) -> BatchConfig:
    """The batch config a results directory's manifest holds (its text, base merged in),
    rebuilt; a one-line error when its parameter file changed since the batch ran (the hash
    no longer matches) or the manifest lacks it."""
    try:
        text, path = manifest["config_text"], Path(manifest["config_path"])
    except KeyError as exc:
        raise HexleapError(f"the batch manifest has no {exc.args[0]}") from None
    try:
        config = batch_config_from_dict(tomllib.loads(text), path)
    except tomllib.TOMLDecodeError as exc:
        raise HexleapError(f"the batch manifest's config is not valid TOML: {exc}") from None
    if config.config_hash != manifest.get("config_hash"):
        raise HexleapError("the config's parameter file changed since the batch ran")
    return config


def check_trials(n: Any, what: str = "--trials") -> int:
    return int(check_number(what, n, lo=1, hi=MAX_TRIALS, integer=True))


def load_batch_config(path: str | Path) -> BatchConfig:
    """Read and check a batch config; any mistake is a one-line :class:`HexleapError`."""
    path = Path(path)
    data, files = read_config_files(path, "batch config")
    try:
        return batch_config_from_dict(data, path, files[1:])
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
