"""R-SLIP leg: kinematics, statics against virtual work, static compression."""

import math

import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.model.leg import (LegGeometry, frictionless_plate_force, ground_force,
                               hip_jacobian, hip_position, natural_leg_angle, solve_leg)
from hexleap.model.reference import hip_force_virtual_work
from hexleap.params import G, default_params

# the pre-refit hip offset: a leg whose reach covers every height below (0.02 .. 0.125 m)
P = default_params().with_overrides({"leg": {"hip_offset": 0.003170565649831395}})
GEOM = LegGeometry.from_params(P)
GA = GEOM.as_array()


def test_natural_leg_reaches_the_requested_hip_height_with_the_hip_above_the_arc():
    for h in (0.07, 0.09, 0.11, 0.125):
        beta = natural_leg_angle(GEOM, h)
        assert beta <= 0  # the leg reaches forward at touch-down
        hx, hz = hip_position(GA, beta, beta, 0.0, 0.0)
        assert hz == pytest.approx(h, abs=1e-12)


def test_hip_out_of_reach_is_a_clear_error():
    with pytest.raises(HexleapError, match="out of the leg's reach"):
        natural_leg_angle(GEOM, 2 * P.leg.radius + 0.01)


def test_toe_and_rolling_kinematics_meet_at_the_toe():
    """At gamma = 0 the rolling contact is the toe: both contact models put the hip at the
    same place."""
    for b in (-0.3, 0.0, 0.2):
        assert hip_position(GA, b, 0.0, 0.04, 0.0) == pytest.approx(
            hip_position(GA, b, 0.0, 0.04, 1.0), abs=1e-14)
        # and the same velocities: rolling without slip keeps the instantaneous contact point
        # at rest, exactly as pinning the toe does, so the switch is smooth
        roll, toe = hip_jacobian(GA, b, 0.0, 0.0), hip_jacobian(GA, b, 0.0, 1.0)
        assert roll == pytest.approx(toe, abs=1e-14)
    # away from the toe the two contact models differ
    assert hip_jacobian(GA, -0.3, -0.5, 0.0) != pytest.approx(hip_jacobian(GA, -0.3, -0.5, 1.0))


def test_inverse_kinematics_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        b, g = rng.uniform(-1.2, 0.0), rng.uniform(-1.2, 0.0)
        hx, hz = hip_position(GA, b, g, 0.03, 0.0)
        bb, gg, ok = solve_leg(GA, hx, hz, 0.03, b + 0.05, g - 0.05, 0.0)
        assert ok and bb == pytest.approx(b, abs=1e-10) and gg == pytest.approx(g, abs=1e-10)


def test_rigid_rolling_keeps_the_contact_point_at_rest():
    """Turning a leg at rest (beta = gamma together) about its contact point: the hip moves
    as a point of a wheel rolling without slip, v = omega x (hip - contact)."""
    from hexleap.model.leg import rotate
    b, eps = -0.6, 1e-7
    h0 = np.array(hip_position(GA, b, b, 0.0, 0.0))
    h1 = np.array(hip_position(GA, b + eps, b + eps, 0.0, 0.0))
    centre = h0 + np.array(rotate(b, 0.0, -GEOM.hip_to_centre))
    contact = np.array([centre[0], 0.0])
    px, pz = h0 - contact
    v_expected = np.array([pz, -px])  # omega about +y: (x, z) -> (z, -x)
    assert (h1 - h0) / eps == pytest.approx(v_expected, rel=1e-5)


@pytest.mark.parametrize("beta_deg", [-70, -50, -30, -10, -2, 8])
@pytest.mark.parametrize("delta_deg", [0.0, 5.0, -12.0])
@pytest.mark.parametrize("tau", [0.0, 2.5, -1.0])
@pytest.mark.parametrize("toe", [0.0, 1.0])
def test_statics_equal_jacobian_transpose_virtual_work(beta_deg, delta_deg, tau, toe):
    """Rolling and standing on the toe alike."""
    b = math.radians(beta_deg)
    g = b + math.radians(delta_deg)
    k = P.leg.spring_stiffness
    f, n = ground_force(GA, b, g, tau, k, toe)
    fv, nv = hip_force_virtual_work(GA, b, g, tau, k, toe)
    assert (f, n) == pytest.approx((fv, nv), rel=1e-9, abs=1e-9)
    # and the virtual work itself: J^T F = [tau + k delta, -k delta]
    j11, j12, j21, j22 = hip_jacobian(GA, b, g, toe)
    d = g - b
    assert j11 * f + j21 * n == pytest.approx(tau + k * d, abs=1e-9)
    assert j12 * f + j22 * n == pytest.approx(-k * d, abs=1e-9)


def test_drive_torque_presses_a_leg_at_rest_into_the_ground():
    """The reason the spring pivot sits ahead of the hip: with the spring at rest, a
    running-direction motor torque must push on the ground (N > 0), at every reachable
    touch-down angle, never pull."""
    for h in np.linspace(0.02, 2 * P.leg.radius - P.leg.hip_offset, 15):
        b = natural_leg_angle(GEOM, h)
        f, n = ground_force(GA, b, b, 1.0, P.leg.spring_stiffness, 0.0)
        assert n > 0


@pytest.mark.parametrize("k,sag_lo,sag_hi", [(2.0, 0.028, 0.036), (30.0, 0.0008, 0.0012)])
def test_static_sag_at_the_calibration_bounds(k, sag_lo, sag_hi):
    """The stiffness bounds of experiments/calibration.toml are justified by the static sag of
    a vertical leg under m g / 3 (Fig. 9 protocol, contact at the toe): 2 N m/rad sags about
    3 cm, 30 N m/rad about 1 mm."""
    w = P.body.mass * G / 3
    assert frictionless_plate_force(GEOM, k, 0.0, sag_lo) < w
    assert frictionless_plate_force(GEOM, k, 0.0, sag_hi) > w


def test_plate_force_is_linear_in_stiffness_and_grows_with_deflection():
    f1 = [frictionless_plate_force(GEOM, 1.0, 20.0, d) for d in (0.002, 0.004, 0.006)]
    f2 = [frictionless_plate_force(GEOM, 2.0, 20.0, d) for d in (0.002, 0.004, 0.006)]
    assert np.all(np.diff(f1) > 0)
    assert f2 == pytest.approx([2 * f for f in f1], rel=1e-9)
    # vanishing deflections: the leg is a linear spring (force proportional to deflection)
    tiny = [frictionless_plate_force(GEOM, 1.0, 20.0, d) for d in (1e-6, 2e-6)]
    assert tiny[1] / tiny[0] == pytest.approx(2.0, rel=1e-3)


def test_plate_force_closed_form_at_the_toe():
    """Small deflection at the toe: the arc turns about the pivot by d/|x_SC|, so the plate
    force is K d / x_SC^2 with x_SC the horizontal lever from the pivot to the toe."""
    x_sc = GEOM.spring_point[0]  # the toe is straight below the hip
    d = 1e-5
    f = frictionless_plate_force(GEOM, P.leg.spring_stiffness, 0.0, d)
    assert f == pytest.approx(P.leg.spring_stiffness * d / x_sc ** 2, rel=1e-3)
