"""The tree's rigid-body dynamics in the plane, compiled: kinematics, mass matrix, bias forces,
the tree-sparse factorisation and solves.

Planar spatial algebra in world axes about the chassis origin (a translating reference point,
so that numbers stay small wherever the robot is): a motion is (omega, v_x, v_z) with v the
velocity of the body point at the reference, a force is (n, F_x, F_z) with n its moment about
the reference (about +y). A point r of a body turning at omega moves at v + omega (r_z, -r_x).
A hinge at p has the motion axis (1, -p_z, p_x); the chassis' x and z slides (1, 0) and (0, 1).
The roll (:mod:`~hexleap.model.sagittal.structure`) lifts leg l's subtree along the world z by
P_l = y_l phi: its axis on that subtree is the slide (0, 0, y_l), and the pitch turns that
subtree about its lifted origin (0, P_l): the axis (1, -P_l, 0). The roll's and the pitch's
rows sum over the legs (the left legs' sums and the right legs' added last, so that two sides
alike cancel exactly).

* :func:`kinematics`: each body's angle, joint origin, angular velocity, origin velocity and
  velocity-product acceleration, and its centre of mass (parents before children).
* :func:`mass_matrix`: the composite-rigid-body algorithm, O(n x depth), into the packed rows
  of the tree-sparse mass matrix (MuJoCo's layout: a dof, then its ancestors), armature added.
* :func:`bias_forces`: gravity and the velocity-product forces by one leaf-to-root pass
  (recursive Newton-Euler with zero joint acceleration); no gyroscopic term in the plane.
* :func:`factor` / :func:`solve`: M = L' D L without fill-in on the tree (MuJoCo's
  ``mj_factorI`` / ``mj_solveLD``), O(n x depth).

``bs`` is the per-body state array (columns ``S_*``); positions are relative to the chassis
origin, world axes.
"""

from __future__ import annotations

import math

from numba import njit

from hexleap.model.sagittal.structure import (B_CX, B_CZ, B_DOF, B_INERTIA, B_JX, B_JZ, B_LIFT,
                                              B_MASS, B_PARENT, B_Y, D_ARMATURE, D_BODY,
                                              D_KIND, D_MADR, D_NANC, D_PARENT, HINGE, ROLL,
                                              SLIDE_X)

(S_ANG, S_COS, S_SIN, S_OX, S_OZ, S_W, S_VX, S_VZ, S_AX, S_AZ, S_CX, S_CZ, S_LIFT) = range(13)
N_S = 13
"""Body state columns: angle, its cos and sin, joint origin (x, z), angular velocity, origin
velocity (x, z), origin velocity-product acceleration (x, z), centre of mass (x, z), and for a
leg's first piece the roll's lift P_l of its leg (0 for every other body)."""


@njit(cache=True)
def kinematics(body_f, body_i, q, qd, bs):
    """Fill ``bs`` for the state (q, qd)."""
    nb = body_f.shape[0]
    for b in range(nb):
        p = body_i[b, B_PARENT]
        lift = 0.0
        if p < 0:
            a = q[2]
            ox = 0.0
            oz = 0.0
            w = qd[2]
            vx = qd[0]
            vz = qd[1]
            ax = 0.0
            az = 0.0
        else:
            cp = bs[p, S_COS]
            sp = bs[p, S_SIN]
            jx = body_f[b, B_JX]
            jz = body_f[b, B_JZ]
            dx = cp * jx + sp * jz
            dz = -sp * jx + cp * jz
            ox = bs[p, S_OX] + dx
            oz = bs[p, S_OZ] + dz
            wp = bs[p, S_W]
            d = body_i[b, B_DOF]
            a = bs[p, S_ANG] + q[d]
            w = wp + qd[d]
            vx = bs[p, S_VX] + wp * dz
            vz = bs[p, S_VZ] - wp * dx
            ax = bs[p, S_AX] - wp * wp * dx
            az = bs[p, S_AZ] - wp * wp * dz
            r = body_i[b, B_LIFT]
            if r >= 0:  # the roll's lift of this leg, along the world z
                y = body_f[b, B_Y]
                lift = y * q[r]
                oz += lift
                vz += y * qd[r]
        c = math.cos(a)
        s = math.sin(a)
        lx = body_f[b, B_CX]
        lz = body_f[b, B_CZ]
        bs[b, S_ANG] = a
        bs[b, S_COS] = c
        bs[b, S_SIN] = s
        bs[b, S_OX] = ox
        bs[b, S_OZ] = oz
        bs[b, S_W] = w
        bs[b, S_VX] = vx
        bs[b, S_VZ] = vz
        bs[b, S_AX] = ax
        bs[b, S_AZ] = az
        bs[b, S_CX] = ox + c * lx + s * lz
        bs[b, S_CZ] = oz - s * lx + c * lz
        bs[b, S_LIFT] = lift


