"""IMU noise model: the datasheet's std, a constant bias, saturation. (At rest on the robot:
tests/lab/test_standing_instruments.py.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.sensors.imu import G, Imu, ImuSpec


def test_noise_has_the_datasheet_std_and_the_mean_is_the_bias():
    spec = ImuSpec()
    imu = Imu(spec, np.random.default_rng(0))
    n = 5000
    r = np.array([imu.measure(np.zeros(3), np.array([0, 0, G])) for _ in range(n)])
    gyro, acc = r[:, 0], r[:, 1]
    # MPU-6000: 0.005 deg/s/rtHz and 400 ug/rtHz over 250 Hz
    assert spec.gyro_sigma == pytest.approx(math.radians(0.005) * math.sqrt(250))
    np.testing.assert_allclose(gyro.std(axis=0), spec.gyro_sigma, rtol=0.05)
    np.testing.assert_allclose(acc.std(axis=0), spec.accel_sigma, rtol=0.05)
    np.testing.assert_allclose(gyro.mean(axis=0), imu.gyro_bias,
                               atol=4 * spec.gyro_sigma / math.sqrt(n))
    np.testing.assert_allclose(acc.mean(axis=0), [0, 0, G] + imu.accel_bias,
                               atol=4 * spec.accel_sigma / math.sqrt(n))


def test_readings_saturate_at_full_scale():
    imu = Imu(ImuSpec(gyro_noise_density=0, accel_noise_density=0, gyro_bias_sigma=0,
                      accel_bias_sigma=0), np.random.default_rng(0))
    g, a = imu.measure(np.array([100.0, 0, 0]), np.array([0, 0, -30 * G]))
    assert g[0] == pytest.approx(math.radians(2000)) and a[2] == pytest.approx(-16 * G)


@pytest.mark.parametrize("kwargs", [{"rate": 0}, {"gyro_noise_density": -1}, {"accel_range": 0}])
def test_bad_imu_spec_is_one_clear_error(kwargs):
    with pytest.raises(HexleapError, match=r"\[instruments.imu\] \w+ = "):
        ImuSpec(**kwargs)
