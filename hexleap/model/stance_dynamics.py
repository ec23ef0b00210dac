"""Stance dynamics of the three-leg model: the body's 3 DOF on three R-SLIP legs.

Two modes of the same equations (:data:`MODES`):

* ``"paper"`` -- the paper's model (Sec. II): massless legs, pure rolling, eq. (8) without a
  current limit. Each leg's two angles follow from the body pose; its force from its statics.
* ``"physical"`` -- each leg has its rotational inertia on the hip axis (the leg itself,
  absolute angle, plus the gearhead-reflected rotor N_g^2 J_r on the angle relative to the
  body), the contact obeys Coulomb friction with stick-slip (rolling while |f| <= mu N,
  kinetic friction f = -mu N sign(v_slip) while sliding), and the driver limits the motor
  current (|i| <= I_max).

The lower arc of a leg stays massless in both modes: its moment balance about the spring
pivot ties the ground force to the spring torque (``csz f - csx N = K delta``). The leg's
translational mass is in the body's (``[body] mass`` is the whole robot's).

State ``y`` (index constants below): body ``X, Z, PITCH, VX, VZ, PITCH_RATE``, the motor work
``MOTOR_WORK``, each leg's absolute angle and rate ``LEG_ANGLE + i``, ``LEG_RATE + i`` (the
dynamic state of a sliding or lifted leg; a rolling leg's follow from the body pose, and are
carried along) and each leg's friction work ``FRICTION_WORK + i`` (>= 0, dissipated by
sliding). Works are integrated alongside so they are as accurate as the motion.

Leg contact modes live in a (3, N_MODE) array: ``MODE_CONTACT`` (1 on the ground),
``MODE_TOE`` (1 pivoting on the toe tip), ``MODE_SLIP`` (0 rolling/pinned, +-1 sliding with
that sign of slip speed), ``MODE_CLIP`` (0, or +-1 with the motor current at +-I_max),
``MODE_JAM`` (1: the leg needs more than mu N to roll, but sliding is inconsistent -- see
below -- so it keeps rolling and the excess is reported).

Where Coulomb sliding is inconsistent. The lower arc is massless, so a sliding contact's
tangential motion is set by the upper segment's inertia through the arc's kinematics; at some
poses more friction would accelerate the slip instead of braking it (a negative tangential
mass: the Painlevé paradox of this model). There no motion obeys Coulomb's law with the
contact sliding; a real leg resolves it with the rim's own mass, which the model does not
have. The kernel tests each slip onset (:func:`sliding_is_consistent`) and, where sliding
is inconsistent, keeps the leg rolling in ``MODE_JAM`` until its demand falls back below mu N;
the leap reports the time and the peak |f/N| so that nothing is hidden.

A lifted leg's motor is off (what it does in flight is the flight controller's business, left
out as the paper leaves it out); the leg coasts on its inertia.

Everything here is compiled with numba. :class:`ModelConstants` packs a parameter set into
the flat array the kernels read, indexed by the ``K_*`` constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, solve_sliding_leg_cs
from hexleap.model.modes import DEFAULT_MODE, MODES
from hexleap.model.motor import leg_inertia_about_hip
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

LEG_NAMES = ("hind", "middle", "front")

# --- the state ---------------------------------------------------------------------------
X, Z, PITCH, VX, VZ, PITCH_RATE, MOTOR_WORK = range(7)
LEG_ANGLE = 7        # + leg index (hind, middle, front): absolute leg angle beta [rad]
LEG_RATE = 10        # + leg index: its rate [rad/s]
FRICTION_WORK = 13   # + leg index: energy lost to sliding [J]
N_STATE = 16

# --- the packed constants (K_*, so that no name means two things) --------------------
K_MASS, K_PITCH_INERTIA, K_GRAVITY = 0, 1, 2
K_GEOM = 3           # 6 entries: LegGeometry.as_array()
K_SPRING, K_TAU0, K_DAMP = 9, 10, 11
K_HIPX = 12          # 3 entries: hind, middle, front hip x in the body frame (from the COM)
K_HIPZ = 15
K_LEG_INERTIA = 16   # leg about its hip, absolute angle [kg m^2]
K_ROTOR_INERTIA = 17  # N_g^2 J_r, on the angle relative to the body [kg m^2]
K_FRICTION = 18      # mu (inf: pure rolling)
K_TORQUE_LIMIT = 19  # |tau| at I_max (inf: none) [N m]
K_TORQUE_PER_AMP = 20  # k_t N_g E_g times motors per model leg [N m/A]
N_CONST = 21

# --- leg modes ------------------------------------------------------------------------
MODE_CONTACT, MODE_TOE, MODE_SLIP, MODE_CLIP, MODE_JAM = range(5)
N_MODE = 5

# --- leg output columns. The compiled kernels of hexleap/model/leap.py and batch.py bake
# these constants in; hexleap/model/kernel_cache.py drops their cached copies when any kernel
# module changes.
(OUT_F, OUT_N, OUT_TAU, OUT_PHIDOT, OUT_DELTA, OUT_BETA, OUT_GAMMA, OUT_TOE, OUT_SLIP,
 OUT_SLIP_SPEED, OUT_TAU_FREE, OUT_BETADOT, OUT_NRISE, OUT_CONTACT_X, OUT_CLIP,
 OUT_JAM, OUT_ARC_MARGIN) = range(17)
N_OUT = 17


@dataclass(frozen=True)
class ModelConstants:
    """The numbers a leap needs, packed once per (parameter set, step, voltage, mode)."""

    params: RobotParams
    legs_per_model_leg: int = 1
    voltage: float | None = None
    mode: str = DEFAULT_MODE

    def __post_init__(self):
        if self.mode not in MODES:
            raise HexleapError(f"model mode {self.mode!r} is unknown; known: {', '.join(MODES)}")

    @property
    def supply(self) -> float:
        return self.params.motor.voltage if self.voltage is None else self.voltage

    def hip_body_x(self) -> np.ndarray:
        """Hip x positions (hind, middle, front) in the body frame, measured from the COM."""
        lh, lc = self.params.body.hip_spacing, self.params.body.com_ahead_of_mid_hip
        return np.array([-lh - lc, -lc, lh - lc])

    def array(self) -> np.ndarray:
        p = self.params
        m = p.motor
        n = float(self.legs_per_model_leg)
        c = np.zeros(N_CONST)
        c[K_MASS] = p.body.mass
        c[K_PITCH_INERTIA] = p.body.pitch_inertia
        c[K_GRAVITY] = GRAVITY
        c[K_GEOM:K_GEOM + 6] = LegGeometry.from_params(p).as_array()
        # a model leg standing for n real legs in parallel: n springs, n motors, n inertias
        c[K_SPRING] = n * p.leg.spring_stiffness
        c[K_TAU0] = n * p.motor_torque_gain * self.supply
        c[K_DAMP] = n * p.motor_damping
        c[K_HIPX:K_HIPX + 3] = self.hip_body_x()
        c[K_HIPZ] = p.body.com_below_hips
        c[K_TORQUE_PER_AMP] = n * m.torque_constant * m.gear_ratio * m.gear_efficiency
        if self.mode == "paper":
            c[K_LEG_INERTIA] = 0.0
            c[K_ROTOR_INERTIA] = 0.0
            c[K_FRICTION] = math.inf
            c[K_TORQUE_LIMIT] = math.inf
        else:
            c[K_LEG_INERTIA] = n * leg_inertia_about_hip(p)
            c[K_ROTOR_INERTIA] = n * m.gear_ratio ** 2 * m.rotor_inertia
            c[K_FRICTION] = p.ground.friction
            c[K_TORQUE_LIMIT] = c[K_TORQUE_PER_AMP] * m.current_limit
        return c


@njit(cache=True)
def motor_output(C, phidot, clip):
    """(torque, torque without the current limit) of eq. (8); ``clip`` +-1 holds it at the
    limit (the mode decides, so the right-hand side is smooth within a mode)."""
    free = C[K_TAU0] - C[K_DAMP] * phidot
    if clip > 0.0:
        return C[K_TORQUE_LIMIT], free
    if clip < 0.0:
        return -C[K_TORQUE_LIMIT], free
    return free, free


@njit(cache=True)
def hip_state(C, y, i):
    """World position and velocity of hip i for body state y, and its offset from the COM."""
    bx = C[K_HIPX + i]
    bz = C[K_HIPZ]
    cp = math.cos(y[PITCH])
    sp = math.sin(y[PITCH])
    px, pz = _rot(cp, sp, bx, bz)
    dx, dz = _rot_d(cp, sp, bx, bz)
    w = y[PITCH_RATE]
    return y[X] + px, y[Z] + pz, y[VX] + w * dx, y[VZ] + w * dz, px, pz, dx, dz


# --- the right-hand side's inner loop ------------------------------------------------------
# The stance right-hand side is the leap's inner loop (four calls per RK4 step). Profiled
# (gdb stack samples of the compiled kernel), most of its time went to numba's reference
# counting (atomic NRT_incref/decref) of the arrays and array slices handed to its helpers,
# and to recomputing the same sines and cosines. So its per-leg work is one function of
# scalars only (_leg_terms), each angle's cosine and sine are computed once and passed on
# (leg.py's rotate, solve_leg, hip_jacobian, contact_from_pivot, ground_force recompute them
# at every call), and the body's 3 x 3 system is held in scalars. The arithmetic is leg.py's,
# term for term, so the results are the same to the last bit
# (tests/model/test_stance_kernels.py).


@njit(cache=True)
def _rot(c, s, vx, vz):
    """leg.rotate with (cos a, sin a) given."""
    return c * vx + s * vz, -s * vx + c * vz


@njit(cache=True)
def _rot_d(c, s, vx, vz):
    """leg.rotate_d with (cos a, sin a) given."""
    return -s * vx + c * vz, -c * vx - s * vz


@njit(cache=True)
def _hip_error(r, g1, g2, g3, az0, toe, x_ref, hx, hz, beta, gamma):
    """leg.hip_position at (beta, gamma) minus the hip (hx, hz), and the angles' cos/sin."""
    cb = math.cos(beta)
    sb = math.sin(beta)
    cg = math.cos(gamma)
    sg = math.sin(gamma)
    ax, az = _rot(cg, sg, g3, az0)
    sx, sz = _rot(cb, sb, g1, g2)
    px = x_ref + r * gamma * (1.0 - toe) - ax - sx
    pz = -(az - r * (1.0 - toe)) - sz
    return px - hx, pz - hz, cb, sb, cg, sg


