"""The R-SLIP leg: kinematics and statics of one massless, compliant half-circular leg.

Conventions (derivation in ``docs/three_leg_model.md``):

* Sagittal plane, x forward, z up, ground at z = 0. Angles rotate about the lateral axis +y
  (y to the robot's left): a positive angle swings a "down" vector backward and pitches the
  body head-down, the paper's sign (negative pitch = head up). The running direction of a
  leg is positive.
* Leg frame: hip at the origin, leg pointing straight down. The leg's circle has radius ``r``
  and its centre O sits ``e = r - r_s`` below the hip. A rim point at rim angle ``theta``
  (measured at O from the toe, straight below, toward the BACK) is ``O + r(-sin t, -cos t)``.
  The physical half-circle leg is the back half, ``theta`` in [0, pi] (toe to top, convex
  backward, as on RHex). It rolls with the leg reaching forward (absolute leg angle
  ``beta < 0``), and the contact moves toward the toe as the leg turns.
* The torsion spring is the R-SLIP leg's virtual pivot: on the circle, ``xi_t`` below the top
  on the FRONT side (rim angle ``-(pi - xi_t)``), so it sits ahead of the hip. A
  running-direction motor torque then pushes the pivot down and presses a leg at rest into the
  ground; with the pivot behind the hip (as the scanned eqs. 6-7 read) the same torque would
  lift the pivot and pull the leg off the ground at every touch-down.
* The upper segment (hip -> pivot) has absolute angle ``beta``; the lower, rolling arc has
  absolute angle ``gamma``; the spring deflection is ``delta = gamma - beta``.
* Pure rolling: the arc's centre stays at height ``r`` and its x advances ``r`` per radian of
  ``gamma``, so the hip position is a function of ``(beta, gamma)`` and one constant of the
  stance, ``x_ref`` (the centre's x minus ``r gamma``).

The kernels are compiled with numba (they are the inner loop of every leap); their
``.py_func`` is the plain-Python version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hexleap.errors import HexleapError
from hexleap.params import RobotParams


@dataclass(frozen=True)
class LegGeometry:
    """Derived leg-frame geometry of one R-SLIP leg (all in metres/radians)."""

    radius: float          # r_w
    hip_to_centre: float   # e = r_w - r_s
    spring_angle: float    # xi_t: the pivot's angle below the top of the circle, front side

    @classmethod
    def from_params(cls, p: RobotParams) -> "LegGeometry":
        return cls(p.leg.radius, p.hip_to_centre, math.radians(p.leg.spring_angle_deg))

    @property
    def spring_point(self) -> tuple[float, float]:
        """Spring pivot S relative to the hip, leg frame (x, z): ahead of and below the hip."""
        return self.rim_point(-(math.pi - self.spring_angle))

    @property
    def centre_from_spring(self) -> tuple[float, float]:
        """Arc centre O minus spring pivot S, leg frame (x, z)."""
        return (-self.radius * math.sin(self.spring_angle),
                -self.radius * math.cos(self.spring_angle))

    def rim_point(self, theta: float) -> tuple[float, float]:
        """Point at rim angle ``theta`` (0 = toe, positive toward the back) relative to the
        hip, leg frame (x, z)."""
        return (-self.radius * math.sin(theta),
                -self.hip_to_centre - self.radius * math.cos(theta))

    def as_array(self) -> np.ndarray:
        """Packed for the compiled functions: [r, sx, sz, ax, az, xi_t]."""
        sx, sz = self.spring_point
        ax, az = self.centre_from_spring
        return np.array([self.radius, sx, sz, ax, az, self.spring_angle])


# -- compiled kernels ------------------------------------------------------------------------
# geom = [r, sx, sz, ax, az, xi_t] from LegGeometry.as_array()


@njit(cache=True)
def rotate(a, vx, vz):
    """Rotate leg-frame vector (vx, vz) by angle a about +y (down swings backward)."""
    c = math.cos(a)
    s = math.sin(a)
    return c * vx + s * vz, -s * vx + c * vz


@njit(cache=True)
def rotate_d(a, vx, vz):
    """d/da of rotate(a, vx, vz)."""
    c = math.cos(a)
    s = math.sin(a)
    return -s * vx + c * vz, -c * vx - s * vz


@njit(cache=True)
def contact_from_pivot(geom, gamma, toe):
    """Contact point minus spring pivot (world) for arc angle gamma.

    Rolling (``toe`` = 0): the lowest point of the arc, straight below its centre.
    On the toe (``toe`` = 1): the toe tip, a material point of the arc.
    """
    r = geom[0]
    ax, az = rotate(gamma, geom[3], geom[4] - r * toe)
    return ax, az - r * (1.0 - toe)


@njit(cache=True)
def hip_position(geom, beta, gamma, x_ref, toe):
    """Hip (x, z) for upper-segment angle beta and arc angle gamma.

    Rolling: the contact is at x = x_ref + r gamma (pure rolling). On the toe: the toe tip is
    pinned at x = x_ref.
    """
    cx = x_ref + geom[0] * gamma * (1.0 - toe)
    csx, csz = contact_from_pivot(geom, gamma, toe)
    sx, sz = rotate(beta, geom[1], geom[2])
    return cx - csx - sx, -csz - sz


@njit(cache=True)
def hip_jacobian(geom, beta, gamma, toe):
    """d(hip x, hip z)/d(beta, gamma) as (j11, j12, j21, j22)."""
    r = geom[0]
    dsx, dsz = rotate_d(beta, geom[1], geom[2])
    dax, daz = rotate_d(gamma, geom[3], geom[4] - r * toe)
    return -dsx, r * (1.0 - toe) - dax, -dsz, -daz


@njit(cache=True)
def solve_leg(geom, hx, hz, x_ref, beta0, gamma0, toe):
    """Leg angles (beta, gamma) that put the hip at (hx, hz); Newton from (beta0, gamma0).

    Returns (beta, gamma, ok). ``ok`` is False if Newton did not converge (hip out of reach).
    """
    beta = beta0
    gamma = gamma0
    for _ in range(50):
        px, pz = hip_position(geom, beta, gamma, x_ref, toe)
        rx = px - hx
        rz = pz - hz
        if abs(rx) + abs(rz) < 1e-13:
            return beta, gamma, True
        j11, j12, j21, j22 = hip_jacobian(geom, beta, gamma, toe)
        det = j11 * j22 - j12 * j21
        if abs(det) < 1e-14:
            return beta, gamma, False
        db = (j22 * rx - j12 * rz) / det
        dg = (-j21 * rx + j11 * rz) / det
        # damp huge steps: the map is periodic and a far jump lands on the wrong branch
        step = max(abs(db), abs(dg))
        if step > 0.3:
            db *= 0.3 / step
            dg *= 0.3 / step
        beta -= db
        gamma -= dg
    px, pz = hip_position(geom, beta, gamma, x_ref, toe)
    return beta, gamma, abs(px - hx) + abs(pz - hz) < 1e-10


@njit(cache=True)
def solve_sliding_leg(geom, hz, beta, toe, gamma0):
    """Arc angle gamma that keeps a sliding leg's contact on the ground (z = 0) for hip height
    ``hz`` and upper-segment angle ``beta``: the branch nearest ``gamma0``.

    Closed form: the contact's height is ``hz + S_z(beta) - sin(g) u + cos(g) w - r(1 - toe)``
    with ``(u, w)`` the arc centre (or toe) from the pivot. Returns (gamma, ok); ``ok`` False
    when no arc angle reaches the ground.
    """
    return solve_sliding_leg_cs(geom[0], geom[1], geom[2], geom[3], geom[4], hz,
                                math.cos(beta), math.sin(beta), toe, gamma0)


@njit(cache=True)
def solve_sliding_leg_cs(r, g1, g2, g3, g4, hz, cb, sb, toe, gamma0):
    """:func:`solve_sliding_leg` with the geometry as scalars and (cos beta, sin beta) given
    (the stance kernels' form: no arrays, each angle's sine and cosine once)."""
    u = g3
    w = g4 - r * toe
    c = r * (1.0 - toe) - hz - (-sb * g1 + cb * g2)  # rotate(beta, g1, g2)[1]
    rr = math.hypot(u, w)
    if abs(c) > rr:
        return gamma0, False
    phi = math.atan2(u, w)
    a = math.acos(c / rr)
    best = gamma0
    dbest = 1e300
    for sgn in (-1.0, 1.0):
        g = -phi + sgn * a
        # the 2 pi copy nearest the warm start
        g += 2.0 * math.pi * math.floor((gamma0 - g) / (2.0 * math.pi) + 0.5)
        if abs(g - gamma0) < dbest:
            dbest = abs(g - gamma0)
            best = g
    return best, True


@njit(cache=True)
def leg_rates(geom, beta, gamma, vx, vz, toe):
    """(beta_dot, gamma_dot) for hip velocity (vx, vz) with the contact point at rest."""
    j11, j12, j21, j22 = hip_jacobian(geom, beta, gamma, toe)
    det = j11 * j22 - j12 * j21
    return (j22 * vx - j12 * vz) / det, (-j21 * vx + j11 * vz) / det


@njit(cache=True)
def ground_force(geom, beta, gamma, tau, k, toe):
    """Ground reaction (f, N) on a massless leg from its statics (the paper's eqs. 9-11).

    Two moment balances: the whole leg about the hip (motor torque ``tau`` on the upper
    segment balanced by the ground force) and the lower arc about the spring pivot (spring
    torque ``-k delta`` balanced by the ground force). The leg pushes the body at the hip with
    the same force (f, N), and the body feels the reaction torque ``-tau``.
    """
    csx, csz = contact_from_pivot(geom, gamma, toe)   # C - S
    sx, sz = rotate(beta, geom[1], geom[2])
    chx = sx + csx                                 # C - H
    chz = sz + csz
    delta = gamma - beta
    # (p x F)_y = p_z f - p_x N
    # hip:    chz f - chx N = -tau
    # spring: csz f - csx N = k delta
    det = -chz * csx + chx * csz
    f = (-tau * (-csx) - (-chx) * (k * delta)) / det
    n = (chz * (k * delta) - csz * (-tau)) / det
    return f, n


# -- plain-Python helpers built on the kernels ---------------------------------------------------


def natural_leg_angle(geom: LegGeometry, hip_height: float) -> float:
    """Absolute leg angle (rad, <= 0: the leg reaching forward) that puts the hip at
    ``hip_height`` with the spring at rest, the configuration at touch-down.

    Raises HexleapError when no point of the rolling arc can reach the ground.
    """
    r, e = geom.radius, geom.hip_to_centre
    top = r + e
    # lowest hip height with the contact still on the half-circle leg (contact at its top)
    low = r - e
    if not (low < hip_height <= top + 1e-12):
        raise HexleapError(
            f"hip height {hip_height:.4f} m is out of the leg's reach: with the spring at "
            f"rest the half-circle leg touches the ground only for hip heights in "
            f"({low:.4f}, {top:.4f}] m")
    return -math.acos(min(1.0, (hip_height - r) / e))


def plate_contact(geom: LegGeometry, contact_deg: float, deflection: float) -> tuple[float, float]:
    """The plate test's leg pose (the paper's Fig. 9): hip clamped, the whole leg turned so the
    unloaded contact point at rim angle ``contact_deg`` (0 = toe) faces straight down
    (beta = -contact angle), and a flat plate pushed ``deflection`` m up toward the hip. The
    lower arc turns about the spring pivot until its lowest point rests on the plate;
    bisection finds that arc angle. Returns (beta, gamma) [rad]; the contact is then at rim
    angle -gamma (negative: past the toe, off the physical rim). The robot's plate rig
    (hexleap.robot) uses this same construction."""
    th = math.radians(contact_deg)
    if not 0.0 <= th < math.pi / 2:
        raise HexleapError(f"contact angle {contact_deg} deg is not on the leg's lower "
                           "quarter (0 .. 90 deg from the toe)")
    if not deflection >= 0:
        raise HexleapError(f"deflection {deflection} m must be >= 0")
    g = geom.as_array()
    beta = -th
    sz = rotate(beta, g[1], g[2])[1]
    r = geom.radius

    def lowest(gamma):
        return sz + rotate(gamma, g[3], g[4])[1] - r

    target = lowest(beta) + deflection
    # a load from below turns the arc about the pivot the way that raises its lowest point
    turn = 1.0 if lowest(beta + 1e-6) > lowest(beta) else -1.0
    lo, hi = beta, beta + turn * 1.5
    if lowest(hi) < target:
        raise HexleapError(f"deflection {deflection} m is beyond what the leg can take")
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if lowest(mid) < target:
            lo = mid
        else:
            hi = mid
    return beta, 0.5 * (lo + hi)


def frictionless_plate_force(geom: LegGeometry, stiffness: float, contact_deg: float,
                             deflection: float) -> float:
    """Force of a frictionless plate pressed against the leg's rim (the paper's Fig. 9 test),
    in the pose :func:`plate_contact` finds: the plate, frictionless, pushes along its normal
    with the force whose moment about the spring balances the spring torque. Returns that
    force (N)."""
    beta, gamma = plate_contact(geom, contact_deg, deflection)
    g = geom.as_array()
    # plate force (0, N) at the new lowest point; C - S = (O - S) + (0, -r)
    csx = rotate(gamma, g[3], g[4])[0]
    # moment balance about S: csz*0 - csx*N = k*delta
    return -stiffness * (gamma - beta) / csx
