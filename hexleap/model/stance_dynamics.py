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
from hexleap.model.leg import (LegGeometry, contact_from_pivot, ground_force, leg_rates,
                               rotate, rotate_d, solve_leg, solve_sliding_leg)
from hexleap.model.motor import leg_inertia_about_hip
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

LEG_NAMES = ("hind", "middle", "front")
MODES = ("paper", "physical")
"""Model modes: the paper's massless-leg, pure-rolling, unlimited-current model, and ours."""
DEFAULT_MODE = "physical"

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

# --- leg output columns. The compiled kernels of hexleap/model/leap.py bake these constants
# in, and numba's on-disk cache is keyed on each module's own timestamp: after changing them,
# touch leap.py and batch.py (or clear __pycache__) so the kernels recompile.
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
def hip_state(C, y, i):
    """World position and velocity of hip i for body state y, and its offset from the COM."""
    bx = C[K_HIPX + i]
    bz = C[K_HIPZ]
    px, pz = rotate(y[PITCH], bx, bz)
    dx, dz = rotate_d(y[PITCH], bx, bz)
    w = y[PITCH_RATE]
    return y[X] + px, y[Z] + pz, y[VX] + w * dx, y[VZ] + w * dz, px, pz, dx, dz


@njit(cache=True)
def _det3(a):
    return (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))


