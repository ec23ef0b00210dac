"""Marker logger: the rigid fit is exact without noise, and its errors are the noise propagated
through the marker geometry (the linearised least-squares covariance), not more."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexleap.errors import HexleapError
from hexleap.sensors.markers import (NOISE_SIGMA_M, MarkerLogger, MarkerSpec, fit_poses,
                                     pitch_of)

# the robot's layout (chassis frame): front centre, two rear corners 3 cm inside the shell
LAYOUT = np.array([[0.205, 0.0, 0.033], [-0.205, 0.155, 0.033], [-0.205, -0.155, 0.033]])
COM = np.array([0.039, 0.0, 0.001])


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _poses(n, rng, tilt_deg=15.0):
    rot = Rotation.from_euler("xyz", rng.uniform(-tilt_deg, tilt_deg, (n, 3)), degrees=True)
    trans = rng.uniform([-1, -0.2, 0.1], [1, 0.2, 0.3], (n, 3))
    return rot.as_matrix(), trans


def _observe(rot, trans):
    return np.einsum("nij,kj->nki", rot, LAYOUT) + trans[:, None, :]


def test_zero_noise_gives_the_exact_pose():
    rot, trans = _poses(200, np.random.default_rng(1))
    fit = fit_poses(LAYOUT, _observe(rot, trans))
    np.testing.assert_allclose(fit.rotation, rot, atol=1e-12)
    np.testing.assert_allclose(fit.point(COM), rot @ COM + trans, atol=1e-12)
    np.testing.assert_allclose(fit.pitch, pitch_of(rot), atol=1e-12)


def test_pitch_sign_is_head_down_positive():
    r = Rotation.from_euler("y", 10, degrees=True).as_matrix()  # +y: front (+x) goes down
    assert (r @ [1, 0, 0])[2] < 0
    assert pitch_of(r) == pytest.approx(np.radians(10))


def test_noisy_fit_errors_match_the_noise_propagated_through_the_marker_geometry():
    """Least squares: centroid error sigma/sqrt(3) per axis, rotation error covariance
    sigma^2 (sum skew(c_i)^T skew(c_i))^-1; every std within 8 % (4000 frames: the sampling
    error of a std is 1/sqrt(2 n) = 1.1 %; 8 % leaves room for the linearisation)."""
    rng = np.random.default_rng(2)
    n, sigma = 4000, NOISE_SIGMA_M
    rot, trans = np.repeat(np.eye(3)[None], n, 0), np.tile([0.3, 0.0, 0.2], (n, 1))
    meas = _observe(rot, trans) + rng.normal(0, sigma, (n, 3, 3))
    fit = fit_poses(LAYOUT, meas)
    c = LAYOUT - LAYOUT.mean(0)
    cov_rot = sigma ** 2 * np.linalg.inv(sum(_skew(ci).T @ _skew(ci) for ci in c))
    # COM error = centroid error + rotation error x (COM - centroid)
    lever = _skew(COM - LAYOUT.mean(0))
    cov_com = sigma ** 2 / 3 * np.eye(3) + lever @ cov_rot @ lever.T
    err = fit.point(COM) - (rot @ COM + trans)
    np.testing.assert_allclose(err.std(axis=0), np.sqrt(np.diag(cov_com)), rtol=0.08)
    assert np.abs(err.mean(axis=0)).max() < 4 * sigma / np.sqrt(n)  # unbiased
    pitch_err = fit.pitch - pitch_of(rot)
    assert pitch_err.std() == pytest.approx(np.sqrt(cov_rot[1, 1]), rel=0.08)
    # the stated bound: with the default +-1 cm markers, pitch is good to about 0.9 deg (1 sigma)
    assert np.degrees(pitch_err.std()) < 1.0
    # and the COM to better than the per-marker noise
    assert (err.std(axis=0) < sigma).all()


def test_one_lost_marker_is_bridged_by_the_previous_orientation_two_lost_are_nan():
    rng = np.random.default_rng(3)
    # a slow pitch-and-roll motion sampled at 250 Hz
    t = np.arange(100) / 250.0
    rot = Rotation.from_euler("xy", np.c_[3 * np.sin(4 * t), 10 * np.sin(6 * t)],
                              degrees=True).as_matrix()
    trans = np.c_[t, 0 * t, 0.2 + 0.02 * np.sin(6 * t)]
    meas = _observe(rot, trans)
    lost = rng.random(100) < 0.3
    lost[:2] = [True, False]  # a lost marker before any full frame: no orientation to bridge
    which = rng.integers(0, 3, 100)
    meas[lost, which[lost]] = np.nan
    meas[50, :2] = np.nan  # two lost in one frame
    fit = fit_poses(LAYOUT, meas)
    assert np.isnan(fit.translation[[0, 50]]).all()
    ok = ~np.isnan(fit.translation).any(axis=1)
    assert ok.sum() == 98
    # bridged frames: the rotation about the two markers' line is carried over from the last
    # frame (4 ms a frame at up to 60 deg/s, a few frames in a row: a fraction of a degree),
    # so the COM stays within 2 mm, well inside the 5 mm marker noise
    err = np.linalg.norm(fit.point(COM)[ok] - (rot @ COM + trans)[ok], axis=1)
    assert err.max() < 2e-3
    np.testing.assert_allclose(fit.pitch[ok], pitch_of(rot)[ok], atol=np.radians(0.3))


def test_logger_keeps_its_own_250_hz_schedule_and_seeded_noise():
    def run(seed):
        lg = MarkerLogger(MarkerSpec(dropout=0.1), LAYOUT, COM, LAYOUT[0], LAYOUT[1],
                          np.random.default_rng(seed))
        for i in range(500):  # 1 s of 500 Hz control steps
            t = (i + 1) / 500.0  # a control step ends at (i + 1) dt
            if lg.due(t):
                lg.sample(t, LAYOUT + [0, 0, 0.2])
        return lg.arrays()

    a, b = run(5), run(5)
    assert len(a["markers_time_s"]) == 250
    np.testing.assert_allclose(np.diff(a["markers_time_s"]), 1 / 250.0)
    np.testing.assert_array_equal(a["markers_pos"], b["markers_pos"])  # NaNs in the same places
    assert 0.05 < np.isnan(a["markers_pos"][:, :, 0]).mean() < 0.15
    assert a["markers_com"].shape == (250, 3) and a["markers_pitch"].shape == (250,)


@pytest.mark.parametrize("kwargs", [{"rate": 0}, {"noise": -1e-3}, {"dropout": 1.0}])
def test_bad_spec_is_one_clear_error(kwargs):
    with pytest.raises(HexleapError, match=r"\[instruments.markers\] \w+ = "):
        MarkerSpec(**kwargs)


def test_marker_velocities_are_exact_for_constant_acceleration_and_average_out_the_noise():
    from hexleap.sensors.markers import VELOCITY_WINDOW, smoothed_rate

    t = np.arange(250) / 250.0
    x = 0.3 + 1.1 * t - 4.9 * t ** 2  # ballistic
    h = VELOCITY_WINDOW // 2
    v = smoothed_rate(t, x)
    assert np.isnan(v[:h]).all() and np.isnan(v[-h:]).all()  # centred windows only
    np.testing.assert_allclose(v[h:-h], (1.1 - 9.8 * t)[h:-h], atol=1e-9)
    lost = x.copy()
    lost[100] = np.nan
    assert np.isnan(smoothed_rate(t, lost)[100 - h:101 + h]).all()
    # noise: a least-squares slope over the window, std sigma / (dt sqrt(sum k^2)) for the
    # linear part; the quadratic term makes it larger at the window's edges, so bound it by 2x
    rng = np.random.default_rng(0)
    sigma = 0.003
    v = smoothed_rate(t, 1.0 * t + rng.normal(0, sigma, t.shape))
    k2 = sum(k * k for k in range(-h, h + 1))
    linear = sigma * 250 / np.sqrt(k2)
    inner = v[h:-h]
    assert abs(inner.mean() - 1.0) < 4 * linear / np.sqrt(len(inner) / VELOCITY_WINDOW)
    assert linear * 0.8 < inner.std() < 2 * linear
    assert np.isnan(smoothed_rate(t[:5], x[:5])).all()


def test_docs_list_every_instrument_key_as_the_code_documents_it():
    from pathlib import Path

    from hexleap.config_tables import describe
    from hexleap.sensors import force_plate, imu, markers

    doc = (Path(__file__).resolve().parents[2] / "docs" / "lab.md").read_text()
    for mod, cls in ((markers, markers.MarkerSpec), (force_plate, force_plate.PlateSpec),
                     (imu, imu.ImuSpec)):
        assert describe(cls, mod.SECTION) in doc, f"docs/lab.md [{mod.SECTION}] table is stale"
