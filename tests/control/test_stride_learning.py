"""The stride-map learner on a scripted floor (no physics): strides from a known map k', b'
other than the prior, measured as the rangefinder measures them (the drop between two
window estimates of the distance, each with the Sharp part's noise averaged over a window's
readings). With no data the map is the prior, exactly; a few strides move it by their
weight against the prior's; many consistent ones bring it to (k', b')."""

import math

import numpy as np
import pytest

from hexleap.control.stride_learning import GATE_M, StrideMapLearner, StrideScaleLearner
from hexleap.errors import HexleapError
from hexleap.planning.stride_regulator import StrideMap
from hexleap.robot.mounts import MOUNT_SETBACK_M
from hexleap.sensors.rangefinder import NOISE_AT_1M_M

PRIOR = StrideMap(0.00123912, 0.0256014, (0.080, 0.113))
"""The shipped hurdle map (friction 1.0)."""
TRUE_K, TRUE_B = 0.00113727, 0.0268883
"""The same robot's map fitted on a floor of friction 0.7 (`hexleap sim running-state
--stride-map` with experiments/params/friction_0.7.toml, 45-70 deg: it measured 0.093 m at
60 deg, the prior says 0.100)."""
READINGS_PER_WINDOW = 5
"""Accepted readings in a two-stride window (the beam sees the hurdle in part of each
period, a new reading every 21 ms)."""


def _window_noise(front: float) -> float:
    """Std of one window's distance estimate [m]: the Sharp part's 5 mm (d / 1 m)^2 per
    reading (d: the sensor's distance, 0.2 m behind the front), averaged over a window."""
    d = front + MOUNT_SETBACK_M
    return NOISE_AT_1M_M * d * d / math.sqrt(READINGS_PER_WINDOW)


def _scripted_floor(learner, n_strides, rng, start=2.4, end=1.1, angles=(45.0, 70.0)):
    """Approaches from ``start`` to ``end`` (repeated until ``n_strides`` are run), two
    strides a window at a random slow-swing angle each, the true strides from (k', b'); the
    learner gets each drop between successive noisy window estimates."""
    run = 0
    while run < n_strides:
        front = start
        last = front + rng.normal(0.0, _window_noise(front))
        while front > end and run < n_strides:
            window = list(rng.uniform(*angles, size=2))
            front -= sum(TRUE_K * a + TRUE_B for a in window)
            est = front + rng.normal(0.0, _window_noise(front))
            learner.observe(window, last - est)
            last = est
            run += 2


def test_with_no_data_the_map_is_the_prior():
    learner = StrideMapLearner(PRIOR, 4.0)
    assert learner.map == PRIOR and learner.strides == 0
    assert learner.predict([60.0]) == pytest.approx(PRIOR.stride(60.0), abs=1e-15)


def test_a_few_strides_move_the_map_by_their_weight_against_the_priors():
    """The prior counts as ``prior_strides`` strides, half at each end of its angles: one
    noise-free observation of n strides at the upper end moves the stride there to
    (w/2 prior + n observed) / (w/2 + n), and leaves the lower end's stride as it was."""
    w, n = 8.0, 2
    learner = StrideMapLearner(PRIOR, w)
    a_lo, a_hi = PRIOR.angle_range_deg
    observed = PRIOR.stride(a_hi) - 0.006
    assert learner.observe([a_hi] * n, n * observed)
    expect = (w / 2 * PRIOR.stride(a_hi) + n * observed) / (w / 2 + n)
    assert learner.predict([a_hi]) == pytest.approx(expect, abs=1e-12)
    assert learner.predict([a_lo]) == pytest.approx(PRIOR.stride(a_lo), abs=1e-12)
    assert abs(learner.predict([60.0]) - PRIOR.stride(60.0)) < 0.006 * n / (w / 2 + n)


