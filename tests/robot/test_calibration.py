"""Fig. 9 plate test in MuJoCo against the three-leg model's force-deflection."""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.robot import calibration as cal
from hexleap.robot import flex_calibration as cache
from hexleap.robot.config import ModelConfig

P = default_params()


@pytest.fixture(scope="module")
def rslip():
    return cal.run_plate_test(P, "rslip")


def test_rslip_leg_reproduces_the_model_curve(rslip):
    # the MuJoCo leg is the model's mechanism: within 5 % wherever the model's contact stays
    # on the physical rim (21 of 30 points); the rest roll off the toe in the model
    assert rslip.on_rim.sum() >= 20
    assert rslip.max_error_on_rim <= cal.FIT_TOLERANCE
    assert rslip.force.shape == (6, 5)
    # forces grow with deflection at every contact point
    assert np.all(np.diff(rslip.force[rslip.on_rim.all(axis=1)], axis=1) > 0)


def test_rslip_leg_is_stiffer_near_the_pivot_line(rslip):
    # the model's plate force line passes close to the pivot for contacts ~35 deg from the toe
    assert rslip.force[3, 0] > 3 * rslip.force[0, 0]


def test_flexible_calibration_cache_matches_geometry_and_stated_error():
    cfg = ModelConfig()
    assert tuple(cache.GEOMETRY_KEY) == cal.geometry_key(P, cfg)
    assert len(cache.STIFFNESS_RATIOS) == cfg.flex_segments - 1
    test = cal.run_plate_test(P, "flexible")
    # stated tolerance (docs/robot.md): a chain of hinges on the physical rim cannot have the
    # model's virtual pivot ahead of the hip; the fit reaches ~37 % rms on the rim points
    assert test.rms_error_on_rim <= 0.45
    assert test.rms_error_on_rim == pytest.approx(cache.RMS_RELATIVE_ERROR, abs=0.02)
    # it is far better than an unfitted uniform chain at the spring's own stiffness
    uniform = cal.run_plate_test(P, "flexible", [P.leg.spring_stiffness] * 5)
    assert uniform.rms_error_on_rim > 2 * test.rms_error_on_rim