@njit(cache=True)
def _axis_dot(kind, px, pz, fn, fx, fz):
    """A dof's motion axis (hinge at (px, pz), or a slide) dotted with a force (n, F)."""
    if kind == HINGE:
        return fn - pz * fx + px * fz
    if kind == SLIDE_X:
        return fx
    return fz


@njit(cache=True)
def _leg_sums(body_f, body_i, bs, comp):
    """Sums over the legs' subtrees (composites ``comp``; the left legs', then the right
    legs'): sum -y_l m_l x_l and sum y_l m_l (the roll's unit motion times the composite
    inertia: (n, F_x, F_z) = (that, 0, this)), sum y_l^2 m_l, and the pitch's per-leg parts
    sum P_l m_l z_l, sum P_l m_l and sum P_l^2 m_l."""
    n0 = z0 = yy0 = pz0 = pm0 = pp0 = 0.0  # left
    n1 = z1 = yy1 = pz1 = pm1 = pp1 = 0.0  # right
    for b in range(body_f.shape[0]):
        if body_i[b, B_LIFT] < 0:
            continue
        y = body_f[b, B_Y]
        m = comp[b, 0]
        lift = bs[b, S_LIFT]
        if y >= 0.0:
            n0 -= y * comp[b, 1]
            z0 += y * m
            yy0 += y * y * m
            pz0 += lift * comp[b, 2]
            pm0 += lift * m
            pp0 += lift * lift * m
        else:
            n1 -= y * comp[b, 1]
            z1 += y * m
            yy1 += y * y * m
            pz1 += lift * comp[b, 2]
            pm1 += lift * m
            pp1 += lift * lift * m
    return n0 + n1, z0 + z1, yy0 + yy1, pz0 + pz1, pm0 + pm1, pp0 + pp1


@njit(cache=True)
def _leg_lift(body_i, bs, b):
    """The roll's lift P_l of body b's leg (0 for the chassis)."""
    while b > 0 and body_i[b, B_LIFT] < 0:
        b = body_i[b, B_PARENT]
    return bs[b, S_LIFT]