@pytest.mark.parametrize("seed", range(5))
def test_consistent_strides_converge_to_the_floors_map(seed):
    """1000 strides (about 40 approaches from 2.4 to 1.1 m) at angles over the map's range:
    k within 10 % of k', b within 6 mm of b' (the two trade off along the angles run), every
    stride over 45-70 deg within 1.5 mm and over the regulated 50-65 deg within 1 mm (the
    prior is 3-6 mm off). Slow, as drops are: successive drops share a window estimate, so
    over strides at one angle they telescope to the first and last estimates (over 30 seeds
    at 400 strides the worst stride over 50-65 deg is 2.2 mm off, at 1000 1.4 mm). A far
    window's noise (15 mm at 2.4 m) puts a few drops outside the gate."""
    learner = StrideMapLearner(PRIOR, 4.0)
    _scripted_floor(learner, 1000, np.random.default_rng(seed))
    assert learner.strides >= 980
    m = learner.map
    assert m.slope_m_per_deg == pytest.approx(TRUE_K, rel=0.10)
    assert m.offset_m == pytest.approx(TRUE_B, abs=0.006)
    for a in np.linspace(45.0, 70.0, 6):
        assert abs(learner.predict([a]) - (TRUE_K * a + TRUE_B)) < 0.0015, a
    for a in np.linspace(50.0, 65.0, 4):
        assert abs(learner.predict([a]) - (TRUE_K * a + TRUE_B)) < 0.001, a
    assert m.angle_range_deg == pytest.approx(PRIOR.angle_range_deg)


def test_strides_at_one_angle_pin_the_stride_there():
    """The approach runs at 53-60 deg: the stride there converges, the slope stays near the
    prior's (the data say nothing about it)."""
    learner = StrideMapLearner(PRIOR, 4.0)
    _scripted_floor(learner, 40, np.random.default_rng(7), angles=(59.9, 60.0))
    assert learner.predict([60.0]) == pytest.approx(TRUE_K * 60.0 + TRUE_B, abs=0.0015)
    assert learner.slope == pytest.approx(PRIOR.slope_m_per_deg, rel=0.1)


def test_an_observation_outside_the_gate_is_left_out():
    learner = StrideMapLearner(PRIOR, 4.0)
    assert not learner.observe([60.0, 60.0], 2 * PRIOR.stride(60.0) + GATE_M + 0.01)
    assert learner.map == PRIOR and learner.rejected == 1 and learner.accepted == 0


@pytest.mark.parametrize("args, says", [
    ((PRIOR, 0.0), "stride_map_prior_strides = 0.0"),
    ((PRIOR, -2.0), "stride_map_prior_strides = -2.0"),
    ((PRIOR, math.nan), "stride_map_prior_strides = nan"),
    ((PRIOR, "4"), "stride_map_prior_strides = '4'"),
    ((PRIOR, True), "stride_map_prior_strides = True"),
    ((PRIOR, 4.0, 0.0), "gate_m = 0.0"),
    (((0.001, 0.02), 4.0), "prior must be a StrideMap"),
])
def test_bad_learner_settings_are_one_line_errors_naming_the_value(args, says):
    with pytest.raises(HexleapError) as err:
        StrideMapLearner(*args)
    assert "\n" not in str(err.value) and says in str(err.value), str(err.value)


@pytest.mark.parametrize("angles, length, says", [
    ([], 0.1, "0 strides"), ([60.0] * 51, 5.0, "51 strides"), ([60.0, "x"], 0.2, "'x'"),
    ([60.0, math.inf], 0.2, "inf"), (60.0, 0.1, "60.0"), ([60.0], 0.0, "length_m = 0.0"),
    ([60.0], -0.1, "length_m = -0.1"), ([60.0], None, "length_m = None"), ([60.0], "0.1", "length_m = '0.1'"),
    ("60", 0.1, "'60'"),
])
def test_bad_observations_are_one_line_errors_naming_the_value(angles, length, says):
    with pytest.raises(HexleapError) as err:
        StrideMapLearner(PRIOR, 4.0).observe(angles, length)
    assert "\n" not in str(err.value) and says in str(err.value), str(err.value)


# -- one factor for every stride of the floor ---------------------------------------------------

FLOOR_SCALE = 0.94
"""The MuJoCo robot's strides on friction 0.7 over the shipped map's (0.0955 against 0.1017 m
at 60 deg over plain running; docs/leap.md)."""


