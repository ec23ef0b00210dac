"""The simulated robot's stride map (eq. 20) from its data file."""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.planning.stride_map_file import read_stride_map, read_stride_map_record
from hexleap.planning.stride_regulator import StrideMap
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import run_trial
from hexleap.sim.stride_map import (StrideMeasurement, fitted_angles, measured_stride_map,
                                    write_data)


def test_measured_map_is_a_planner_stride_map_over_the_valid_range():
    sm = measured_stride_map()
    assert isinstance(sm, StrideMap)
    assert sm.valid_range == (0.11, 0.17)
    lo, hi = sm.angle_range_deg
    assert 0 < lo < hi < 180
    assert sm.stride(sm.angle_deg(0.125)) == pytest.approx(0.125)


def test_fit_uses_the_monotone_branch_in_the_valid_range_only():
    angles = [30, 40, 50, 60, 70, 80, 90, 100, 110]
    strides = [0.08, 0.095, 0.105, 0.13, 0.146, 0.165, 0.17, 0.20, 0.12]  # 110: gait breaks
    ups = [0.99] * 8 + [0.96]
    used = fitted_angles(angles, strides, ups)
    assert used.tolist() == [False, False, True, True, True, True, True, False, False]
    strides[6] = 0.12  # a stride that drops ends the branch (90 deg starts a new, shorter one)
    used = fitted_angles(angles, strides, ups)
    assert used.tolist() == [False, False, True, True, True, True, False, False, False]
    ups[3] = 0.5  # so does a run that tipped over; the longest remaining run is kept
    assert fitted_angles(angles, strides, ups).tolist() == [False] * 4 + [True] * 2 + [False] * 3


def test_data_was_measured_with_the_current_running_gait():
    rec = read_stride_map_record()
    g = ExperimentConfig().gait
    assert rec["measured_with"] == {"leg_variant": "flexible", "period": g.period,
                                    "slow_duration": g.slow_duration,
                                    "offset_deg": g.offset_deg, "kp": g.kp, "kd": g.kd}
    fit = rec["fit"]
    assert fit["r_squared"] > 0.95 and fit["slope_m_per_deg"] > 0
    # the fit is the affine fit of the measured points it says it used
    m = rec["measurement"]
    used = np.array(m["used"])
    slope, offset = np.polyfit(np.array(m["angles_deg"])[used], np.array(m["strides_m"])[used], 1)
    assert slope == pytest.approx(fit["slope_m_per_deg"], rel=1e-3)
    assert offset == pytest.approx(fit["offset_m"], rel=1e-3)


def test_a_written_measurement_reads_back_as_the_same_map(tmp_path):
    angles = np.array([40.0, 50.0, 60.0])
    meas = StrideMeasurement(angles, np.array([0.12, 0.14, 0.16]), np.array([0.7, 0.8, 0.9]),
                             np.array([0.99] * 3), 0.002, 0.04, 1.0, np.array([True] * 3))
    path = tmp_path / "map.toml"
    write_data(path, meas, ExperimentConfig())
    assert read_stride_map(path) == StrideMap(0.002, 0.04, (0.11, 0.17))


def test_a_fresh_run_agrees_with_the_measured_map():
    sm = measured_stride_map()
    angle = sm.angle_deg(0.14)
    r = run_trial(ExperimentConfig().with_changes(gait={"slow_angle_deg": angle}), 6.0)
    assert r.stride_length == pytest.approx(0.14, abs=0.01)
