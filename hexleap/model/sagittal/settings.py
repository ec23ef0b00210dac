"""What only the sagittal model has: its identified numbers, its variants and its solver.

Everything else the model reads from the robot's own sources -- :class:`~hexleap.params.RobotParams`
(masses, sizes, motor) and :class:`~hexleap.robot.config.ModelConfig` (leg variant, timestep,
contact solref/solimp, rim pieces, hinge damping) -- the very values the MuJoCo builder reads.
:class:`SagittalSettings` is a ``[sagittal]`` table (:func:`hexleap.config_tables.from_table`):
the default plus a diff.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexleap.config_tables import check_fields, setting

FRICTION_BOUNDS = (0.3, 1.5)
"""Allowed effective friction [-]: a planar stand-in for the robot's 3-D friction (mu = 1 on
the robot, part of it spent sideways), so below the robot's, and never far above it."""


@dataclass(frozen=True)
class SagittalSettings:
    """The sagittal model's own settings. Units SI."""

    friction_first_step: float = setting(
        1.00, "Effective leg-ground friction of the leap's first stance (trigger to first "
        "take-off). Identified on robot trials: fitted on the 11 training trials of "
        "/work/research/data (the shipped hurdle trial and sweep 0-9, MuJoCo at 44bbff9; "
        "/work/research/evaluate_sagittal.py), judged on 20 others: with roll the robot's "
        "own [ground] friction 1.0; with roll held at zero the fit is 0.97 (a stand-in for "
        "the tripod's loads the plane splits wrongly).",
        lo=FRICTION_BOUNDS[0], hi=FRICTION_BOUNDS[1])
    friction_second_step: float = setting(
        0.93, "Effective friction of the second stance (second touch-down, tail strike "
        "included, to second take-off). Identified on robot trials, as "
        "friction_first_step, with friction_landing the same (0.94 with roll held at zero; "
        "the fit is flat over 0.88-0.96): its six landing legs also slide sideways.",
        lo=FRICTION_BOUNDS[0], hi=FRICTION_BOUNDS[1])
    friction_landing: float = setting(
        0.93, "Effective friction from the landing on (third stance and later). Not "
        "identified: taken as the second stance's (a six-leg touch-down too).",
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

    def friction(self, stance: int) -> float:
        """The effective friction of stance ``stance`` (1: first step, 2: second, >= 3:
        landing and after)."""
        return (self.friction_first_step if stance <= 1 else
                self.friction_second_step if stance == 2 else self.friction_landing)


__all__ = ["SagittalSettings", "FRICTION_BOUNDS"]
