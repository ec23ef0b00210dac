"""The simulated robot's stride map (eq. 20) from the cached measurement."""

from __future__ import annotations

import pytest

from hexleap.planning.stride_regulator import StrideMap
from hexleap.sim import stride_map_data as data
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import run_trial
from hexleap.sim.stride_map import fitted_angles, measured_stride_map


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


def test_cache_was_measured_with_the_current_running_gait():
    g = ExperimentConfig().gait
    assert data.GAIT == {"period": g.period, "slow_duration": g.slow_duration,
                         "offset_deg": g.offset_deg, "kp": g.kp, "kd": g.kd}
    assert data.R_SQUARED > 0.95 and data.SLOPE_M_PER_DEG > 0


def test_a_fresh_run_agrees_with_the_cached_map():
    sm = measured_stride_map()
    angle = sm.angle_deg(0.14)
    r = run_trial(ExperimentConfig().with_changes(gait={"slow_angle_deg": angle}), 6.0)
    assert r.stride_length == pytest.approx(0.14, abs=0.01)
