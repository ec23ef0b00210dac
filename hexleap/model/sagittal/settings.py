"""What only the sagittal model has: its identified numbers, its variants and its solver.

Everything else the model reads from the robot's own sources -- :class:`~hexleap.params.RobotParams`
(masses, sizes, motor) and :class:`~hexleap.robot.config.ModelConfig` (leg variant, timestep,
contact solref/solimp, rim pieces, hinge damping) -- the very values the MuJoCo builder reads.
:class:`SagittalSettings` is a ``[sagittal]`` table (:func:`hexleap.config_tables.from_table`):
the default plus a diff.

The identified numbers (the effective friction of each stance) are facts about the robot, kept
in one data file, :data:`IDENTIFIED_FILE` (``hexleap/data/sagittal_identified.toml``), with
where they come from: ``hexleap lab identify DIR --write`` fits them on a batch of the
robot's own leaps and writes them there with the batch, its trials and the fit's residuals.
The defaults below read that file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hexleap.config_tables import check_fields, setting
from hexleap.errors import HexleapError
from hexleap.files import read_toml

IDENTIFIED_FILE = Path(__file__).resolve().parents[2] / "data" / "sagittal_identified.toml"
"""The identified values and their provenance (``hexleap lab identify --write``)."""
IDENTIFIED_KEYS = ("friction_first_step", "friction_second_step")
"""The settings an identification fits (its ``[sagittal]`` table)."""


def read_identified(path: str | Path = IDENTIFIED_FILE) -> dict:
    """An identification file: ``[sagittal]`` (the values of :data:`IDENTIFIED_KEYS`) and
    ``[identification]`` (where they come from)."""
    data = read_toml(path, "sagittal identification file")
    values = data.get("sagittal")
    if not isinstance(values, dict) or any(
            not isinstance(values.get(k), (int, float)) or isinstance(values.get(k), bool)
            for k in IDENTIFIED_KEYS):
        raise HexleapError(f"{path}: needs a [sagittal] table with "
                           f"{', '.join(IDENTIFIED_KEYS)}")
    return data


_IDENTIFIED = read_identified()["sagittal"]

REFERENCE_FLOOR_FRICTION = 1.0
"""The floor the effective frictions are stated for (``[ground] friction``, the package
default's). On another floor the model takes each effective friction times that floor's
friction over this: identified afresh on floors of 0.7 and 1.3 the effective frictions came
out 0.70 and 1.25-1.31 times the nominal floor's (docs/sagittal_model.md)."""
FRICTION_BOUNDS = (0.3, 1.5)
"""Allowed effective friction [-]: a planar stand-in for the robot's 3-D friction (mu = 1 on
the robot, part of it spent sideways), so below the robot's, and never far above it."""


@dataclass(frozen=True)
class SagittalSettings:
    """The sagittal model's own settings. Units SI."""

    friction_first_step: float = setting(
        float(_IDENTIFIED["friction_first_step"]), "Effective leg-ground friction of the "
        "leap's first stance (trigger to first take-off). Identified on the robot's own "
        "leaps (hexleap/data/sagittal_identified.toml: the batch and trials it was fitted "
        "on, the fit's residuals; `hexleap lab identify`). A planar stand-in for the "
        "robot's 3-D friction, part of it spent sideways; stated for a floor of "
        f"[ground] friction {REFERENCE_FLOOR_FRICTION:g}, scaled with the floor's friction "
        "on another.",
        lo=FRICTION_BOUNDS[0], hi=FRICTION_BOUNDS[1])
    friction_second_step: float = setting(
        float(_IDENTIFIED["friction_second_step"]), "Effective friction of the second "
        "stance (second touch-down, tail strike included, to second take-off). Identified "
        "as friction_first_step: its six landing legs also slide sideways.",
        lo=FRICTION_BOUNDS[0], hi=FRICTION_BOUNDS[1])
    friction_landing: float = setting(
        float(_IDENTIFIED["friction_second_step"]), "Effective friction from the landing on "
        "(third stance and later). Not identified (no replay reaches a landing): taken as "
        "the second stance's (a six-leg touch-down too).",
        lo=FRICTION_BOUNDS[0], hi=FRICTION_BOUNDS[1])
    contacts_per_piece: int = setting(
        2, "MuJoCo contacts that one planar floor contact stands for: the robot's plane-mesh "
        "(plane-box) collision puts one under each edge of the tread (y = +-width/2) at each "
        "of a rim piece's lowest mesh vertices (at each of the shell's lowest corners), at "
        "the same sagittal point. Without roll the planar contact carries their sum (its "
        "regulariser is divided by this); with roll they are separate contacts spread evenly "
        "across the tread (2: its two edges; 1: its centre line), the shell's at its own "
        "corners.", lo=1, hi=4)
    lumped_pairs: bool = setting(
        False, "Three legs, each a left/right pair lumped (two legs' mass, springs and "
        "dampers, two motors): the three-leg model's convention. False: six legs.")
    shell_contact: bool = setting(
        True, "The chassis shell's corners touch the floor and the obstacle (the tail strike "
        "of every second touch-down).")
    contact_sweeps: int = setting(
        60, "Projected Gauss-Seidel sweeps of a contact solve whose active-set steps cycle "
        "(rare: one contact step in a thousand of a leap; the others are solved by the "
        "active-set steps alone, from the last step's contact states).", lo=1)
    contact_tolerance: float = setting(
        1e-9, "Those sweeps stop when one changes no force by more than this times the "
        "largest force.", lo=0.0, lo_open=True, hi=1e-3)
    roll: bool = setting(
        True, "The body rolls: a fourth body degree of freedom (small-angle, about the "
        "forward axis through the chassis origin), the legs at their hips' lateral offsets "
        "and every floor contact at its own lateral place (each tread edge, each shell "
        "corner), so that the legs' normal forces balance in roll as on the robot (a "
        "tripod's lone leg carries half the weight). False: roll held at zero, the planar "
        "model (the tread's edges and the shell's side corners merged). Six legs only: "
        "lumped pairs have no roll.")

    def __post_init__(self) -> None:
        check_fields(self, "sagittal")

    def friction(self, stance: int, floor: float = REFERENCE_FLOOR_FRICTION) -> float:
        """The effective friction of stance ``stance`` (1: first step, 2: second, >= 3:
        landing and after) on a floor of friction ``floor`` (``[ground] friction``)."""
        mu = (self.friction_first_step if stance <= 1 else
              self.friction_second_step if stance == 2 else self.friction_landing)
        return mu * floor / REFERENCE_FLOOR_FRICTION


__all__ = ["SagittalSettings", "FRICTION_BOUNDS", "REFERENCE_FLOOR_FRICTION", "IDENTIFIED_FILE",
           "IDENTIFIED_KEYS", "read_identified"]