@njit(cache=True)
def _solve3(a, b, x):
    """x = a^-1 b by Cramer's rule (3 x 3, well conditioned: a body's mass matrix)."""
    d = _det3(a)
    t = np.empty((3, 3))
    for k in range(3):
        for r in range(3):
            for c in range(3):
                t[r, c] = b[r] if c == k else a[r, c]
        x[k] = _det3(t) / d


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
def stance_rhs(C, y, mode, xref, warm, out, dy):
    """Time derivative of the state; fills ``out[i]`` with leg i's forces, angles and rates.

    ``mode[i]`` is leg i's contact mode (MODE_* columns); ``xref[i]`` its rolling constant or
    toe position (rolling legs); ``warm[i] = (beta, gamma)`` the leg solver's starting point,
    updated in place. Returns False if a leg in contact could not be solved (hip out of
    its reach).
    """
    geom = C[K_GEOM:K_GEOM + 6]
    r = geom[0]
    k = C[K_SPRING]
    jl = C[K_LEG_INERTIA]
    jm = C[K_ROTOR_INERTIA]
    jj = jl + jm
    mu = C[K_FRICTION]
    w = y[PITCH_RATE]
    # body equations A a = b, a = (ax, az, alpha)
    A = np.zeros((3, 3))
    A[0, 0] = C[K_MASS]
    A[1, 1] = C[K_MASS]
    A[2, 2] = C[K_PITCH_INERTIA]
    b = np.zeros(3)
    b[1] = -C[K_MASS] * C[K_GRAVITY]
    # per leg: beta_ddot = cb . a + cb0 (rolling) and F = F0 + Fa a
    cb = np.zeros((3, 3))
    cb0 = np.zeros(3)
    Fa = np.zeros((3, 2, 3))
    F0 = np.zeros((3, 2))
    ok = True
    for i in range(3):
        for j in range(N_OUT):
            out[i, j] = 0.0
        if mode[i, MODE_CONTACT] == 0.0:
            # lifted: the leg coasts (motor off); its rotor still couples to the body pitch
            out[i, OUT_BETA] = y[LEG_ANGLE + i]
            out[i, OUT_BETADOT] = y[LEG_RATE + i]
            if jj > 0.0:
                A[2, 2] += jm * jl / jj
            continue
        toe = mode[i, MODE_TOE]
        slip = mode[i, MODE_SLIP]
        hx, hz, vx, vz, px, pz, dpx, dpz = hip_state(C, y, i)
        if slip == 0.0:
            beta, gamma, conv = solve_leg(geom, hx, hz, xref[i], warm[i, 0], warm[i, 1], toe)
            if not conv:
                ok = False
                continue
            bdot, gdot = leg_rates(geom, beta, gamma, vx, vz, toe)
        else:
            beta = y[LEG_ANGLE + i]
            bdot = y[LEG_RATE + i]
            gamma, conv = solve_sliding_leg(geom, hz, beta, toe, warm[i, 1])
            if not conv:
                ok = False
                continue
            # the contact stays on the ground: d/dt contact z = 0 gives gamma_dot
            dsz = rotate_d(beta, geom[1], geom[2])[1]
            dcx, dcz = rotate_d(gamma, geom[3], geom[4] - r * toe)
            gdot = -(vz + bdot * dsz) / dcz
        warm[i, 0] = beta
        warm[i, 1] = gamma
        phidot = bdot - w  # leg speed relative to the body drives the back-EMF
        tau, free = motor_output(C, phidot, mode[i, MODE_CLIP])
        sx, sz = rotate(beta, geom[1], geom[2])          # S - H
        csx, csz = contact_from_pivot(geom, gamma, toe)  # C - S
        chx = sx + csx                              # C - H
        chz = sz + csz
        delta = gamma - beta
        if slip == 0.0:
            # rolling or pinned: beta_ddot from the constraint, twice differentiated
            j11 = -rotate_d(beta, geom[1], geom[2])[0]
            j21 = -rotate_d(beta, geom[1], geom[2])[1]
            dax, daz = rotate_d(gamma, geom[3], geom[4] - r * toe)
            j12 = r * (1.0 - toe) - dax
            j22 = -daz
            det = j11 * j22 - j12 * j21
            # J_dot [bdot, gdot] = bdot^2 S(beta) + gdot^2 A'(gamma)
            ax_, az_ = rotate(gamma, geom[3], geom[4] - r * toe)
            qx = bdot * bdot * sx + gdot * gdot * ax_
            qz = bdot * bdot * sz + gdot * gdot * az_
            # hip acceleration = (ax, az) + alpha (dpx, dpz) - w^2 (px, pz)
            cb[i, 0] = j22 / det
            cb[i, 1] = -j12 / det
            cb[i, 2] = (j22 * dpx - j12 * dpz) / det
            cb0[i] = (j22 * (-w * w * px - qx) - j12 * (-w * w * pz - qz)) / det
            # hip:    chz f - chx N = jj beta_ddot - jm alpha - tau
            # spring: csz f - csx N = k delta
            f0, n0 = ground_force(geom, beta, gamma, tau - jj * cb0[i], k, toe)
            F0[i, 0] = f0
            F0[i, 1] = n0
            dm = -chz * csx + chx * csz
            # d(f, N)/d(hip moment rhs) = (-csx, -csz)/dm
            ux = -csx / dm
            uz = -csz / dm
            for c3 in range(3):
                g = jj * cb[i, c3] - (jm if c3 == 2 else 0.0)
                Fa[i, 0, c3] = ux * g
                Fa[i, 1, c3] = uz * g
                A[0, c3] -= Fa[i, 0, c3]
                A[1, c3] -= Fa[i, 1, c3]
                A[2, c3] -= pz * Fa[i, 0, c3] - px * Fa[i, 1, c3]
                A[2, c3] -= jm * cb[i, c3]
            A[2, 2] += jm
            b[0] += f0
            b[1] += n0
            b[2] += pz * f0 - px * n0 - tau + jm * cb0[i]
            vs = 0.0
            nrise = 0.0
        else:
            # sliding: f = -mu s N and the arc's balance give N from the spring alone
            dnm = -mu * slip * csz - csx
            n0 = k * delta / dnm
            f0 = -mu * slip * n0
            F0[i, 0] = f0
            F0[i, 1] = n0
            mg = chz * f0 - chx * n0  # ground force's moment about the hip
            b[0] += f0
            b[1] += n0
            b[2] += pz * f0 - px * n0 - tau + jm * (tau + mg) / jj
            A[2, 2] += jm * jl / jj
            dsx = rotate_d(beta, geom[1], geom[2])[0]
            vs = vx + bdot * dsx + gdot * dcx - r * gdot * (1.0 - toe)
            nrise = k * (gdot - bdot) / dnm  # dN/dt while delta = 0
            out[i, OUT_ARC_MARGIN] = abs(dcz)  # -> 0 at the arc's kinematic limit
        out[i, OUT_F] = F0[i, 0]
        out[i, OUT_N] = F0[i, 1]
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
        out[i, OUT_CONTACT_X] = hx + chx
        out[i, OUT_CLIP] = mode[i, MODE_CLIP]
        out[i, OUT_JAM] = mode[i, MODE_JAM]
    acc = np.zeros(3)
    if ok:
        _solve3(A, b, acc)
    dy[X] = y[VX]
    dy[Z] = y[VZ]
    dy[PITCH] = w
    dy[VX] = acc[0]
    dy[VZ] = acc[1]
    dy[PITCH_RATE] = acc[2]
    power = 0.0
    for i in range(3):
        dy[FRICTION_WORK + i] = 0.0
        if mode[i, MODE_CONTACT] == 0.0:
            dy[LEG_ANGLE + i] = y[LEG_RATE + i]
            dy[LEG_RATE + i] = jm * acc[2] / jj if jj > 0.0 else 0.0
            continue
        if mode[i, MODE_SLIP] == 0.0:
            bdd = cb[i, 0] * acc[0] + cb[i, 1] * acc[1] + cb[i, 2] * acc[2] + cb0[i]
            for c3 in range(2):
                out[i, c3] += Fa[i, c3, 0] * acc[0] + Fa[i, c3, 1] * acc[1] + Fa[i, c3, 2] * acc[2]
        else:
            sx, sz = rotate(out[i, OUT_BETA], geom[1], geom[2])
            csx, csz = contact_from_pivot(geom, out[i, OUT_GAMMA], out[i, OUT_TOE])
            mg = (sz + csz) * out[i, OUT_F] - (sx + csx) * out[i, OUT_N]
            bdd = (out[i, OUT_TAU] + mg + jm * acc[2]) / jj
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
