"""Simulation settings of the MuJoCo robot that are not robot facts.

The robot itself (masses, sizes, motor constants) comes from :mod:`hexleap.params`. What is
here are modelling choices: how the flexible leg is discretised, how soft the contact is, the
physics timestep. They are loaded from the ``[model]`` table of an experiment TOML
(``experiments/run.toml``); every key has a default, so a file lists only its diff.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

from hexleap.errors import HexleapError
from hexleap.robot.constants import LEG_VARIANTS


@dataclass(frozen=True)
class ModelConfig:
    """How the robot is turned into MJCF. Units SI."""

    leg_variant: str = "flexible"
    """``flexible`` (a chain of rigid rim pieces joined by calibrated flexure hinges: the
    default, closest to the real polyethylene leg), ``rslip`` (one torsion hinge on the rim at
    the paper's 35 deg, the three-leg model's own leg), or ``rigid`` (no compliance)."""
    flex_segments: int = 6
    """Rim pieces of the flexible leg (>= 5); the first is clamped to the hub."""
    timestep: float = 0.00025
    """Physics timestep [s]; the 500 Hz controller runs every ``1 / (500 timestep)`` steps."""
    contact_timeconst: float = 0.001
    """Leg-ground contact solref time constant [s] (critically damped, dampratio 1): stiff
    enough for millimetre penetration under the robot's weight, >= 2 timesteps for stability."""
    contact_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    """Contact impedance (dmin, dmax, width [m]) ramping over the first millimetre."""
    hinge_damping_time: float = 0.0005
    """Rim-hinge damping / stiffness [s]: damping c = k * this. Polyethylene is lossy; this
    damps the fast flexure modes in a few periods (damping ratio ~0.5 for the flexible leg)."""
    hip_damping: float = 0.0
    """Extra viscous friction at the hip [N m s/rad] beyond the motor's back-EMF. Ours: 0."""

    def __post_init__(self) -> None:
        if self.leg_variant not in LEG_VARIANTS:
            raise HexleapError(f"[model] leg_variant = {self.leg_variant!r}; known: "
                               f"{', '.join(LEG_VARIANTS)}")
        if isinstance(self.flex_segments, bool) or not isinstance(self.flex_segments, int) \
                or self.flex_segments < 5:
            raise HexleapError(f"[model] flex_segments = {self.flex_segments!r} must be an "
                               "integer >= 5")
        for name in ("timestep", "contact_timeconst", "hinge_damping_time"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0):
                raise HexleapError(f"[model] {name} = {v!r} must be a positive number")
        if not self.timestep <= 0.002:
            raise HexleapError(f"[model] timestep = {self.timestep} s is longer than the 2 ms "
                               "control period")
        if self.contact_timeconst < 2 * self.timestep:
            raise HexleapError(
                f"[model] contact_timeconst = {self.contact_timeconst} s must be at least two "
                f"timesteps ({2 * self.timestep} s) or the contact is unstable")
        if len(self.contact_solimp) != 3:
            raise HexleapError("[model] contact_solimp must have three numbers")
        object.__setattr__(self, "contact_solimp", tuple(float(x) for x in self.contact_solimp))
        object.__setattr__(self, "timestep", float(self.timestep))


def _from_table(cls, table: Mapping[str, Any], section: str):
    """A ``cls`` dataclass from a TOML table: unknown keys and wrong types are errors."""
    if not isinstance(table, Mapping):
        raise HexleapError(f"[{section}] must be a table of key = value")
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            raise HexleapError(f"unknown key [{section}] {key!r}; known keys: "
                               f"{', '.join(known)}")
    base = cls()
    kwargs = {}
    for key, value in table.items():
        default = getattr(base, key)
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif isinstance(default, float):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            value = float(value) if ok else value
        elif isinstance(default, tuple):
            ok = isinstance(value, list)
            value = tuple(value) if ok else value
        else:
            ok = isinstance(value, type(default))
        if not ok:
            raise HexleapError(f"[{section}] {key} = {value!r} has the wrong type "
                               f"(expected {type(default).__name__})")
        kwargs[key] = value
    return replace(base, **kwargs)


def model_config_from_table(table: Mapping[str, Any]) -> ModelConfig:
    return _from_table(ModelConfig, table, "model")


__all__ = ["ModelConfig", "model_config_from_table"]
