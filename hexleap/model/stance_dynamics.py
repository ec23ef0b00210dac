"""Stance dynamics of the three-leg model: the body's 3 DOF driven by massless R-SLIP legs.

The state is the body's own: ``y = [x, z, pitch, vx, vz, pitch_rate, motor_work]`` (COM
position, pitch about +y with the paper's sign, their rates, and the motor work done so far,
integrated alongside so it is as accurate as the motion). Each leg in contact is solved from
the hip position (pure rolling makes its two angles a function of the body pose), its motor
torque follows eq. (8) from the leg's speed relative to the body, and the force it puts on the
hip follows from its statics (:func:`hexleap.model.leg.ground_force`). Newton's laws for the
body (eqs. 1-3) give the accelerations.

Everything here is compiled with numba; :class:`ModelConstants` packs a parameter set into the
flat array the kernels read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hexleap.model.leg import LegGeometry, ground_force, leg_rates, rotate, rotate_d, solve_leg
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

LEG_NAMES = ("hind", "middle", "front")
N_STATE = 7

# indices into the packed constants array
_M, _I, _G = 0, 1, 2
_GEOM = 3            # 6 entries: r, sx, sz, ax, az, theta_s
_K, _TAU0, _DAMP = 9, 10, 11
_HIPX = 12           # 3 entries: hind, middle, front hip x in the body frame (from the COM)
_HIPZ = 15
_N_CONST = 16

# leg output columns. The compiled kernels of hexleap/model/leap.py bake these constants in,
# and numba's on-disk cache is keyed on leap.py's own timestamp: after changing them, touch
# leap.py (or clear __pycache__) so the kernels recompile.
OUT_F, OUT_N, OUT_TAU, OUT_PHIDOT, OUT_DELTA, OUT_BETA, OUT_GAMMA, OUT_TOE = range(8)
N_OUT = 8


@dataclass(frozen=True)
class ModelConstants:
    """The numbers a leap needs, packed once per (parameter set, step, voltage)."""

    params: RobotParams
    legs_per_model_leg: int = 1
    voltage: float | None = None

    @property
    def supply(self) -> float:
        return self.params.motor.voltage if self.voltage is None else self.voltage

    def hip_body_x(self) -> np.ndarray:
        """Hip x positions (hind, middle, front) in the body frame, measured from the COM."""
        lh, lc = self.params.body.hip_spacing, self.params.body.com_ahead_of_mid_hip
        return np.array([-lh - lc, -lc, lh - lc])

    def array(self) -> np.ndarray:
        p = self.params
        n = float(self.legs_per_model_leg)
        c = np.zeros(_N_CONST)
        c[_M] = p.body.mass
        c[_I] = p.body.pitch_inertia
        c[_G] = GRAVITY
        c[_GEOM:_GEOM + 6] = LegGeometry.from_params(p).as_array()
        # a model leg standing for n real legs in parallel: n springs, n motors
        c[_K] = n * p.leg.spring_stiffness
        c[_TAU0] = n * p.motor_torque_gain * self.supply
        c[_DAMP] = n * p.motor_damping
        c[_HIPX:_HIPX + 3] = self.hip_body_x()
        c[_HIPZ] = p.body.com_below_hips
        return c


@njit(cache=True)
def hip_state(C, y, i):
    """World position and velocity of hip i for body state y."""
    bx = C[_HIPX + i]
    bz = C[_HIPZ]
    px, pz = rotate(y[2], bx, bz)
    dx, dz = rotate_d(y[2], bx, bz)
    return y[0] + px, y[1] + pz, y[3] + y[5] * dx, y[4] + y[5] * dz, px, pz


@njit(cache=True)
def stance_rhs(C, y, contact, toe, xref, warm, out, dy):
    """Time derivative of the state; fills ``out[i]`` with leg i's forces and angles.

    ``contact[i]`` is 1.0 for a leg on the ground; ``toe[i]`` is 1.0 while it stands on its
    toe tip (0.0 while it rolls); ``xref[i]`` is its rolling constant or toe position;
    ``warm[i] = (beta, gamma)`` is the Newton starting point, updated in place.
    Returns False if a leg in contact could not be solved (hip out of its reach).
    """
    G = C[_GEOM:_GEOM + 6]
    fx = 0.0
    fz = 0.0
    moment = 0.0
    power = 0.0
    ok = True
    for i in range(3):
        for j in range(N_OUT):
            out[i, j] = 0.0
        if contact[i] == 0.0:
            continue
        hx, hz, vx, vz, px, pz = hip_state(C, y, i)
        beta, gamma, conv = solve_leg(G, hx, hz, xref[i], warm[i, 0], warm[i, 1], toe[i])
        if not conv:
            ok = False
            continue
        warm[i, 0] = beta
        warm[i, 1] = gamma
        bdot, gdot = leg_rates(G, beta, gamma, vx, vz, toe[i])
        phidot = bdot - y[5]  # leg speed relative to the body drives the back-EMF
        tau = C[_TAU0] - C[_DAMP] * phidot  # eq. (8)
        f, n = ground_force(G, beta, gamma, tau, C[_K], toe[i])
        fx += f
        fz += n
        moment += pz * f - px * n - tau  # hip force about the COM, and the motor's reaction
        power += tau * phidot
        out[i, OUT_F] = f
        out[i, OUT_N] = n
        out[i, OUT_TAU] = tau
        out[i, OUT_PHIDOT] = phidot
        out[i, OUT_DELTA] = gamma - beta
        out[i, OUT_BETA] = beta
        out[i, OUT_GAMMA] = gamma
        out[i, OUT_TOE] = toe[i]
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = fx / C[_M]
    dy[4] = fz / C[_M] - C[_G]
    dy[5] = moment / C[_I]
    dy[6] = power
    return ok


@njit(cache=True)
def stance_energy(C, y, contact, toe, xref, warm):
    """Kinetic + gravitational + spring energy of the body and the legs in contact (J)."""
    G = C[_GEOM:_GEOM + 6]
    e = 0.5 * C[_M] * (y[3] ** 2 + y[4] ** 2) + 0.5 * C[_I] * y[5] ** 2 + C[_M] * C[_G] * y[1]
    for i in range(3):
        if contact[i] == 0.0:
            continue
        hx, hz, vx, vz, px, pz = hip_state(C, y, i)
        beta, gamma, conv = solve_leg(G, hx, hz, xref[i], warm[i, 0], warm[i, 1], toe[i])
        e += 0.5 * C[_K] * (gamma - beta) ** 2
    return e


__all__ = ["ModelConstants", "stance_rhs", "stance_energy", "hip_state",
           "LEG_NAMES", "N_STATE", "N_OUT"]
