"""Stiffness of the flexible leg's rim hinges: the fitted ratios (data) and the first guess.

The MuJoCo builder and the leg calibration both read this module, and it reads neither: the
fit (:mod:`hexleap.sim.leg_fit`, ``hexleap sim calibrate-leg --write``) writes its result to
``hexleap/data/flexure_stiffness.toml``, the builder reads it from there. The ratios
k_i / K_t depend only on the leg's geometry (:func:`geometry_key`); for another geometry the
small-deflection guess (:func:`compliance_guess`) is used until the leg is refitted.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import read_toml, write_toml
from hexleap.params import RobotParams
from hexleap.robot.config import ModelConfig
from hexleap.robot.legs import LegShape, RimPiece
from hexleap.robot.plate_protocol import CONTACTS_DEG

FLEXURE_DATA_FILE = Path(__file__).resolve().parents[1] / "data" / "flexure_stiffness.toml"
"""The package's fitted ratios (written by ``hexleap sim calibrate-leg --write``)."""
STIFFNESS_RATIO_BOUNDS = (2.0, 40.0)
"""Bounds of the flexible fit's k_i / K_t: below 2 the toe piece folds under running loads."""
GEOMETRY_KEYS = ("radius", "hip_offset", "spring_angle_deg", "rim_thickness", "width", "mass",
                 "flex_segments")
"""What the ratios depend on: the ``[leg]`` geometry and the number of rim pieces."""


def geometry_key(p: RobotParams, config: ModelConfig) -> tuple[float, ...]:
    """The values of :data:`GEOMETRY_KEYS` for this parameter set and leg discretisation."""
    return (round(p.leg.radius, 9), round(p.leg.hip_offset, 9), round(p.leg.spring_angle_deg, 9),
            round(p.leg.rim_thickness, 9), round(p.leg.width, 9), round(p.leg.mass, 9),
            float(config.flex_segments))


@dataclass(frozen=True)
class FlexureFit:
    """A fitted flexible leg: hinge stiffness ratios k_i / K_t (hip to toe) and how well the
    MuJoCo plate test then matches the model (relative force error, on-rim points)."""

    geometry_key: tuple[float, ...]
    stiffness_ratios: tuple[float, ...]
    rms_relative_error: float
    max_relative_error: float


def read_flexure_fit(path: str | Path = FLEXURE_DATA_FILE) -> FlexureFit:
    data = read_toml(path, "flexure stiffness file")
    try:
        geom, fit = data["geometry"], data["fit"]
        return FlexureFit(tuple(float(geom[k]) for k in GEOMETRY_KEYS),
                          tuple(float(r) for r in fit["stiffness_ratios"]),
                          float(fit["rms_relative_error"]), float(fit["max_relative_error"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise HexleapError(f"{path}: not a flexure stiffness file ({exc!r} missing or bad)") \
            from None


def write_flexure_fit(path: str | Path, fit: FlexureFit) -> None:
    write_toml(path, {
        "geometry": dict(zip(GEOMETRY_KEYS, fit.geometry_key)),
        "fit": {"stiffness_ratios": [round(float(r), 6) for r in fit.stiffness_ratios],
                "rms_relative_error": round(fit.rms_relative_error, 4),
                "max_relative_error": round(fit.max_relative_error, 4)},
    }, header=(
        "Fitted flexible-leg hinge stiffness (written by `hexleap sim calibrate-leg --write`).\n"
        "Ratios k_i / K_t of the rim hinges from the hip toward the toe, fitted so the MuJoCo\n"
        "leg reproduces the three-leg model's Fig. 9 force-deflection; valid for [geometry]\n"
        "(hexleap.robot.flexure.geometry_key). Errors: relative plate force, on-rim points."))


def compliance_guess(p: RobotParams, pieces: list[RimPiece]) -> np.ndarray:
    """Small-deflection fit of the hinge stiffness ratios k_i / K_t.

    The plate pushes at the contact point P along the rim's inward normal u. Its moment arm
    about a hinge H is |(P - H) x u|, so the plate compliance of a chain is
    sum_i arm_i^2 / k_i over the hinges between the clamp and the contact, and the model's is
    arm_S^2 / K_t about its pivot S. That is linear in 1/k_i: bounded least squares on the
    relative compliance error.
    """
    from scipy.optimize import lsq_linear

    shape = LegShape.from_params(p)
    S = np.array(shape.geometry.spring_point)

    def arm(theta_c, hinge):
        px, pz = shape.rim_point(theta_c)
        n = shape.outward(theta_c)
        return abs((px - hinge[0]) * n[2] - (pz - hinge[1]) * n[0])

    th_c = np.radians(CONTACTS_DEG)
    hinges = pieces[1:]
    A = np.array([[arm(t, h.origin) ** 2 if h.theta_hi > t else 0.0 for h in hinges]
                  for t in th_c])
    b = np.array([arm(t, S) ** 2 for t in th_c])
    lo, hi = 1.0 / STIFFNESS_RATIO_BOUNDS[1], 1.0 / STIFFNESS_RATIO_BOUNDS[0]
    res = lsq_linear(A / b[:, None], np.ones_like(b), bounds=(lo, hi))
    return 1.0 / res.x


def flexible_stiffness(p: RobotParams, config: ModelConfig,
                       path: str | Path = FLEXURE_DATA_FILE) -> np.ndarray:
    """Hinge stiffness [N m/rad] of the flexible leg: fitted ratios x K_t.

    If the leg geometry differs from the one the ratios were fitted for, the small-deflection
    guess is used instead (instant, but a different robot: see docs/robot.md), and
    ``hexleap sim calibrate-leg --write`` refits it in MuJoCo.
    """
    fit = read_flexure_fit(path)
    if fit.geometry_key == geometry_key(p, config):
        ratios = np.array(fit.stiffness_ratios)
    else:
        shape = LegShape.from_params(p)
        ratios = compliance_guess(p, shape.pieces("flexible", config.flex_segments))
    return p.leg.spring_stiffness * ratios


def rim_stiffness(p: RobotParams, config: ModelConfig) -> list[float]:
    """Stiffness [N m/rad] of the hinge above each rim piece k >= 1 of ``config``'s leg."""
    if config.leg_variant == "rslip":
        return [p.leg.spring_stiffness]
    if config.leg_variant == "flexible":
        return list(flexible_stiffness(p, config))
    return []
