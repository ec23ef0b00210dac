"""Fit the flexible leg's hinge stiffness so the MuJoCo plate test matches the model's.

:func:`fit_flexible` starts from the small-deflection compliance solution
(:func:`hexleap.robot.flexure.compliance_guess`, linear in the hinge compliances) and refines
it in MuJoCo (:func:`hexleap.sim.plate_test.run_plate_test`) with scipy least squares on the
relative force error at the on-rim points. The result, ratios k_i / K_t, is data:
:func:`hexleap.robot.flexure.write_flexure_fit` stores it for the builder.
"""

from __future__ import annotations

import numpy as np

from hexleap.params import RobotParams
from hexleap.robot.config import ModelConfig
from hexleap.robot.flexure import (
    STIFFNESS_RATIO_BOUNDS,
    FlexureFit,
    compliance_guess,
    geometry_key,
)
from hexleap.robot.legs import LegShape
from hexleap.sim.plate_test import PlateTest, run_plate_test

FLEXIBLE_RMS_BOUND = 0.45
"""What the fitted flexible leg is held to: rms relative force error <= 45 % on the rim
points (it reaches ~38 %; a hinge chain on the physical rim cannot copy the model's off-rim
pivot, docs/robot.md)."""


def fit_flexible(p: RobotParams, config: ModelConfig | None = None, *, refine: bool = True,
                 verbose: bool = False, on_test=None) -> tuple[np.ndarray, PlateTest]:
    """Fit the flexible leg's hinge stiffness ratios k_i / K_t. Returns (ratios, PlateTest).
    ``on_test(line)``, if given, is called after each plate test of the search with its
    one-line summary (``verbose``: printed, when there is no ``on_test``)."""
    from scipy.optimize import least_squares

    config = config or ModelConfig(leg_variant="flexible")
    shape = LegShape.from_params(p)
    pieces = shape.pieces("flexible", config.flex_segments)
    K = p.leg.spring_stiffness
    ratios = compliance_guess(p, pieces)
    lo, hi = np.log(STIFFNESS_RATIO_BOUNDS[0]), np.log(STIFFNESS_RATIO_BOUNDS[1])
    x0 = np.clip(np.log(ratios), lo + 1e-6, hi - 1e-6)

    def residual(x):
        test = run_plate_test(p, "flexible", K * np.exp(x), config)
        line = (f"  k/K_t = {np.round(np.exp(x), 4)}  rms {test.rms_error_on_rim:.4f} max "
                f"{test.max_error_on_rim:.4f}")
        if on_test is not None:
            on_test(line)
        elif verbose:
            print(line)
        return test.relative_error[test.on_rim]

    if refine:
        sol = least_squares(residual, x0, bounds=(lo, hi), diff_step=0.02, xtol=1e-3,
                            ftol=1e-3, max_nfev=25)
        x0 = sol.x
    ratios = np.exp(x0)
    return ratios, run_plate_test(p, "flexible", K * ratios, config)


def flexure_fit(p: RobotParams, config: ModelConfig, ratios, test: PlateTest) -> FlexureFit:
    """The fit as the data record the builder reads."""
    return FlexureFit(geometry_key(p, config), tuple(float(r) for r in ratios),
                      test.rms_error_on_rim, test.max_error_on_rim)
