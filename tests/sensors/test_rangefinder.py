"""The virtual Sharp GP2Y0A710: valid range, fold-back, noise growth, update period, and the
hit-height test that keeps floor and folded readings out of the regulation."""

import math

import numpy as np
import pytest

from hexleap.robot.mounts import RangerMount
from hexleap.sensors.rangefinder import (MAX_RANGE_M, MIN_HIT_HEIGHT_M, MIN_RANGE_M,
                                         ObstacleRanger, SharpGP2Y0A710)


def test_valid_range_passes_distance_and_out_of_range_gives_nothing():
    assert SharpGP2Y0A710.ideal(2.0) == 2.0
    assert SharpGP2Y0A710.ideal(MAX_RANGE_M + 0.1) is None
    assert SharpGP2Y0A710.ideal(-1.0) is None  # MuJoCo: no surface hit


def test_fold_back_below_minimum_reads_farther_than_true():
    for d in (0.3, 0.6, 0.9):
        r = SharpGP2Y0A710.ideal(d)
        assert r is None or (r > MIN_RANGE_M and r > d)
    # the closer the object, the farther the folded reading (it recedes as the robot nears)
    assert SharpGP2Y0A710.ideal(0.6) > SharpGP2Y0A710.ideal(0.9)


def test_noise_grows_with_distance_and_is_seeded():
    def spread(d):
        s = SharpGP2Y0A710(seed=1, period=0.0)
        return np.std([s.update(0.002 * i, d) for i in range(400)])
    assert spread(4.0) > 5 * spread(1.5)
    a = SharpGP2Y0A710(seed=3, period=0.0)
    b = SharpGP2Y0A710(seed=3, period=0.0)
    assert [a.update(i * 0.01, 2.0) for i in range(5)] == [b.update(i * 0.01, 2.0) for i in range(5)]


def test_update_period_holds_the_reading():
    s = SharpGP2Y0A710(seed=0, noise_at_1m=0.0)
    fresh = [s.update(0.002 * i, 2.0 - 0.01 * i) is not None and s.fresh for i in range(50)]
    # a new reading every 21 ms: 5 in 100 ms of 2 ms ticks
    assert sum(fresh) == math.ceil(50 * 0.002 / s.period)


def test_floor_and_folded_floor_readings_are_rejected():
    mount = RangerMount()
    h = 0.165
    r = ObstacleRanger(mount, h)
    for pitch_deg in (2.0, 4.0, 6.0):
        p = math.radians(pitch_deg)
        floor = h / math.sin(p + r.tilt)
        reading = SharpGP2Y0A710.ideal(floor)
        if reading is not None:
            assert r.front_distance(reading, p) is None  # the floor is not an obstacle
    # an obstacle face hit halfway up a 0.095 m hurdle is accepted, at the right distance
    p = math.radians(0.0)
    d = (h - 0.05) / math.sin(p + r.tilt)
    assert MIN_RANGE_M <= d <= MAX_RANGE_M
    front = r.front_distance(d, p)
    assert front == pytest.approx(d * math.cos(p + r.tilt) - mount.setback)
    assert r.hit_height(d, p) >= MIN_HIT_HEIGHT_M
