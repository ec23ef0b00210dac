"""The touch-down impact of the physical mode: a plastic, frictional impulse at each leg.

In the physical mode a leg has inertia (the leg and its gear-reflected rotor on the hip axis)
and arrives at touch-down turning at whatever rate the controller gave it. Rolling ties its
rate to the body's velocity, and near the leg's kinematic singularity (upper segment and
strut in line) the rate rolling needs grows without bound: starting such a leg "turning as
rolling needs" puts hundreds of joules into its rotor that no motor gave it. A real leg
meets the ground with an impact instead, and this module computes it.

The lower arc is massless and joined to the upper segment by a finite spring, so it can pass
no impulsive moment: a contact impulse must act along the strut from the contact C to the
spring pivot S, and it reaches the upper segment at S. Per leg that is one scalar impulse
lambda_i >= 0 along n_i = (S - C)/|S - C|, and one velocity constraint: rolling needs the
pivot's velocity along the strut to vanish, ``n_i . v_S = 0`` (the arc, free to turn, takes
any velocity across it). With q_dot = (vx, vz, pitch rate, three leg rates) and the model's
mass matrix M (body mass and pitch inertia, each leg's inertia on its absolute angle, each
rotor's on the angle relative to the body), the plastic impact is

    M (q_dot+ - q_dot-) = G^T lambda,   G_i q_dot+ = 0 for the legs that take an impulse,
    lambda_i >= 0, and a leg without impulse does not approach: G_i q_dot+ >= 0,

a linear complementarity problem with a positive-definite G M^-1 G^T, so it has one
solution, found by trying the 2^3 sets of impacting legs. The energy it takes out,
1/2 (q_dot- - q_dot+)^T M (q_dot- - q_dot+), is reported (Kelvin's theorem: a plastic impact
loses exactly that). An impulse along the strut can only stick if the strut lies inside the
friction cone, |n_x| <= mu n_z; a leg whose strut is outside it cannot take one (its arc
slides in freely) and meets the ground by the sliding contact law alone.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hexleap.model.stance_dynamics import (
    K_FRICTION,
    K_GEOM,
    K_HIPX,
    K_HIPZ,
    K_LEG_INERTIA,
    K_MASS,
    K_PITCH_INERTIA,
    K_ROTOR_INERTIA,
    LEG_RATE,
    OUT_BETA,
    OUT_GAMMA,
    PITCH,
    PITCH_RATE,
    VX,
    VZ,
    _rot,
    _rot_d,
)

N_QDOT = 6
"""(vx, vz, pitch rate, hind, middle, front leg rate)."""
SINGULAR_DET = 1e-12
"""Relative determinant below which a set of struts' G M^-1 G^T counts as singular."""
APPROACH_TOL = 1e-12
"""[m/s] A pivot moving toward its contact slower than this along the strut is not
approaching (round-off); so is a leg that leaves a solution with this much penetration."""


@njit(cache=True)
def mass_matrix(C, M):
    """The model's mass matrix on q_dot into ``M`` (6 x 6): kinetic energy 1/2 m v^2 +
    1/2 I w^2 + sum_i (1/2 J_l beta_dot_i^2 + 1/2 J_m (beta_dot_i - w)^2)."""
    jl = C[K_LEG_INERTIA]
    jm = C[K_ROTOR_INERTIA]
    M[:, :] = 0.0
    M[0, 0] = C[K_MASS]
    M[1, 1] = C[K_MASS]
    M[2, 2] = C[K_PITCH_INERTIA] + 3.0 * jm
    for i in range(3):
        M[3 + i, 3 + i] = jl + jm
        M[2, 3 + i] = -jm
        M[3 + i, 2] = -jm