@njit(cache=True)
def _hip_jacobian(r, g1, g2, g3, az0, toe, cb, sb, cg, sg):
    """leg.hip_jacobian d(hip)/d(beta, gamma) of a rolling leg, and its determinant."""
    dsx, dsz = _rot_d(cb, sb, g1, g2)
    dax, daz = _rot_d(cg, sg, g3, az0)
    j11 = -dsx
    j12 = r * (1.0 - toe) - dax
    j21 = -dsz
    j22 = -daz
    return j11, j12, j21, j22, j11 * j22 - j12 * j21


@njit(cache=True)
def solve_leg_cs(r, g1, g2, g3, g4, hx, hz, x_ref, beta0, gamma0, toe):
    """:func:`hexleap.model.leg.solve_leg` with the geometry as scalars (``geom[0..4]``),
    also returning cos/sin of the solution's beta and gamma: (beta, gamma, ok, cos beta,
    sin beta, cos gamma, sin gamma)."""
    az0 = g4 - r * toe
    beta = beta0
    gamma = gamma0
    for _ in range(50):
        rx, rz, cb, sb, cg, sg = _hip_error(r, g1, g2, g3, az0, toe, x_ref, hx, hz, beta, gamma)
        if abs(rx) + abs(rz) < 1e-13:
            return beta, gamma, True, cb, sb, cg, sg
        j11, j12, j21, j22, det = _hip_jacobian(r, g1, g2, g3, az0, toe, cb, sb, cg, sg)
        if abs(det) < 1e-14:
            return beta, gamma, False, cb, sb, cg, sg
        db = (j22 * rx - j12 * rz) / det
        dg = (-j21 * rx + j11 * rz) / det
        adb = abs(db)
        adg = abs(dg)
        step = adg if adg > adb else adb  # max(), without a call in the inner loop
        if step > 0.3:
            db *= 0.3 / step
            dg *= 0.3 / step
        beta -= db
        gamma -= dg
    rx, rz, cb, sb, cg, sg = _hip_error(r, g1, g2, g3, az0, toe, x_ref, hx, hz, beta, gamma)
    return beta, gamma, abs(rx) + abs(rz) < 1e-10, cb, sb, cg, sg


