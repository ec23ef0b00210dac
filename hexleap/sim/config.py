"""Experiment configuration: a TOML file that is the package default plus a short diff.

```toml
base = "other.toml"        # optional: start from that config (hexleap.files.read_config)
params = "my_robot.toml"   # optional robot parameter file (relative to this file)
[model]                    # hexleap.robot.config.ModelConfig: leg variant, timestep, contact
leg_variant = "flexible"
[gait]                     # hexleap.control.GaitParams: the Buehler clock and PD gains
slow_angle_deg = 60.0
[run]                      # RunSettings: how long, which seed, what is measured
duration = 10.0
start_yaw_deg = 0.0
[scene]                    # a leap experiment's only: hexleap.robot.scenes.SceneSettings
hurdle_height = 0.095
```
Unknown sections or keys are errors (a typo must not silently run the default), and so is a
``[scene]`` in an experiment without a ``[leap]`` (plain running has no obstacle to size).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

from hexleap.config_tables import check_fields, from_table, params_file, setting
from hexleap.control.buehler_clock import GaitParams
from hexleap.errors import HexleapError
from hexleap.files import read_config
from hexleap.params import RobotParams, default_params, load_params
from hexleap.robot.config import ModelConfig
from hexleap.robot.scene_settings import SceneSettings

MAX_DURATION_S = 600.0
"""Longest run [s]: 10 simulated minutes (about 3 wall-clock minutes on one core, a 70 MB
trajectory). A longer run is a typo, not an experiment."""


@dataclass(frozen=True)
class RunSettings:
    duration: float = setting(10.0, "Simulated time.", unit="s", lo=0.0, lo_open=True,
                              hi=MAX_DURATION_S)
    seed: int = setting(0, "Seeds the initial perturbation (same config and seed: identical "
                        "trajectory).", lo=0)
    initial_noise: float = setting(0.0, "Std of a random perturbation of the initial hip "
                                   "angles (0: none).", unit="rad", lo=0.0)
    measure_after: float = setting(2.0, "Speed and stride are measured after this start-up "
                                   "transient.", unit="s", lo=0.0)
    first_stance: str = setting("A", "The tripod in mid-stance at t = 0 (A or B). The robot is "
                                "mirror-symmetric, and its running gait alternates between two "
                                "touch-down states: which tripod starts picks one of the two "
                                "mirror-image gaits.")
    start_yaw_deg: float = setting(
        0.0, "The robot's heading at t = 0: its initial pose turned about the vertical through "
        "the chassis frame (+ = to the left, toward +y); the obstacle stays across the world's "
        "x axis, so the robot meets it at this angle.", unit="deg", lo=-180.0, hi=180.0)

    def __post_init__(self) -> None:
        check_fields(self, "run")
        if self.first_stance not in ("A", "B"):
            raise HexleapError(f"[run] first_stance = {self.first_stance!r}; known: A, B")

    def clock_start(self, period: float) -> float:
        """The Buehler clock's ``t_start`` [s] for this start: A mid-stance at 0, or B."""
        return 0.0 if self.first_stance == "A" else -period / 2


@dataclass(frozen=True)
class ExperimentConfig:
    params: RobotParams = field(default_factory=default_params)
    model: ModelConfig = field(default_factory=ModelConfig)
    gait: GaitParams = field(default_factory=GaitParams)
    run: RunSettings = field(default_factory=RunSettings)
    scene: SceneSettings = field(default_factory=SceneSettings)
    """The obstacle's size (a leap experiment's ``[scene]``; the paper's by default)."""

    def on_floor(self, friction: float) -> "ExperimentConfig":
        """A copy on a floor of this friction (the parameter set's [ground] friction)."""
        return replace(self, params=self.params.on_floor(friction))

    def with_changes(self, **sections: Mapping[str, Any]) -> "ExperimentConfig":
        """A copy with ``{section: {key: value}}`` replaced (model, gait, run, scene)."""
        out = self
        for name, values in sections.items():
            out = replace(out, **{name: replace(getattr(out, name), **values)})
        return out


_SECTIONS = {"model": ModelConfig, "gait": GaitParams, "run": RunSettings}
_LEAP_SECTIONS = {**_SECTIONS, "scene": SceneSettings}
"""A leap experiment's robot and world: what :func:`config_from_dict` reads with ``leap``."""


def config_from_dict(data: Mapping[str, Any], base_dir: Path | None = None,
                     leap: bool = False) -> ExperimentConfig:
    """The robot config of an experiment's tables; ``leap``: a leap experiment's (its
    ``[leap]`` table read elsewhere, :mod:`hexleap.sim.leap_config`), which may size its
    obstacle with a ``[scene]`` table."""
    sections = _LEAP_SECTIONS if leap else _SECTIONS
    for key in data:
        if key == "scene" and not leap:
            raise HexleapError("[scene] sizes a leap's obstacle: this experiment has no [leap] "
                               "table")
        if key not in (*sections, "params"):
            raise HexleapError(f"unknown section or key {key!r}; known: params, "
                               f"{', '.join(sections)}")
    path = params_file(data, base_dir)
    params = default_params() if path is None else load_params(path)
    kwargs = {name: from_table(cls, data.get(name), name) for name, cls in sections.items()}
    return ExperimentConfig(params=params, **kwargs)


def load_config(path: str | Path | None) -> ExperimentConfig:
    """Load an experiment TOML (None: all defaults)."""
    if path is None:
        return ExperimentConfig()
    path = Path(path)
    data = read_config(path, "config file")
    try:
        return config_from_dict(data, path.parent)
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