@njit(cache=True)
def strut_geometry(C, y, out, i):
    """Leg i's strut at state y (rolling on its heel, the angles in ``out``): the unit
    direction n = (S - C)/|S - C| and the pivot velocity's derivatives by the pitch rate (dp)
    and by the leg rate (ds). Returns (nx, nz, dpx, dpz, dsx, dsz)."""
    r = C[K_GEOM]
    g1, g2, g3, g4 = C[K_GEOM + 1], C[K_GEOM + 2], C[K_GEOM + 3], C[K_GEOM + 4]
    cp, sp = math.cos(y[PITCH]), math.sin(y[PITCH])
    dpx, dpz = _rot_d(cp, sp, C[K_HIPX + i], C[K_HIPZ])
    cb, sb = math.cos(out[i, OUT_BETA]), math.sin(out[i, OUT_BETA])
    dsx, dsz = _rot_d(cb, sb, g1, g2)         # d(S - H)/d beta
    gamma = out[i, OUT_GAMMA]
    ax, az = _rot(math.cos(gamma), math.sin(gamma), g3, g4)
    csx, csz = ax, az - r                     # C - S (on the heel: toe = 0)
    norm = math.hypot(csx, csz)
    return -csx / norm, -csz / norm, dpx, dpz, dsx, dsz


@njit(cache=True)
def impact_rows(C, y, out, G, eligible):
    """Constraint rows G (3 x 6: G_i q_dot = the pivot's speed along leg i's strut, > 0
    moving away from the contact) and whether each leg's strut lies in the friction cone
    (``eligible``)."""
    mu = C[K_FRICTION]
    for i in range(3):
        nx, nz, dpx, dpz, dsx, dsz = strut_geometry(C, y, out, i)
        G[i, :] = 0.0
        G[i, 0] = nx
        G[i, 1] = nz
        G[i, 2] = nx * dpx + nz * dpz
        G[i, 3 + i] = nx * dsx + nz * dsz
        eligible[i] = nz > 0.0 and abs(nx) <= mu * nz


@njit(cache=True)
def touchdown_impact(C, y, out, impulse):
    """Apply the plastic touch-down impact to y's body and leg rates (in place).

    ``out`` holds each leg's rolling angles at touch-down (from ``stance_rhs``). Fills
    ``impulse[i]`` (lambda_i [N s] along leg i's strut, 0: no impact) and returns the kinetic
    energy the impact takes out [J], >= 0; -1 if no set of impacting legs is consistent
    (not expected: the problem is a P-matrix LCP)."""
    M = np.zeros((N_QDOT, N_QDOT))
    mass_matrix(C, M)
    Minv = np.linalg.inv(M)
    G = np.zeros((3, N_QDOT))
    eligible = np.zeros(3, dtype=np.bool_)
    impact_rows(C, y, out, G, eligible)
    q = np.zeros(N_QDOT)
    q[0], q[1], q[2] = y[VX], y[VZ], y[PITCH_RATE]
    for i in range(3):
        q[3 + i] = y[LEG_RATE + i]
    approach = G @ q
    for i in range(3):
        impulse[i] = 0.0
    best = np.zeros(N_QDOT)
    found = False
    for subset in range(8):
        legs = np.zeros(3, dtype=np.int64)
        n_legs = 0
        ok = True
        for i in range(3):
            if subset & (1 << i):
                legs[n_legs] = i
                n_legs += 1
                if not eligible[i] or approach[i] >= -APPROACH_TOL:
                    ok = False
        if not ok:
            continue
        lam = np.zeros(3)
        qplus = q.copy()
        if n_legs > 0:
            Gs = np.zeros((n_legs, N_QDOT))
            for a in range(n_legs):
                Gs[a, :] = G[legs[a], :]
            A = Gs @ Minv @ Gs.T
            if abs(np.linalg.det(A)) < SINGULAR_DET * A.max() ** n_legs:
                continue  # dependent struts (a leg at its kinematic singularity): not this set
            ls = np.linalg.solve(A, -(Gs @ q))
            for a in range(n_legs):
                if ls[a] < 0.0:
                    ok = False
                lam[legs[a]] = ls[a]
            if not ok:
                continue
            qplus = q + Minv @ (Gs.T @ ls)
        after = G @ qplus
        for i in range(3):
            if eligible[i] and lam[i] == 0.0 and after[i] < -APPROACH_TOL:
                ok = False
        if ok:
            best = qplus
            for i in range(3):
                impulse[i] = lam[i]
            found = True
            break
    if not found:
        return -1.0
    dq = q - best
    lost = 0.5 * dq @ (M @ dq)
    y[VX], y[VZ], y[PITCH_RATE] = best[0], best[1], best[2]
    for i in range(3):
        y[LEG_RATE + i] = best[3 + i]
    return lost


__all__ = ["touchdown_impact", "mass_matrix", "impact_rows", "strut_geometry"]