@njit(cache=True)
def _leg_terms(r, g1, g2, g3, g4, k, jl, jm, mu, tau0, damp, lim,
               hx, hz, vx, vz, px, pz, dpx, dpz, w,
               toe, slip, clip, xref, wb, wg, beta_s, bdot_s):
    """One leg in contact, scalars in and out (no array, so no reference counting in the
    inner loop): the leg's geometry and constants, its hip's state, its mode (toe, slip,
    clip), rolling constant, warm start and (sliding) angle and rate. Returns (ok, beta,
    gamma, bdot, phidot, tau, free, delta, contact x, slip speed, N rise, arc margin, f0,
    n0, T) with T = (cb_x, cb_z, cb_a, cb0, Fa_fx, Fa_fz, Fa_fa, Fa_nx, Fa_nz, Fa_na, mg):
    rolling, beta_ddot = cb . a + cb0 and (f, N) = (f0, n0) + Fa a; sliding, mg is the
    ground force's moment about the hip."""
    jj = jl + jm
    az0 = g4 - r * toe
    z = 0.0
    j12 = j22 = det = 1.0
    dcx = dcz = 0.0
    if slip == 0.0:
        beta, gamma, conv, cb, sb, cg, sg = solve_leg_cs(r, g1, g2, g3, g4, hx, hz, xref,
                                                         wb, wg, toe)
        if not conv:
            return (False, wb, wg, z, z, z, z, z, z, z, z, z, z, z,
                    (z, z, z, z, z, z, z, z, z, z, z))
        # leg_rates
        j11, j12, j21, j22, det = _hip_jacobian(r, g1, g2, g3, az0, toe, cb, sb, cg, sg)
        bdot = (j22 * vx - j12 * vz) / det
        gdot = (-j21 * vx + j11 * vz) / det
    else:
        beta = beta_s
        bdot = bdot_s
        cb = math.cos(beta)
        sb = math.sin(beta)
        gamma, conv = solve_sliding_leg_cs(r, g1, g2, g3, g4, hz, cb, sb, toe, wg)
        if not conv:
            return (False, wb, wg, z, z, z, z, z, z, z, z, z, z, z,
                    (z, z, z, z, z, z, z, z, z, z, z))
        cg = math.cos(gamma)
        sg = math.sin(gamma)
        # the contact stays on the ground: d/dt contact z = 0 gives gamma_dot
        dsz = _rot_d(cb, sb, g1, g2)[1]
        dcx, dcz = _rot_d(cg, sg, g3, az0)
        gdot = -(vz + bdot * dsz) / dcz
    phidot = bdot - w  # leg speed relative to the body drives the back-EMF
    # motor_output: eq. (8), held at the limit while clipped
    free = tau0 - damp * phidot
    tau = lim if clip > 0.0 else (-lim if clip < 0.0 else free)
    sx, sz = _rot(cb, sb, g1, g2)          # S - H
    ax_, az_ = _rot(cg, sg, g3, az0)
    csx = ax_                              # C - S (contact_from_pivot)
    csz = az_ - r * (1.0 - toe)
    chx = sx + csx                         # C - H
    chz = sz + csz
    delta = gamma - beta
    if slip == 0.0:
        # rolling or pinned: beta_ddot from the constraint, twice differentiated
        # J_dot [bdot, gdot] = bdot^2 S(beta) + gdot^2 A'(gamma)
        qx = bdot * bdot * sx + gdot * gdot * ax_
        qz = bdot * bdot * sz + gdot * gdot * az_
        # hip acceleration = (ax, az) + alpha (dpx, dpz) - w^2 (px, pz)
        cbx = j22 / det
        cbz = -j12 / det
        cba = (j22 * dpx - j12 * dpz) / det
        cb0 = (j22 * (-w * w * px - qx) - j12 * (-w * w * pz - qz)) / det
        # hip:    chz f - chx N = jj beta_ddot - jm alpha - tau
        # spring: csz f - csx N = k delta        (leg.ground_force with tau - jj cb0)
        tq = tau - jj * cb0
        dm = -chz * csx + chx * csz
        f0 = (-tq * (-csx) - (-chx) * (k * delta)) / dm
        n0 = (chz * (k * delta) - csz * (-tq)) / dm
        # d(f, N)/d(hip moment rhs) = (-csx, -csz)/dm
        ux = -csx / dm
        uz = -csz / dm
        gx = jj * cbx
        gz = jj * cbz
        ga = jj * cba - jm
        return (True, beta, gamma, bdot, phidot, tau, free, delta, hx + chx, z, z, z, f0, n0,
                (cbx, cbz, cba, cb0, ux * gx, ux * gz, ux * ga, uz * gx, uz * gz, uz * ga, z))
    # sliding: f = -mu s N and the arc's balance give N from the spring alone
    dnm = -mu * slip * csz - csx
    n0 = k * delta / dnm
    f0 = -mu * slip * n0
    mg = chz * f0 - chx * n0  # ground force's moment about the hip
    dsx = _rot_d(cb, sb, g1, g2)[0]
    vs = vx + bdot * dsx + gdot * dcx - r * gdot * (1.0 - toe)
    nrise = k * (gdot - bdot) / dnm  # dN/dt while delta = 0
    # abs(dcz) -> 0 at the arc's kinematic limit
    return (True, beta, gamma, bdot, phidot, tau, free, delta, hx + chx, vs, nrise, abs(dcz),
            f0, n0, (z, z, z, z, z, z, z, z, z, z, mg))