def _scaled_floor(learner, n_strides, rng, scale=FLOOR_SCALE, start=2.4, end=1.1):
    """As :func:`_scripted_floor`, the true strides the prior's times ``scale``."""
    run = 0
    while run < n_strides:
        front = start
        last = front + rng.normal(0.0, _window_noise(front))
        while front > end and run < n_strides:
            window = list(rng.uniform(53.0, 66.0, size=2))
            front -= scale * sum(PRIOR.slope_m_per_deg * a + PRIOR.offset_m for a in window)
            est = front + rng.normal(0.0, _window_noise(front))
            learner.observe(window, last - est)
            last = est
            run += 2


def test_with_no_data_the_scale_is_one_and_the_map_the_prior():
    learner = StrideScaleLearner(PRIOR, 4.0, 60.0)
    assert learner.scale == 1.0 and learner.map is PRIOR and learner.strides == 0


def test_the_scale_is_the_prior_weighted_ratio_of_run_to_predicted():
    """One exact observation of n strides moves the scale to (W + measured) / (W +
    predicted), W the prior's strides at the nominal stride; the map keeps its angles."""
    learner = StrideScaleLearner(PRIOR, 4.0, 60.0)
    angles = [55.0, 58.0]
    predicted = sum(PRIOR.stride(a) for a in angles)
    assert learner.observe(angles, 0.9 * predicted)
    w = 4.0 * PRIOR.stride(60.0)
    assert learner.scale == pytest.approx((w + 0.9 * predicted) / (w + predicted), rel=1e-12)
    smap = learner.map
    assert smap.angle_range_deg == pytest.approx(PRIOR.angle_range_deg, rel=1e-12)
    assert smap.stride(60.0) == pytest.approx(learner.scale * PRIOR.stride(60.0), rel=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_the_scale_learned_on_a_scripted_floor_converges_to_it(seed):
    """Strides 6 % short, read through the Sharp part's noise: one approach's re-plans (8
    strides from 1.7 to 0.9 m) bring the scale within 2 % of what the prior's weight leaves
    of the floor's ((W + 0.94 P) / (W + P), P the strides' predicted length), clear of 1;
    200 strides bring it within 0.5 % of the floor's, and the scaled map predicts the floor's
    stride at every valid angle to the same share."""
    rng = np.random.default_rng(seed)
    few = StrideScaleLearner(PRIOR, 4.0, 60.0)
    _scaled_floor(few, 8, rng, start=1.7, end=0.9)
    w = 4.0 * PRIOR.stride(60.0)
    expected = (w + FLOOR_SCALE * few.predicted_m) / (w + few.predicted_m)
    assert few.strides == 8 and abs(few.scale - expected) < 0.02 and few.scale < 0.985
    many = StrideScaleLearner(PRIOR, 4.0, 60.0)
    _scaled_floor(many, 200, rng)
    assert abs(many.scale - FLOOR_SCALE) < 0.005, many.scale
    for a in np.linspace(*PRIOR.angle_range_deg, 5):
        assert many.map.stride(float(a)) == pytest.approx(
            FLOOR_SCALE * PRIOR.stride(float(a)), rel=0.006)


def test_a_scale_observation_outside_the_gate_is_left_out():
    learner = StrideScaleLearner(PRIOR, 4.0, 60.0)
    assert not learner.observe([60.0, 60.0], 2 * PRIOR.stride(60.0) + GATE_M + 0.01)
    assert learner.scale == 1.0 and learner.rejected == 1 and learner.accepted == 0


@pytest.mark.parametrize("args, says", [
    ((PRIOR, 0.0, 60.0), "stride_map_prior_strides = 0.0"),
    ((PRIOR, "4", 60.0), "stride_map_prior_strides = '4'"),
    ((PRIOR, 4.0, 90.0), "slow-swing angle 90.0 deg"),
    (((0.001, 0.02), 4.0, 60.0), "prior must be a StrideMap"),
])
def test_bad_scale_learner_settings_are_one_line_errors_naming_the_value(args, says):
    with pytest.raises(HexleapError) as err:
        StrideScaleLearner(*args)
    assert "\n" not in str(err.value) and says in str(err.value), str(err.value)
