"""A standing robot in the lab: the force plate weighs it, obeys impulse = change of momentum,
puts the centre of pressure under the COM; the IMU reads +g up and its gyro the bias; the
markers rebuild the pose within their noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.sensors.imu import ImuSpec


def _gravity():
    return 9.81  # the scene's gravity (MuJoCo default), checked below


def test_standing_robot_weighs_its_mass_times_g(standing, scene):
    a = standing.arrays
    t, f = a["plate_time_s"], a["plate_force"]
    p = default_params()
    model = scene
    assert -model.opt.gravity[2] == pytest.approx(_gravity())
    assert model.body_mass.sum() == pytest.approx(p.body.mass)  # 6.2 kg
    settled = t > 1.5
    fz = f[settled, 2].mean()
    # 0.5 %: the residual bounce of the flexible legs after 1.5 s, measured over 0.5 s
    assert fz == pytest.approx(p.body.mass * _gravity(), rel=0.005)
    # no net horizontal push on a robot at rest
    assert np.abs(f[settled, :2].mean(axis=0)).max() < 0.01 * fz


def test_plate_impulse_equals_the_robots_change_of_vertical_momentum(standing):
    """Over the last second: sum (F_z - m g) dt = m (v_z(t_b) - v_z(t_a)). The plate samples
    every physics step, the force that the next step integrates, so the sum over samples at
    t_a <= t < t_b is the integrator's own impulse; v_z is the whole robot's COM velocity."""
    a = standing.arrays
    t, fz = a["plate_time_s"], a["plate_force"][:, 2]
    ts, vz = a["sim_time_s"], a["sim_vz"]
    m = default_params().body.mass
    ia, ib = np.searchsorted(ts, 1.0), len(ts) - 1
    ta, tb = ts[ia], ts[ib]
    w = (t >= ta - 1e-9) & (t < tb - 1e-9)
    dt = t[1] - t[0]
    impulse = np.sum(fz[w] - m * _gravity()) * dt
    dp = m * (vz[ib] - vz[ia])
    # against a weight impulse of 61 N s over the window: 1e-3 N s is 2e-5 of it
    assert impulse == pytest.approx(dp, abs=1e-3)


def test_centre_of_pressure_is_under_the_com_at_rest(standing):
    a = standing.arrays
    cop = a["plate_cop"][a["plate_time_s"] > 1.5].mean(axis=0)
    assert np.linalg.norm(cop - a["sim_com"][-1, :2]) < 0.003


def test_plate_keeps_its_own_clock(standing):
    t = standing.arrays["plate_time_s"]  # the fixture's plate runs at 4 kHz (the physics rate)
    assert len(t) == 8000
    np.testing.assert_allclose(np.diff(t), 2.5e-4, atol=1e-9)


def test_standing_robot_imu_reads_g_up_and_the_gyro_its_bias(standing):
    a = standing.arrays
    spec = ImuSpec()
    late = a["imu_time_s"] > 1.5
    acc, gyro = a["imu_accel"][late].mean(axis=0), a["imu_gyro"][late].mean(axis=0)
    # the IMU frame is the chassis' frame: at rest, +g along its z, within bias + noise + tilt
    tilt = np.abs(a["sim_pitch"][-1])
    assert acc[2] == pytest.approx(9.81, abs=4 * spec.accel_bias_sigma + 0.01)
    assert np.abs(acc[:2]).max() < 4 * spec.accel_bias_sigma + 9.81 * (tilt + 0.01)
    assert np.abs(gyro).max() < 4 * spec.gyro_bias_sigma + 2e-3
    assert len(a["imu_time_s"]) == 1000  # 500 Hz

def test_markers_rebuild_the_pitch_within_their_noise(standing):
    """Default +-1 cm markers: the rebuilt pitch's error is the noise propagated through the
    marker layout (0.86 deg, 1 sigma; tests/sensors/test_markers.py); here every frame of a
    standing trial is within 4 sigma and the RMS within 25 % of it (500 frames)."""
    a = standing.arrays
    i = np.searchsorted(a["sim_time_s"], a["markers_time_s"])
    err = a["markers_pitch"] - a["sim_pitch"][i]
    sigma = math.radians(0.86)
    assert np.abs(err).max() < 4 * sigma
    assert np.sqrt(np.mean(err ** 2)) == pytest.approx(sigma, rel=0.25)