@njit(cache=True)
def _det3s(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return (a00 * (a11 * a22 - a12 * a21)
            - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


INNER_LOOP = dict(cache=True, _nrt=False)
"""numba options of the inner-loop kernels that take arrays but never allocate: without the
runtime's reference counting (numba's ``_nrt`` flag), a call with seven array arguments costs
a few ns instead of ~80 (atomic incref/decref of each: numba's pruning of them fails in
branching code, numba/numba#2350). ``_nrt`` is a private numba option (numba/numba#1204); a
kernel compiled with it must not create or return an array (numba refuses to compile one that
allocates) nor keep a view of an argument beyond the call."""


@njit(**INNER_LOOP)
def stance_rhs(C, y, mode, xref, warm, out, dy):
    """Time derivative of the state; fills ``out[i]`` with leg i's forces, angles and rates.

    ``mode[i]`` is leg i's contact mode (MODE_* columns); ``xref[i]`` its rolling constant or
    toe position (rolling legs); ``warm[i] = (beta, gamma)`` the leg solver's starting point,
    updated in place. Returns False if a leg in contact could not be solved (hip out of
    its reach).
    """
    r = C[K_GEOM]
    g1 = C[K_GEOM + 1]
    g2 = C[K_GEOM + 2]
    g3 = C[K_GEOM + 3]
    g4 = C[K_GEOM + 4]
    k = C[K_SPRING]
    jl = C[K_LEG_INERTIA]
    jm = C[K_ROTOR_INERTIA]
    jj = jl + jm
    mu = C[K_FRICTION]
    tau0 = C[K_TAU0]
    damp = C[K_DAMP]
    lim = C[K_TORQUE_LIMIT]
    m = C[K_MASS]
    w = y[PITCH_RATE]
    cp = math.cos(y[PITCH])
    sp = math.sin(y[PITCH])
    # body equations A a = b, a = (ax, az, alpha), in scalars
    a00, a01, a02 = m, 0.0, 0.0
    a10, a11, a12 = 0.0, m, 0.0
    a20, a21, a22 = 0.0, 0.0, C[K_PITCH_INERTIA]
    b0, b1, b2 = 0.0, -m * C[K_GRAVITY], 0.0
    # leg i's terms T_i, kept between the two passes (tuples: no array to allocate)
    zt = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    T0 = T1 = T2 = zt
    ok = True
    for i in range(3):
        for j in range(N_OUT):
            out[i, j] = 0.0
        if mode[i, MODE_CONTACT] == 0.0:
            # lifted: the leg coasts (motor off); its rotor still couples to the body pitch
            out[i, OUT_BETA] = y[LEG_ANGLE + i]
            out[i, OUT_BETADOT] = y[LEG_RATE + i]
            if jj > 0.0:
                a22 += jm * jl / jj
            continue
        # hip_state
        bx = C[K_HIPX + i]
        bz = C[K_HIPZ]
        px, pz = _rot(cp, sp, bx, bz)
        dpx, dpz = _rot_d(cp, sp, bx, bz)
        toe = mode[i, MODE_TOE]
        slip = mode[i, MODE_SLIP]
        (conv, beta, gamma, bdot, phidot, tau, free, delta, cx, vs, nrise, margin, f0, n0,
         T) = _leg_terms(r, g1, g2, g3, g4, k, jl, jm, mu, tau0, damp, lim,
                         y[X] + px, y[Z] + pz, y[VX] + w * dpx, y[VZ] + w * dpz, px, pz,
                         dpx, dpz, w, toe, slip, mode[i, MODE_CLIP], xref[i], warm[i, 0],
                         warm[i, 1], y[LEG_ANGLE + i], y[LEG_RATE + i])
        if not conv:
            ok = False
            continue
        warm[i, 0] = beta
        warm[i, 1] = gamma
        out[i, OUT_F] = f0
        out[i, OUT_N] = n0
        out[i, OUT_TAU] = tau
        out[i, OUT_TAU_FREE] = free
        out[i, OUT_PHIDOT] = phidot
        out[i, OUT_DELTA] = delta
        out[i, OUT_BETA] = beta
        out[i, OUT_GAMMA] = gamma
        out[i, OUT_TOE] = toe
        out[i, OUT_SLIP] = slip
        out[i, OUT_SLIP_SPEED] = vs
        out[i, OUT_BETADOT] = bdot
        out[i, OUT_NRISE] = nrise
        out[i, OUT_CONTACT_X] = cx
        out[i, OUT_CLIP] = mode[i, MODE_CLIP]
        out[i, OUT_JAM] = mode[i, MODE_JAM]
        out[i, OUT_ARC_MARGIN] = margin
        if i == 0:
            T0 = T
        elif i == 1:
            T1 = T
        else:
            T2 = T
        (cbx, cbz, cba, cb0, fx, fz, fa, nx, nz, na, mg) = T
        b0 += f0
        b1 += n0
        if slip == 0.0:
            a00 -= fx
            a10 -= nx
            a20 -= pz * fx - px * nx
            a20 -= jm * cbx
            a01 -= fz
            a11 -= nz
            a21 -= pz * fz - px * nz
            a21 -= jm * cbz
            a02 -= fa
            a12 -= na
            a22 -= pz * fa - px * na
            a22 -= jm * cba
            a22 += jm
            b2 += pz * f0 - px * n0 - tau + jm * cb0
        else:
            b2 += pz * f0 - px * n0 - tau + jm * (tau + mg) / jj
            a22 += jm * jl / jj
    acc0 = acc1 = acc2 = 0.0
    if ok:
        # Cramer's rule (3 x 3, well conditioned: a body's mass matrix)
        d = _det3s(a00, a01, a02, a10, a11, a12, a20, a21, a22)
        acc0 = _det3s(b0, a01, a02, b1, a11, a12, b2, a21, a22) / d
        acc1 = _det3s(a00, b0, a02, a10, b1, a12, a20, b2, a22) / d
        acc2 = _det3s(a00, a01, b0, a10, a11, b1, a20, a21, b2) / d
    dy[X] = y[VX]
    dy[Z] = y[VZ]
    dy[PITCH] = w
    dy[VX] = acc0
    dy[VZ] = acc1
    dy[PITCH_RATE] = acc2
    power = 0.0
    for i in range(3):
        dy[FRICTION_WORK + i] = 0.0
        if mode[i, MODE_CONTACT] == 0.0:
            dy[LEG_ANGLE + i] = y[LEG_RATE + i]
            dy[LEG_RATE + i] = jm * acc2 / jj if jj > 0.0 else 0.0
            continue
        T = T0 if i == 0 else (T1 if i == 1 else T2)
        if mode[i, MODE_SLIP] == 0.0:
            bdd = T[0] * acc0 + T[1] * acc1 + T[2] * acc2 + T[3]
            out[i, OUT_F] += T[4] * acc0 + T[5] * acc1 + T[6] * acc2
            out[i, OUT_N] += T[7] * acc0 + T[8] * acc1 + T[9] * acc2
        else:
            bdd = (out[i, OUT_TAU] + T[10] + jm * acc2) / jj
            dy[FRICTION_WORK + i] = -out[i, OUT_F] * out[i, OUT_SLIP_SPEED]
        dy[LEG_ANGLE + i] = out[i, OUT_BETADOT]
        dy[LEG_RATE + i] = bdd
        power += out[i, OUT_TAU] * out[i, OUT_PHIDOT]
    dy[MOTOR_WORK] = power
    return ok


@njit(cache=True)
def sliding_is_consistent(C, y, mode, xref, warm, out, i, sign):
    """Whether leg i, sliding with slip-speed sign ``sign`` from state y (its angle and rate
    in y), obeys Coulomb's law: more friction must decelerate the slip (positive tangential
    mass). Compares the slip acceleration at mu and mu (1 + 1e-2) by a short Euler probe."""
    trial = mode.copy()
    trial[i, MODE_SLIP] = sign
    trial[i, MODE_JAM] = 0.0
    acc = np.zeros(2)
    dy = np.zeros(N_STATE)
    y2 = np.empty(N_STATE)
    w = warm.copy()
    eps = 1e-7
    for k in range(2):
        c2 = C.copy()
        c2[K_FRICTION] = C[K_FRICTION] * (1.0 + 1e-2 * k)
        stance_rhs(c2, y, trial, xref, w, out, dy)
        v0 = out[i, OUT_SLIP_SPEED]
        for j in range(N_STATE):
            y2[j] = y[j] + eps * dy[j]
        stance_rhs(c2, y2, trial, xref, w, out, dy)
        acc[k] = (out[i, OUT_SLIP_SPEED] - v0) / eps
    stance_rhs(C, y, mode, xref, warm, out, dy)
    return sign * (acc[0] - acc[1]) > 0.0


@njit(cache=True)
def stance_energy(C, y, out):
    """Kinetic + gravitational + spring energy of the body and its legs (J), the legs' state
    as ``out`` (from :func:`stance_rhs` at ``y``) holds it."""
    e = (0.5 * C[K_MASS] * (y[VX] ** 2 + y[VZ] ** 2) + 0.5 * C[K_PITCH_INERTIA] * y[PITCH_RATE] ** 2
         + C[K_MASS] * C[K_GRAVITY] * y[Z])
    for i in range(3):
        bdot = out[i, OUT_BETADOT]
        e += 0.5 * C[K_LEG_INERTIA] * bdot ** 2
        e += 0.5 * C[K_ROTOR_INERTIA] * (bdot - y[PITCH_RATE]) ** 2
        e += 0.5 * C[K_SPRING] * out[i, OUT_DELTA] ** 2
    return e


class StateView:
    """Named read access to recorded states ``y`` (one sample or an (n, N_STATE) array),
    as underactuated's ``SLIPState``."""

    def __init__(self, y: np.ndarray):
        self._y = np.asarray(y)

    def _col(self, k):
        return self._y[..., k]

    x = property(lambda s: s._col(X))
    z = property(lambda s: s._col(Z))
    pitch = property(lambda s: s._col(PITCH))
    vx = property(lambda s: s._col(VX))
    vz = property(lambda s: s._col(VZ))
    pitch_rate = property(lambda s: s._col(PITCH_RATE))
    motor_work = property(lambda s: s._col(MOTOR_WORK))

    def leg_angle(self, i):
        return self._col(LEG_ANGLE + i)

    def leg_rate(self, i):
        return self._col(LEG_RATE + i)

    def friction_work(self, i):
        return self._col(FRICTION_WORK + i)


__all__ = ["ModelConstants", "stance_rhs", "stance_energy", "hip_state", "motor_output",
           "StateView", "LEG_NAMES", "MODES", "DEFAULT_MODE", "N_STATE", "N_OUT", "N_MODE"]
