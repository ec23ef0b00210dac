"""The simulated robot's stride map (eq. 20) from the cached measurement."""

from __future__ import annotations

import pytest

from hexleap.planning.stride_regulator import StrideMap
from hexleap.sim import stride_map_data as data
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import run_trial
from hexleap.sim.stride_map import measured_stride_map


def test_measured_map_is_a_planner_stride_map_over_the_valid_range():
    sm = measured_stride_map()
    assert isinstance(sm, StrideMap)
    assert sm.valid_range == (0.11, 0.17)
    lo, hi = sm.angle_range_deg
    assert 0 < lo < hi < 180
    assert sm.stride(sm.angle_deg(0.125)) == pytest.approx(0.125)


def test_cache_was_measured_with_the_current_running_gait():
    g = ExperimentConfig().gait
    assert data.GAIT == {"period": g.period, "slow_duration": g.slow_duration,
                         "offset_deg": g.offset_deg}
    assert data.R_SQUARED > 0.95 and data.SLOPE_M_PER_DEG > 0


def test_a_fresh_run_agrees_with_the_cached_map():
    sm = measured_stride_map()
    angle = sm.angle_deg(0.14)
    r = run_trial(ExperimentConfig().with_changes(gait={"slow_angle_deg": angle}), 6.0)
    assert r.stride_length == pytest.approx(0.14, abs=0.01)