@njit(cache=True)
def mass_matrix(body_f, body_i, dof_f, dof_i, bs, comp, M):
    """The joint-space inertia (armature included) into the packed rows ``M``; ``comp``
    (nb, 4) is work space: each subtree's mass, first moments and second moment about the
    reference."""
    nb = body_f.shape[0]
    for b in range(nb):
        m = body_f[b, B_MASS]
        cx = bs[b, S_CX]
        cz = bs[b, S_CZ]
        comp[b, 0] = m
        comp[b, 1] = m * cx
        comp[b, 2] = m * cz
        comp[b, 3] = body_f[b, B_INERTIA] + m * (cx * cx + cz * cz)
    for b in range(nb - 1, 0, -1):
        p = body_i[b, B_PARENT]
        for k in range(4):
            comp[p, k] += comp[b, k]
    nv = dof_i.shape[0]
    rolls = nv > 3 and dof_i[3, D_KIND] == ROLL
    rn = rz = ryy = ppz = ppm = ppp = 0.0
    if rolls:
        rn, rz, ryy, ppz, ppm, ppp = _leg_sums(body_f, body_i, bs, comp)
    for i in range(nv):
        b = dof_i[i, D_BODY]
        mt = comp[b, 0]
        mx = comp[b, 1]
        mz = comp[b, 2]
        jj = comp[b, 3]
        kind = dof_i[i, D_KIND]
        adr = dof_i[i, D_MADR]
        if kind == ROLL:  # with its ancestors pitch, z, x
            M[adr] = ryy + dof_f[i, D_ARMATURE]
            M[adr + 1] = rn
            M[adr + 2] = rz
            M[adr + 3] = 0.0
            continue
        if rolls and kind == HINGE and b == 0:
            # the pitch: the chassis about its origin, leg l's subtree about (0, P_l)
            M[adr] = jj - 2.0 * ppz + ppp + dof_f[i, D_ARMATURE]
            M[adr + 1] = -mx
            M[adr + 2] = mz - ppm
            continue
        if kind == HINGE:
            px = bs[b, S_OX]
            pz = bs[b, S_OZ]
            fn = jj - mz * pz - mx * px
            fx = mz - mt * pz
            fz = -mx + mt * px
        elif kind == SLIDE_X:
            fn = mz
            fx = mt
            fz = 0.0
        else:
            fn = -mx
            fx = 0.0
            fz = mt
        y = body_f[b, B_Y]
        lift = _leg_lift(body_i, bs, b) if rolls else 0.0
        j = i
        k = 0
        while j >= 0:
            bj = dof_i[j, D_BODY]
            kj = dof_i[j, D_KIND]
            if kj == ROLL:  # this leg's lift: y per unit roll along the world z
                M[adr + k] = y * fz
            elif kj == HINGE and bj == 0:  # the pitch, about this leg's lifted origin
                M[adr + k] = fn - lift * fx
            else:
                M[adr + k] = _axis_dot(kj, bs[bj, S_OX], bs[bj, S_OZ], fn, fx, fz)
            k += 1
            j = dof_i[j, D_PARENT]
        M[adr] += dof_f[i, D_ARMATURE]


@njit(cache=True)
def bias_forces(body_f, body_i, dof_i, bs, gravity, wrench, c):
    """Generalised bias ``c`` (gravity and velocity products: M qdd + c = tau); ``wrench``
    (nb, 3) is work space, each subtree's (n, F_x, F_z) about the reference."""
    nb = body_f.shape[0]
    for b in range(nb):
        m = body_f[b, B_MASS]
        w2 = bs[b, S_W] * bs[b, S_W]
        cx = bs[b, S_CX]
        cz = bs[b, S_CZ]
        fx = m * (bs[b, S_AX] - w2 * (cx - bs[b, S_OX]))
        fz = m * (bs[b, S_AZ] - w2 * (cz - bs[b, S_OZ]) + gravity)
        wrench[b, 0] = cz * fx - cx * fz
        wrench[b, 1] = fx
        wrench[b, 2] = fz
    for b in range(nb - 1, 0, -1):
        p = body_i[b, B_PARENT]
        wrench[p, 0] += wrench[b, 0]
        wrench[p, 1] += wrench[b, 1]
        wrench[p, 2] += wrench[b, 2]
    rolls = dof_i.shape[0] > 3 and dof_i[3, D_KIND] == ROLL
    for i in range(dof_i.shape[0]):
        b = dof_i[i, D_BODY]
        kind = dof_i[i, D_KIND]
        if kind == ROLL:
            c[i] = _wrench_sum(body_f, body_i, bs, wrench, True)
        else:
            c[i] = _axis_dot(kind, bs[b, S_OX], bs[b, S_OZ], wrench[b, 0], wrench[b, 1],
                             wrench[b, 2])
            if rolls and kind == HINGE and b == 0:  # leg l's subtree about (0, P_l)
                c[i] -= _wrench_sum(body_f, body_i, bs, wrench, False)


