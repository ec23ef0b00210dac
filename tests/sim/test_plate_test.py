"""Fig. 9 plate test in MuJoCo against the three-leg model's force-deflection."""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.robot.config import ModelConfig
from hexleap.robot.flexure import (FlexureFit, geometry_key, read_flexure_fit,
                                   write_flexure_fit)
from hexleap.sim.leg_fit import FLEXIBLE_RMS_BOUND
from hexleap.sim.plate_test import RSLIP_TOLERANCE, run_plate_test

P = default_params()


@pytest.fixture(scope="module")
def rslip():
    return run_plate_test(P, "rslip")


def test_rslip_leg_reproduces_the_model_curve(rslip):
    # the MuJoCo leg is the model's mechanism: within 5 % wherever the model's contact stays
    # on the physical rim (21 of 30 points); the rest roll off the toe in the model
    assert rslip.on_rim.sum() >= 20
    assert rslip.max_error_on_rim <= RSLIP_TOLERANCE
    assert rslip.force.shape == (6, 5)
    # forces grow with deflection at every contact point
    assert np.all(np.diff(rslip.force[rslip.on_rim.all(axis=1)], axis=1) > 0)


def test_rslip_leg_is_stiffer_near_the_pivot_line(rslip):
    # the model's plate force line passes close to the pivot for contacts ~35 deg from the toe
    assert rslip.force[3, 0] > 3 * rslip.force[0, 0]


def test_flexible_fit_data_matches_geometry_and_stated_error():
    cfg = ModelConfig()
    fit = read_flexure_fit()
    assert fit.geometry_key == geometry_key(P, cfg)
    assert len(fit.stiffness_ratios) == cfg.flex_segments - 1
    test = run_plate_test(P, "flexible")
    # stated tolerance (docs/robot.md): a chain of hinges on the physical rim cannot have the
    # model's virtual pivot ahead of the hip; the fit reaches ~38 % rms on the rim points
    assert test.rms_error_on_rim <= FLEXIBLE_RMS_BOUND
    assert test.rms_error_on_rim == pytest.approx(fit.rms_relative_error, abs=0.02)
    # it is far better than an unfitted uniform chain at the spring's own stiffness
    uniform = run_plate_test(P, "flexible", [P.leg.spring_stiffness] * 5)
    assert uniform.rms_error_on_rim > 2 * test.rms_error_on_rim


def test_a_written_flexure_fit_reads_back(tmp_path):
    fit = FlexureFit(geometry_key(P, ModelConfig()), (3.0, 4.5, 5.25, 6.0, 2.5), 0.3, 0.6)
    path = tmp_path / "flexure.toml"
    write_flexure_fit(path, fit)
    assert read_flexure_fit(path) == fit
