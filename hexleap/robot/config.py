"""Simulation settings of the MuJoCo robot that are not robot facts.

The robot itself (masses, sizes, motor constants) comes from :mod:`hexleap.params`. What is
here are modelling choices: how the flexible leg is discretised, how soft the contact is, the
physics timestep. They are loaded from the ``[model]`` table of an experiment TOML
(``experiments/run.toml``, :func:`hexleap.config_tables.from_table`); every key has a default,
so a file lists only its diff.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexleap.config_tables import check_fields, setting
from hexleap.errors import HexleapError
from hexleap.robot.constants import LEG_VARIANTS
from hexleap.robot.mounts import DOWN_BEAM_TILT_DEG, DOWN_TILT_RANGE_DEG

MAX_TIMESTEP_S = 0.002
"""The physics timestep may not exceed the 2 ms (500 Hz) control period [s]."""
MIN_TIMESTEP_S = 1e-5
"""Finest physics timestep [s]: 200 steps a control period, 25 times finer than the
default (a finer one only makes a run take hours: 1e-9 s made 0.3 s of running a hang)."""
MAX_CONTACT_TIMECONST_S = 0.02
"""Softest robot-ground contact [s]: MuJoCo's own default time constant, where the robot
already sinks about 13 mm into the floor (at 0.1 s it sinks 105 mm, at 1e308 s 417 mm: a
robot running in the floor, not on it)."""
MIN_FLEX_SEGMENTS = 5
"""Fewest rim pieces of the flexible leg (the first is clamped to the hub)."""
MAX_FLEX_SEGMENTS = 24
"""Most rim pieces of the flexible leg: a piece of the 0.204 m half-circle rim stays no
shorter than the 8 mm polyethylene strip is thick (a shorter one is no longer a bending
strip), and the Fig. 9 fit, one plate test per piece and step, stays minutes."""


@dataclass(frozen=True)
class ModelConfig:
    """How the robot is turned into MJCF. Units SI."""

    leg_variant: str = setting(
        "flexible", "``flexible`` (a chain of rigid rim pieces joined by calibrated flexure "
        "hinges: the default, closest to the real polyethylene leg), ``rslip`` (one torsion "
        "hinge on the rim at the paper's 35 deg, the three-leg model's own leg), or ``rigid`` "
        "(no compliance).", choices=LEG_VARIANTS)
    flex_segments: int = setting(
        6, "Rim pieces of the flexible leg; the first is clamped to the hub.",
        lo=MIN_FLEX_SEGMENTS, hi=MAX_FLEX_SEGMENTS)
    timestep: float = setting(
        0.00025, "Physics timestep; the 500 Hz controller runs every 1 / (500 timestep) steps.",
        unit="s", lo=MIN_TIMESTEP_S, hi=MAX_TIMESTEP_S)
    contact_timeconst: float = setting(
        0.001, "Robot-ground contact solref time constant (critically damped, dampratio 1): "
        "stiff enough for millimetre penetration under the robot's weight, >= 2 timesteps "
        "for stability.", unit="s", lo=0.0, lo_open=True, hi=MAX_CONTACT_TIMECONST_S)
    contact_solimp: tuple[float, float, float] = setting(
        (0.95, 0.99, 0.001), "Contact impedance (dmin, dmax, width [m]) ramping over the "
        "first millimetre.", lo=0.0, hi=1.0, length=3)
    hinge_damping_time: float = setting(
        0.0005, "Rim-hinge damping / stiffness: damping c = k * this. Polyethylene is lossy; "
        "this damps the fast flexure modes in a few periods (damping ratio ~0.5 for the "
        "flexible leg).", unit="s", lo=0.0, lo_open=True)
    hip_damping: float = setting(
        0.0, "Extra viscous friction at the hip beyond the motor's back-EMF. Ours: 0.",
        unit="N m s/rad", lo=0.0)
    down_ranger_tilt_deg: float = setting(
        DOWN_BEAM_TILT_DEG, "The downward rangefinder's beam below the body's forward axis "
        "(hexleap.robot.mounts.DownRangerMount; the ditch's edge trigger reads it).",
        unit="deg", lo=DOWN_TILT_RANGE_DEG[0], hi=DOWN_TILT_RANGE_DEG[1])

    def __post_init__(self) -> None:
        check_fields(self, "model")
        if self.contact_timeconst < 2 * self.timestep:
            raise HexleapError(
                f"[model] contact_timeconst = {self.contact_timeconst} s must be at least two "
                f"timesteps ({2 * self.timestep} s) or the contact is unstable")


__all__ = ["MAX_FLEX_SEGMENTS", "MIN_FLEX_SEGMENTS", "ModelConfig"]