@njit(cache=True)
def _wrench_sum(body_f, body_i, bs, wrench, roll):
    """Over the legs' subtree wrenches (the left legs' sum, then the right legs'): the roll's
    axis, sum y_l F_z,l (``roll``), or the pitch's per-leg part, sum P_l F_x,l."""
    left = 0.0
    right = 0.0
    for b in range(body_f.shape[0]):
        if body_i[b, B_LIFT] < 0:
            continue
        y = body_f[b, B_Y]
        v = y * wrench[b, 2] if roll else bs[b, S_LIFT] * wrench[b, 1]
        if y >= 0.0:
            left += v
        else:
            right += v
    return left + right


@njit(cache=True)
def factor(dof_i, M, L, dinv):
    """L' D L of the packed ``M`` into ``L`` (same layout, unit diagonal implied; the
    diagonal entries hold D) and ``dinv`` = 1 / D."""
    n = M.shape[0]
    for k in range(n):
        L[k] = M[k]
    nv = dof_i.shape[0]
    for k in range(nv - 1, -1, -1):
        adr_kk = dof_i[k, D_MADR]
        diag = L[adr_kk]
        i = dof_i[k, D_PARENT]
        adr_ki = adr_kk + 1
        while i >= 0:
            tmp = L[adr_ki] / diag
            adr_i = dof_i[i, D_MADR]
            for t in range(dof_i[i, D_NANC]):
                L[adr_i + t] -= tmp * L[adr_ki + t]
            L[adr_ki] = tmp
            i = dof_i[i, D_PARENT]
            adr_ki += 1
    for k in range(nv):
        dinv[k] = 1.0 / L[dof_i[k, D_MADR]]


@njit(cache=True)
def solve(dof_i, L, dinv, x):
    """x <- M^-1 x with M = L' D L from :func:`factor`."""
    nv = dof_i.shape[0]
    for i in range(nv - 1, -1, -1):
        xi = x[i]
        if xi != 0.0:
            adr = dof_i[i, D_MADR]
            j = dof_i[i, D_PARENT]
            t = 1
            while j >= 0:
                x[j] -= L[adr + t] * xi
                t += 1
                j = dof_i[j, D_PARENT]
    for i in range(nv):
        x[i] *= dinv[i]
    for i in range(nv):
        adr = dof_i[i, D_MADR]
        j = dof_i[i, D_PARENT]
        t = 1
        acc = x[i]
        while j >= 0:
            acc -= L[adr + t] * x[j]
            t += 1
            j = dof_i[j, D_PARENT]
        x[i] = acc


@njit(cache=True)
def multiply(dof_i, M, x, out):
    """out <- M x for the packed symmetric ``M`` (tests and energies)."""
    nv = dof_i.shape[0]
    for i in range(nv):
        out[i] = 0.0
    for i in range(nv):
        adr = dof_i[i, D_MADR]
        out[i] += M[adr] * x[i]
        j = dof_i[i, D_PARENT]
        t = 1
        while j >= 0:
            out[i] += M[adr + t] * x[j]
            out[j] += M[adr + t] * x[i]
            t += 1
            j = dof_i[j, D_PARENT]


@njit(cache=True)
def com_state(body_f, bs):
    """Whole-robot centre of mass (x, z) relative to the chassis origin and its velocity."""
    nb = body_f.shape[0]
    mt = 0.0
    cx = 0.0
    cz = 0.0
    vx = 0.0
    vz = 0.0
    for b in range(nb):
        m = body_f[b, B_MASS]
        px = bs[b, S_CX]
        pz = bs[b, S_CZ]
        w = bs[b, S_W]
        mt += m
        cx += m * px
        cz += m * pz
        vx += m * (bs[b, S_VX] + w * (pz - bs[b, S_OZ]))
        vz += m * (bs[b, S_VZ] - w * (px - bs[b, S_OX]))
    return cx / mt, cz / mt, vx / mt, vz / mt


__all__ = ["kinematics", "mass_matrix", "bias_forces", "factor", "solve", "multiply",
           "com_state", "N_S"]
