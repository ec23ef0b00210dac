"""The paper's Fig. 9 leg test, as numbers and model geometry (no simulation here).

The hip is clamped and turned so that the rim point ``contact_deg`` from the toe faces
straight down; a flat, frictionless plate below touches the unloaded rim there and is pushed
up (toward the hip) by a deflection; the plate's force is recorded. Six contact points 10 deg
apart (0-50 deg) and five deflections (2-10 mm), as in the paper. The model's force is
:func:`hexleap.model.leg.frictionless_plate_force`; the MuJoCo rig is
:mod:`hexleap.sim.plate_test`.
"""

from __future__ import annotations

import math

from hexleap.model.leg import LegGeometry, rotate
from hexleap.params import RobotParams

CONTACTS_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0)
"""Rim angles of the plate's first contact, from the toe [deg]."""
DEFLECTIONS_M = (0.002, 0.004, 0.006, 0.008, 0.010)
"""Plate travel toward the hip [m]."""


def model_contact_angle(p: RobotParams, contact_deg: float, deflection: float) -> float:
    """Rim angle [rad] of the model leg's contact in the plate test; negative means past the
    toe, off the physical rim.

    The same construction and bisection as :func:`hexleap.model.leg.frictionless_plate_force`
    (the arc turns to gamma and touches at rim angle -gamma), which returns only the force;
    this returns the angle, so the robot side knows which points the physical rim can follow.
    """
    g = LegGeometry.from_params(p).as_array()
    beta = -math.radians(contact_deg)
    sz = rotate(beta, g[1], g[2])[1]

    def lowest(gamma):
        return sz + rotate(gamma, g[3], g[4])[1] - g[0]

    target = lowest(beta) + deflection
    turn = 1.0 if lowest(beta + 1e-6) > lowest(beta) else -1.0
    lo, hi = beta, beta + turn * 1.5
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lowest(mid) < target else (lo, mid)
    return -0.5 * (lo + hi)
