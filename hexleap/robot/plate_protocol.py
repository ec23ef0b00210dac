"""The paper's Fig. 9 leg test, as numbers and model geometry (no simulation here).

The hip is clamped and turned so that the rim point ``contact_deg`` from the toe faces
straight down; a flat, frictionless plate below touches the unloaded rim there and is pushed
up (toward the hip) by a deflection; the plate's force is recorded. Six contact points 10 deg
apart (0-50 deg) and five deflections (2-10 mm), as in the paper. The model's force is
:func:`hexleap.model.leg.frictionless_plate_force`; the MuJoCo rig is
:mod:`hexleap.sim.plate_test`.
"""

from __future__ import annotations

from hexleap.model.leg import LegGeometry, plate_contact
from hexleap.params import RobotParams

CONTACTS_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0)
"""Rim angles of the plate's first contact, from the toe [deg]."""
DEFLECTIONS_M = (0.002, 0.004, 0.006, 0.008, 0.010)
"""Plate travel toward the hip [m]."""


def model_contact_angle(p: RobotParams, contact_deg: float, deflection: float) -> float:
    """Rim angle [rad] of the model leg's contact in the plate test; negative means past the
    toe, off the physical rim (the model's own construction, :func:`hexleap.model.leg.plate_contact`),
    so the robot side knows which points the physical rim can follow."""
    _, gamma = plate_contact(LegGeometry.from_params(p), contact_deg, deflection)
    return -gamma
