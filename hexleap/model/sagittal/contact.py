"""Contacts as the MuJoCo robot has them, in the plane: geometry, soft-constraint parameters and
the contact solve, compiled.

**Geometry.** MuJoCo collides a rim piece by its mesh's convex hull: in the plane the outer arc
(radius r, sampled at the mesh's vertices every 0.5 deg) and the two inner-radius end vertices.
On the floor (z = 0) a piece touches, as the robot's ``mjc_PlaneConvex`` does, at its lowest
mesh vertex and at the lower of that vertex's two neighbours along the rim when it is below the
floor too, each under both edges of the tread; the shell box at its lowest corners
(``mjc_PlaneBox``: corners below the floor and below the box's centre, at most four MuJoCo
contacts). Against an obstacle box (a hurdle standing on the floor) every piece and the shell
touch at their deepest point along the separating direction of least penetration: the exact
planar signed distance of the hull (the true arc), by support functions over the candidate
directions of every feature pair (face normals of either shape, vertex-vertex and
corner-to-arc-centre directions), which also gives the clearance (smallest distance to the
obstacle) when apart. The contact point is midway between the surfaces, as MuJoCo's.

**Across the robot** (``[sagittal] roll``): every contact has a lateral place y, which a roll
phi lifts by y phi (along the world z). A piece's vertex touches under each edge of its
tread (y_leg +- width/2: ``contacts_per_piece`` places evenly across the tread), each edge its
own contact at its own depth, as the robot's plane-mesh collision finds them; the shell at its
own corners (+-length/2, +-width/2, +-thickness/2: ``mjc_PlaneBox``'s order and its cap of
four); against the obstacle (across the whole runway) a piece's or the shell's deeper side.
Without roll every contact is at y = 0 and stands for the co-located ones (below).

**Soft constraints** (MuJoCo's ``mj_makeImpedance``): impedance ``imp`` from ``solimp`` at the
penetration, reference acceleration ``a_ref = -b v - k imp dist`` on the normal row and
``-b v`` on the friction row, ``b = 2 / (dmax tc)``, ``k = 1 / (dmax tc dr)^2``, and the
regulariser ``R = (1 - imp) / imp * diagApprox`` (the bodies' ``invweight0``, MuJoCo's
approximate diagonal), ``R_t = R_n / impratio``. A planar contact that stands for n co-located
MuJoCo contacts (``[sagittal] contacts_per_piece``; a lumped pair doubles it) has R / n and
carries their summed force: n equal rows give exactly that.

**The solve** is MuJoCo's dual: minimise 1/2 f'(A + R) f + f'(a0 - a_ref) over the friction
cone |f_t| <= mu f_n, A = J M^-1 J' and a0 = J M^-1 qfrc_smooth (no J-dot term, as MuJoCo's
contacts). In the plane the elliptic cone is a wedge, so the problem is a small convex QP,
solved exactly by active-set steps: from the contacts' states of the last step (stick, slide
either way, off), each step solves the free directions (one Cholesky solve), checks every
optimality condition and moves each contact that fails one to the state it asks for, until
none does (one step for most contact steps of a leap, rarely more than three). Where they
cycle, projected block Gauss-Seidel sweeps give new states to start from.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hexleap.model.sagittal.dynamics import S_ANG, S_COS, S_OX, S_OZ, S_SIN
from hexleap.model.sagittal.structure import (
    B_ARC_HI, B_ARC_LO, B_ARC_X, B_ARC_Z, B_BOUND_R, B_BOUND_X, B_BOUND_Z, B_DIAG_FLOOR,
    B_DIAG_OBSTACLE, B_DOF, B_EDGE_NORMAL, B_HAS_ARC, B_LEG, B_MESH_N, B_VERTEX, B_Y, D_BODY,
    D_KIND, D_MADR, D_PARENT, HINGE, K_DAMPRATIO, K_DMAX, K_DMIN, K_IMPRATIO, K_LATERAL,
    K_MIDPOINT, K_POWER, K_RADIUS, K_ROLL_DOF, K_SHELL, K_SHELL_DIAG_FLOOR,
    K_SHELL_HALF_LENGTH, K_SHELL_HALF_THICKNESS, K_SHELL_HALF_WIDTH, K_TIMECONST,
    K_TREAD_HALF_WIDTH, K_WIDTH, ROLL, SLIDE_X)

MJ_MINVAL = 1e-15
"""MuJoCo's ``mjMINVAL``: the floor of a regulariser or a denominator."""
MJ_MAX_BOX_CONTACTS = 4
"""``mjc_PlaneBox`` returns at most this many corners."""

# --- contact columns (con_f floats, con_i ints) -----------------------------------------
C_PX, C_PZ, C_NX, C_NZ, C_DIST, C_DIAG, C_PY = range(7)
N_CF = 7
"""C_PY: the contact's lateral place (its roll lever; 0 without roll)."""
C_BODY, C_KEY, C_KIND, C_LEG = range(4)
N_CI = 4
FLOOR_PIECE, FLOOR_SHELL, OBSTACLE_PIECE, OBSTACLE_SHELL = range(4)
"""Contact kinds: a rim piece or a shell corner on the floor, a piece or the shell on the
obstacle."""

# --- obstacle array ----------------------------------------------------------------------
O_ON, O_X0, O_X1, O_TOP = range(4)
N_O = 4
"""The obstacle box in world x, z: present (1/0), near face, far face, top (bottom on the
floor)."""


def contact_capacity(nb: int, lateral: int = 0) -> int:
    """Most contacts one state can have: two floor contacts per body (each at ``lateral``
    places across its tread with roll), four shell corners, one obstacle contact per body."""
    return (2 * max(lateral, 1) + 1) * nb + MJ_MAX_BOX_CONTACTS


@njit(cache=True)
def _corner_keys(lateral):
    """Warm-start slots of the shell's corners: all eight with roll, four without."""
    return 8 if lateral > 0 else 4


def warm_keys(nb: int, lateral: int = 0) -> int:
    """Warm-start slots: a body b's floor contacts at (2 e + s) nb + b (its vertex s = 0, 1
    at its tread place e), shell corner k at 2 L nb + k (L = max(lateral, 1); k < 8 with
    roll, 4 without), the obstacle contact of body b after them."""
    return 2 * max(lateral, 1) * nb + _corner_keys(lateral) + nb


@njit(cache=True)
def impedance(consts, dist):
    """MuJoCo's ``getimpedance`` at signed distance ``dist`` (margin 0)."""
    dmin = consts[K_DMIN]
    dmax = consts[K_DMAX]
    width = consts[K_WIDTH]
    if dmin == dmax or width <= MJ_MINVAL:
        return 0.5 * (dmin + dmax)
    x = abs(dist) / width
    if x >= 1.0:
        return dmax
    if x <= 0.0:
        return dmin
    mid = consts[K_MIDPOINT]
    pw = consts[K_POWER]
    if pw == 1.0:
        y = x
    elif x <= mid:
        y = x ** pw / mid ** (pw - 1.0)
    else:
        y = 1.0 - (1.0 - x) ** pw / (1.0 - mid) ** (pw - 1.0)
    return dmin + y * (dmax - dmin)


# --- support functions -------------------------------------------------------------------
@njit(cache=True)
def piece_support(body_f, b, c, s, ox, oz, r, dx, dz):
    """Support of body b's hull along the world direction (dx, dz): (max of d . x, the
    point x). The body frame: origin (ox, oz), angle with cos c, sin s."""
    dlx = c * dx - s * dz
    dlz = s * dx + c * dz
    best = -1e300
    px = 0.0
    pz = 0.0
    lo = body_f[b, B_ARC_LO]
    hi = body_f[b, B_ARC_HI]
    th = math.atan2(-dlx, -dlz)
    th = lo + ((th - lo + math.pi) % (2.0 * math.pi)) - math.pi
    if th < lo:
        th += 2.0 * math.pi
    if th <= hi:
        px = body_f[b, B_ARC_X] + r * dlx
        pz = body_f[b, B_ARC_Z] + r * dlz
        best = dlx * px + dlz * pz
    for k in range(4):
        vx = body_f[b, B_VERTEX + 2 * k]
        vz = body_f[b, B_VERTEX + 2 * k + 1]
        v = dlx * vx + dlz * vz
        if v > best:
            best = v
            px = vx
            pz = vz
    wx = ox + c * px + s * pz
    wz = oz - s * px + c * pz
    return best + dx * ox + dz * oz, wx, wz


@njit(cache=True)
def box_support(cx, cz, ex, ez, hl, ht, dx, dz):
    """Support of a box along (dx, dz): (max of d . x, the point x). The box: centre (cx,
    cz), unit x axis (ex, ez) (its z axis (-ez, ex)), half length hl, half thickness ht."""
    ux = ex
    uz = ez
    wx = -ez
    wz = ex
    a = dx * ux + dz * uz
    bb = dx * wx + dz * wz
    sa = 1.0 if a >= 0.0 else -1.0
    sb = 1.0 if bb >= 0.0 else -1.0
    px = cx + sa * hl * ux + sb * ht * wx
    pz = cz + sa * hl * uz + sb * ht * wz
    return dx * px + dz * pz, px, pz


@njit(cache=True)
def _rect_min(obst, rx, rz, dx, dz):
    """min over the obstacle box (shifted by (-rx, -rz): relative coordinates) of d . x."""
    cx = 0.5 * (obst[O_X0] + obst[O_X1]) - rx
    cz = 0.5 * obst[O_TOP] - rz
    return dx * cx + dz * cz - abs(dx) * 0.5 * (obst[O_X1] - obst[O_X0]) \
        - abs(dz) * 0.5 * obst[O_TOP]


@njit(cache=True)
def _rect_corner(obst, rx, rz, k):
    x = (obst[O_X0] if k & 1 == 0 else obst[O_X1]) - rx
    z = (0.0 if k & 2 == 0 else obst[O_TOP]) - rz
    return x, z


@njit(cache=True)
def _circle_gap(obst, rx, rz, cx, cz):
    """Distance from the point (cx, cz) (relative) to the obstacle box (0 inside)."""
    x = cx + rx
    z = cz + rz
    gx = max(obst[O_X0] - x, 0.0, x - obst[O_X1])
    gz = max(-z, 0.0, z - obst[O_TOP])
    return math.sqrt(gx * gx + gz * gz)


@njit(cache=True)
def _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, dx, dz, shell, best):
    """Separation along the unit direction (dx, dz) (robot -> obstacle); best = (sep, nx,
    nz, px, pz) is replaced when larger."""
    if shell:
        h, px, pz = box_support(ox, oz, c, -s, hl, ht, dx, dz)
    else:
        h, px, pz = piece_support(body_f, b, c, s, ox, oz, r, dx, dz)
    sep = _rect_min(obst, rx, rz, dx, dz) - h
    if sep > best[0]:
        best[0] = sep
        best[1] = dx
        best[2] = dz
        best[3] = px
        best[4] = pz


@njit(cache=True)
def _try_points(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, ax, az, shell, best):
    """The direction from the robot point (ax, az) to each obstacle corner."""
    for k in range(4):
        qx, qz = _rect_corner(obst, rx, rz, k)
        dx = qx - ax
        dz = qz - az
        n = math.sqrt(dx * dx + dz * dz)
        if n > 1e-12:
            _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, dx / n, dz / n,
                     shell, best)


@njit(cache=True)
def signed_distance(obst, rx, rz, body_f, b, bs, r, hl, ht, shell, best):
    """Signed distance of body b's hull (or the shell, ``shell`` true) to the obstacle box:
    best[0] (negative: penetration), along best[1:3] (robot -> obstacle), robot support
    point best[3:5] (relative coordinates; (rx, rz) is the chassis origin)."""
    c = bs[b, S_COS]
    s = bs[b, S_SIN]
    ox = bs[b, S_OX]
    oz = bs[b, S_OZ]
    best[0] = -1e300
    # the obstacle's face normals
    _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, 1.0, 0.0, shell, best)
    _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, -1.0, 0.0, shell, best)
    _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, 0.0, 1.0, shell, best)
    _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, 0.0, -1.0, shell, best)
    if shell:
        # the shell's face normals, then its corners against the obstacle's
        for k in range(4):
            ux = c if k < 2 else s
            uz = -s if k < 2 else c
            sg = 1.0 if k % 2 == 0 else -1.0
            _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, sg * ux, sg * uz,
                     shell, best)
        for k in range(4):
            sx = hl if k & 1 else -hl
            sz = ht if k & 2 else -ht
            ax = ox + c * sx + s * sz
            az = oz - s * sx + c * sz
            _try_points(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, ax, az, shell, best)
        return
    # the hull's straight edges
    for k in range(3):
        nx = body_f[b, B_EDGE_NORMAL + 2 * k]
        nz = body_f[b, B_EDGE_NORMAL + 2 * k + 1]
        _try_dir(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, c * nx + s * nz,
                 -s * nx + c * nz, shell, best)
    # its vertices and its arc's centre against the obstacle's corners
    for k in range(5):
        if k < 4:
            lx = body_f[b, B_VERTEX + 2 * k]
            lz = body_f[b, B_VERTEX + 2 * k + 1]
        else:
            lx = body_f[b, B_ARC_X]
            lz = body_f[b, B_ARC_Z]
        ax = ox + c * lx + s * lz
        az = oz - s * lx + c * lz
        _try_points(obst, rx, rz, body_f, b, c, s, ox, oz, r, hl, ht, ax, az, shell, best)


# --- contact detection -------------------------------------------------------------------
@njit(cache=True)
def _rim_vertex_z(body_f, b, c, s, oz, r, theta):
    """World height of the outer rim point at rim angle theta of body b, and its x (local
    frame origin at 0)."""
    lx = body_f[b, B_ARC_X] - r * math.sin(theta)
    lz = body_f[b, B_ARC_Z] - r * math.cos(theta)
    return oz - s * lx + c * lz, c * lx + s * lz


@njit(cache=True)
def _tread_offset(consts, e, lateral):
    """Place e of ``lateral`` across a tread, from its centre line [m]."""
    if lateral <= 1:
        return 0.0
    return consts[K_TREAD_HALF_WIDTH] * (2.0 * e / (lateral - 1) - 1.0)


@njit(cache=True)
def _floor_vertices(body_f, body_i, consts, b, bs, c, s, oz, r, phi, con_f, con_i, n, nb):
    """Body b's floor contacts, as MuJoCo's plane-mesh collision finds them on the robot's
    mesh (the rim sampled at B_MESH_N equal intervals): its lowest hull vertex and, when that
    is on the outer rim, the lower of its two neighbours along the rim if it is below the
    floor too. Without roll each stands for the tread's two edges (``contacts_per_piece``);
    with roll (``phi``) each is one contact at each place across the tread, lifted by its
    offset from the centre line times phi."""
    lo = body_f[b, B_ARC_LO]
    hi = body_f[b, B_ARC_HI]
    m = body_f[b, B_MESH_N]
    dth = (hi - lo) / m
    # the rim's lowest point, as a rim angle: -angle, wrapped to within pi of the piece
    th = -bs[b, S_ANG]
    th = lo + ((th - lo + math.pi) % (2.0 * math.pi)) - math.pi
    mid = 0.5 * (lo + hi)
    if th < mid - math.pi:
        th += 2.0 * math.pi
    k = min(max(round((th - lo) / dth), 0.0), m)
    zo, xo = _rim_vertex_z(body_f, b, c, s, oz, r, lo + k * dth)
    best_z = zo
    best_x = xo
    outer = True
    for v in range(2, 4):  # the inner rim's end vertices
        lx = body_f[b, B_VERTEX + 2 * v]
        lz = body_f[b, B_VERTEX + 2 * v + 1]
        z = oz - s * lx + c * lz
        if z < best_z:
            best_z = z
            best_x = c * lx + s * lz
            outer = False
    lateral = int(consts[K_LATERAL])
    lift = abs(phi) * consts[K_TREAD_HALF_WIDTH] if lateral > 1 else 0.0
    if best_z - lift >= 0.0:
        return n
    ox = bs[b, S_OX]
    rz = oz - bs[b, S_OZ]
    leg = body_i[b, B_LEG]
    z2 = 1.0
    x2 = 0.0
    if outer:
        for kk in (k - 1.0, k + 1.0):
            if 0.0 <= kk <= m:
                z, x = _rim_vertex_z(body_f, b, c, s, oz, r, lo + kk * dth)
                if z < z2:
                    z2 = z
                    x2 = x
    if lateral == 0:
        n = _add(con_f, con_i, n, b, ox + best_x, best_z - 0.5 * best_z - rz, 0.0, 1.0,
                 best_z, body_f[b, B_DIAG_FLOOR], b, FLOOR_PIECE, leg, 0.0)
        if z2 < 0.0:
            n = _add(con_f, con_i, n, b, ox + x2, z2 - 0.5 * z2 - rz, 0.0, 1.0, z2,
                     body_f[b, B_DIAG_FLOOR], nb + b, FLOOR_PIECE, leg, 0.0)
        return n
    y0 = body_f[b, B_Y]
    diag = body_f[b, B_DIAG_OBSTACLE]  # one MuJoCo contact each
    for e in range(lateral):
        off = _tread_offset(consts, e, lateral)
        dz = off * phi
        d1 = best_z + dz
        if d1 < 0.0:
            n = _add(con_f, con_i, n, b, ox + best_x, d1 - 0.5 * d1 - rz, 0.0, 1.0, d1,
                     diag, 2 * e * nb + b, FLOOR_PIECE, leg, y0 + off)
        d2 = z2 + dz
        if outer and d2 < 0.0:
            n = _add(con_f, con_i, n, b, ox + x2, d2 - 0.5 * d2 - rz, 0.0, 1.0, d2,
                     diag, (2 * e + 1) * nb + b, FLOOR_PIECE, leg, y0 + off)
    return n


@njit(cache=True)
def _add(con_f, con_i, n, b, px, pz, nx, nz, dist, diag, key, kind, leg, py):
    con_f[n, C_PY] = py
    con_f[n, C_PX] = px
    con_f[n, C_PZ] = pz
    con_f[n, C_NX] = nx
    con_f[n, C_NZ] = nz
    con_f[n, C_DIST] = dist
    con_f[n, C_DIAG] = diag
    con_i[n, C_BODY] = b
    con_i[n, C_KEY] = key
    con_i[n, C_KIND] = kind
    con_i[n, C_LEG] = leg
    return n + 1


@njit(cache=True)
def detect(body_f, body_i, consts, bs, rx, rz, phi, obst, contacts_per_corner, con_f,
           con_i, best, clearance):
    """Every contact of the state (bodies' frames in ``bs``; chassis origin (rx, rz) in the
    world; roll ``phi``, 0 without) into ``con_f``/``con_i``; returns their number.
    ``clearance[0]`` is lowered to the smallest robot-obstacle signed distance found (bodies
    whose bounding circle cannot beat it are skipped)."""
    nb = body_f.shape[0]
    r = consts[K_RADIUS]
    lateral = int(consts[K_LATERAL])
    tread_lift = abs(phi) * consts[K_TREAD_HALF_WIDTH]
    n = 0
    for b in range(nb):
        if body_i[b, B_HAS_ARC] == 0:
            continue
        c = bs[b, S_COS]
        s = bs[b, S_SIN]
        bx = body_f[b, B_BOUND_X]
        bz = body_f[b, B_BOUND_Z]
        oz = rz + bs[b, S_OZ]
        if oz - s * bx + c * bz - body_f[b, B_BOUND_R] - tread_lift >= 0.0:
            continue
        n = _floor_vertices(body_f, body_i, consts, b, bs, c, s, oz, r, phi, con_f, con_i, n,
                            nb)
    shell = consts[K_SHELL] > 0.0
    hl = consts[K_SHELL_HALF_LENGTH]
    ht = consts[K_SHELL_HALF_THICKNESS]
    hw = consts[K_SHELL_HALF_WIDTH]
    corner0 = 2 * max(lateral, 1) * nb
    if shell:
        c = bs[0, S_COS]
        s = bs[0, S_SIN]
        found = 0
        if lateral == 0:
            for k in range(4):
                sx = hl if k & 1 else -hl
                sz = ht if k & 2 else -ht
                lz = -s * sx + c * sz  # height of the corner above the box's centre
                dist = rz + lz
                if dist < 0.0 and lz <= 0.0 and \
                        found + contacts_per_corner <= MJ_MAX_BOX_CONTACTS:
                    n = _add(con_f, con_i, n, 0, c * sx + s * sz, lz - 0.5 * dist, 0.0, 1.0,
                             dist, consts[K_SHELL_DIAG_FLOOR], corner0 + k, FLOOR_SHELL, -1,
                             0.0)
                    found += contacts_per_corner
        else:
            for k in range(8):  # mjc_PlaneBox's order: x, then y, then z
                sx = hl if k & 1 else -hl
                sy = hw if k & 2 else -hw
                sz = ht if k & 4 else -ht
                lz = -s * sx + c * sz + sy * phi
                dist = rz + lz
                if dist < 0.0 and lz <= 0.0 and found < MJ_MAX_BOX_CONTACTS:
                    n = _add(con_f, con_i, n, 0, c * sx + s * sz, lz - 0.5 * dist, 0.0, 1.0,
                             dist, body_f[0, B_DIAG_OBSTACLE], corner0 + k, FLOOR_SHELL, -1,
                             sy)
                    found += 1
    if obst[O_ON] > 0.0:
        obstacle0 = corner0 + _corner_keys(lateral)
        for b in range(nb):
            is_shell = b == 0
            if lateral == 0:
                off_lo = 0.0
                off_hi = 0.0
            elif is_shell:
                off_lo = -hw
                off_hi = hw
            else:
                off_lo = _tread_offset(consts, 0, lateral)
                off_hi = _tread_offset(consts, lateral - 1, lateral)
            margin = max(abs(off_lo), abs(off_hi)) * abs(phi)
            if is_shell:
                if not shell:
                    continue
                gap = _circle_gap(obst, rx, rz, bs[0, S_OX], bs[0, S_OZ]) - body_f[0, B_BOUND_R]
            else:
                if body_i[b, B_HAS_ARC] == 0:
                    continue
                c = bs[b, S_COS]
                s = bs[b, S_SIN]
                bx = body_f[b, B_BOUND_X]
                bz = body_f[b, B_BOUND_Z]
                gap = _circle_gap(obst, rx, rz, bs[b, S_OX] + c * bx + s * bz,
                                  bs[b, S_OZ] - s * bx + c * bz) - body_f[b, B_BOUND_R]
            gap -= margin
            if gap >= clearance[0] and gap >= 0.0:
                continue
            # the body's deeper side (a side lifted by off phi is the body with the obstacle
            # lowered as much)
            signed_distance(obst, rx, rz + off_lo * phi, body_f, b, bs, r, hl, ht, is_shell,
                            best)
            off = off_lo
            if off_hi != off_lo:
                d_lo = best[0]
                n1, n2, p1, p2 = best[1], best[2], best[3], best[4]
                signed_distance(obst, rx, rz + off_hi * phi, body_f, b, bs, r, hl, ht,
                                is_shell, best)
                off = off_hi
                if d_lo <= best[0]:
                    best[0], best[1], best[2], best[3], best[4] = d_lo, n1, n2, p1, p2
                    off = off_lo
            dist = best[0]
            if dist < clearance[0]:
                clearance[0] = dist
            if dist < 0.0 and obst[O_ON] < 1.5:  # 2: a ghost, measured, not touched
                nx = best[1]
                nz = best[2]
                n = _add(con_f, con_i, n, b, best[3] + 0.5 * dist * nx,
                         best[4] + off * phi + 0.5 * dist * nz, -nx, -nz, dist,
                         body_f[b, B_DIAG_OBSTACLE], obstacle0 + b,
                         OBSTACLE_SHELL if is_shell else OBSTACLE_PIECE,
                         -1 if is_shell else body_i[b, B_LEG], body_f[b, B_Y] + off)
    return n


# --- the constraint rows ---------------------------------------------------------------------
@njit(cache=True)
def jacobian_rows(body_i, dof_i, bs, L, dinv, con_f, con_i, nc, path, npath, rowj, rowy,
                  phi):
    """Per contact c: its body's dof path (leaf to root) in ``path[c]`` (``npath[c]``
    long); rows 2c (normal) and 2c + 1 (tangent t = (n_z, -n_x)) of J along the path in
    ``rowj``, and of Y = J L^-1 (M = L' D L) in ``rowy``. With roll ``phi`` a contact at
    lateral place y is lifted by y phi: the roll moves it at (0, y), the pitch turns it about
    (0, y phi)."""
    for c in range(nc):
        b = con_i[c, C_BODY]
        px = con_f[c, C_PX]
        pz = con_f[c, C_PZ]
        nx = con_f[c, C_NX]
        nz = con_f[c, C_NZ]
        tx = nz
        tz = -nx
        j = body_i[b, B_DOF]
        k = 0
        while j >= 0:
            path[c, k] = j
            kind = dof_i[j, D_KIND]
            if kind == HINGE:
                bj = dof_i[j, D_BODY]
                if bj == 0:  # the pitch, about the chassis origin lifted with the point
                    ux = pz - con_f[c, C_PY] * phi
                    uz = -px
                else:
                    ux = pz - bs[bj, S_OZ]
                    uz = -(px - bs[bj, S_OX])
            elif kind == ROLL:  # the point's lift y per unit roll
                ux = 0.0
                uz = con_f[c, C_PY]
            elif kind == SLIDE_X:
                ux = 1.0
                uz = 0.0
            else:
                ux = 0.0
                uz = 1.0
            rowj[2 * c, k] = nx * ux + nz * uz
            rowj[2 * c + 1, k] = tx * ux + tz * uz
            k += 1
            j = dof_i[j, D_PARENT]
        npath[c] = k
        for row in range(2 * c, 2 * c + 2):
            for t in range(k):
                rowy[row, t] = rowj[row, t]
            for t in range(k):
                yi = rowy[row, t]
                if yi != 0.0:
                    adr = dof_i[path[c, t], D_MADR]
                    for u in range(1, k - t):
                        rowy[row, t + u] -= L[adr + u] * yi


@njit(cache=True)
def row_dot(path, npath, rowj, c, row, x):
    """J[row] . x (row of contact c)."""
    acc = 0.0
    for t in range(npath[c]):
        acc += rowj[row, t] * x[path[c, t]]
    return acc


@njit(cache=True)
def delassus(con_i, nc, path, npath, rowy, dinv, A, nroot):
    """A = J M^-1 J' = Y D^-1 Y' over the shared root-side part of the rows' paths (the
    ``nroot`` chassis dofs for two legs or a leg and the shell)."""
    for c1 in range(nc):
        n1 = npath[c1]
        leg1 = con_i[c1, C_LEG]
        for c2 in range(c1, nc):
            n2 = npath[c2]
            common = min(n1, n2) if con_i[c2, C_LEG] == leg1 else nroot
            for r1 in range(2):
                i = 2 * c1 + r1
                for r2 in range(2):
                    j = 2 * c2 + r2
                    if j < i:
                        continue
                    acc = 0.0
                    for s in range(common):
                        acc += rowy[i, n1 - 1 - s] * rowy[j, n2 - 1 - s] \
                            * dinv[path[c1, n1 - 1 - s]]
                    A[i, j] = acc
                    A[j, i] = acc


@njit(cache=True)
def reference(consts, con_f, nc, vel, aref, rdiag):
    """MuJoCo's a_ref and R of every row (``vel`` = J qd)."""
    tc = consts[K_TIMECONST]
    dr = consts[K_DAMPRATIO]
    dmax = consts[K_DMAX]
    kk = 1.0 / max(MJ_MINVAL, dmax * dmax * tc * tc * dr * dr)
    bb = 2.0 / max(MJ_MINVAL, dmax * tc)
    for c in range(nc):
        dist = con_f[c, C_DIST]
        imp = impedance(consts, dist)
        aref[2 * c] = -bb * vel[2 * c] - kk * imp * dist
        aref[2 * c + 1] = -bb * vel[2 * c + 1]
        rr = max(MJ_MINVAL, (1.0 - imp) * con_f[c, C_DIAG] / imp)
        rdiag[2 * c] = rr
        rdiag[2 * c + 1] = rr / max(MJ_MINVAL, consts[K_IMPRATIO])


# --- the dual problem ---------------------------------------------------------------------
OFF, STICK, SLIDE_POS, SLIDE_NEG = 0, 1, 2, 3
"""A contact's state in the active set: no force, sticking (both rows free), sliding with
f_t = +mu f_n or -mu f_n."""
ACTIVE_SET_TOLERANCE = 1e-9
"""Relative slack of the active-set step's optimality checks (round-off of the solve)."""
MAX_PIVOTS = 12
"""Most active-set steps per attempt (a step moves every contact that violates an
optimality condition; they rarely need more than three)."""


@njit(cache=True)
def _block(H, r, f, i0, mu):
    """The best force of one contact given the others (r: the residual without its own
    block's contribution): unconstrained 2 x 2 solve, else the nearer cone edge or zero."""
    b00 = H[i0, i0]
    b01 = H[i0, i0 + 1]
    b11 = H[i0 + 1, i0 + 1]
    g0 = r[0]
    g1 = r[1]
    det = b00 * b11 - b01 * b01
    fn = (-b11 * g0 + b01 * g1) / det
    ft = (b01 * g0 - b00 * g1) / det
    if fn >= 0.0 and abs(ft) <= mu * fn:
        return fn, ft
    best = 0.0
    bfn = 0.0
    bft = 0.0
    for sg in (-1.0, 1.0):
        d1 = sg * mu
        dbd = b00 + 2.0 * b01 * d1 + b11 * d1 * d1
        dg = g0 + d1 * g1
        lam = -dg / dbd
        if lam > 0.0:
            obj = 0.5 * lam * lam * dbd + lam * dg
            if obj < best:
                best = obj
                bfn = lam
                bft = lam * d1
    return bfn, bft


@njit(cache=True)
def gauss_seidel(H, g, mu, nc, f, res, sweeps, tol):
    """Projected block Gauss-Seidel from ``f``; ``res`` (2nc) is work space. Returns the
    sweeps done."""
    n = 2 * nc
    for i in range(n):
        acc = g[i]
        for j in range(n):
            acc += H[i, j] * f[j]
        res[i] = acc
    own = np.empty(2)
    for it in range(sweeps):
        change = 0.0
        fmax = 0.0
        for c in range(nc):
            i0 = 2 * c
            f0 = f[i0]
            f1 = f[i0 + 1]
            own[0] = res[i0] - H[i0, i0] * f0 - H[i0, i0 + 1] * f1
            own[1] = res[i0 + 1] - H[i0 + 1, i0] * f0 - H[i0 + 1, i0 + 1] * f1
            fn, ft = _block(H, own, f, i0, mu)
            d0 = fn - f0
            d1 = ft - f1
            if d0 != 0.0 or d1 != 0.0:
                for i in range(n):
                    res[i] += H[i, i0] * d0 + H[i, i0 + 1] * d1
                f[i0] = fn
                f[i0 + 1] = ft
            change = max(change, abs(d0), abs(d1))
            fmax = max(fmax, abs(fn))
        if change <= tol * max(fmax, MJ_MINVAL):
            return it + 1
    return sweeps


@njit(cache=True)
def classify(f, mu, nc, state):
    """Each contact's active-set state from its force."""
    for c in range(nc):
        fn = f[2 * c]
        ft = f[2 * c + 1]
        if fn <= 0.0:
            state[c] = OFF
        elif abs(ft) >= mu * fn * (1.0 - ACTIVE_SET_TOLERANCE):
            state[c] = SLIDE_POS if ft > 0.0 else SLIDE_NEG
        else:
            state[c] = STICK


@njit(cache=True)
def reduced_solve(H, g, mu, nc, state, cand, Hr, gr, col_row, col_coef):
    """The optimum over the free directions of the active set ``state``, into ``cand``
    (one Cholesky solve); False if the reduced system is singular.

    The free directions: a sticking contact's two rows, a sliding one's e_n + coef e_t
    (coef = +-mu); column k of B is e_row + coef e_(row+1) (coef 0: e_row alone); the
    system B' H B u = -B' g."""
    n = 2 * nc
    k = 0
    for c in range(nc):
        st = state[c]
        if st == STICK:
            col_row[k] = 2 * c
            col_coef[k] = 0.0
            col_row[k + 1] = 2 * c + 1
            col_coef[k + 1] = 0.0
            k += 2
        elif st == SLIDE_POS or st == SLIDE_NEG:
            col_row[k] = 2 * c
            col_coef[k] = mu if st == SLIDE_POS else -mu
            k += 1
    for a in range(k):
        ra = col_row[a]
        ca = col_coef[a]
        ga = g[ra]
        if ca != 0.0:
            ga += ca * g[ra + 1]
        gr[a] = -ga
        for bcol in range(a + 1):
            rb = col_row[bcol]
            cb = col_coef[bcol]
            va = H[ra, rb]
            if cb != 0.0:
                va += cb * H[ra, rb + 1]
            if ca != 0.0:
                va += ca * H[ra + 1, rb]
                if cb != 0.0:
                    va += ca * cb * H[ra + 1, rb + 1]
            Hr[a, bcol] = va
    for j in range(k):  # Cholesky (lower, in place), then the two triangular solves
        sj = Hr[j, j]
        for t in range(j):
            sj -= Hr[j, t] * Hr[j, t]
        if sj <= 0.0:
            return False
        d = math.sqrt(sj)
        Hr[j, j] = d
        for i in range(j + 1, k):
            s2 = Hr[i, j]
            for t in range(j):
                s2 -= Hr[i, t] * Hr[j, t]
            Hr[i, j] = s2 / d
    for i in range(k):
        si = gr[i]
        for t in range(i):
            si -= Hr[i, t] * gr[t]
        gr[i] = si / Hr[i, i]
    for i in range(k - 1, -1, -1):
        si = gr[i]
        for t in range(i + 1, k):
            si -= Hr[t, i] * gr[t]
        gr[i] = si / Hr[i, i]
    for i in range(n):
        cand[i] = 0.0
    for a in range(k):
        ra = col_row[a]
        ca = col_coef[a]
        cand[ra] = gr[a]
        if ca != 0.0:
            cand[ra + 1] = ca * gr[a]
    return True


@njit(cache=True)
def pivot(H, g, mu, nc, state, cand, resid):
    """Check the candidate ``cand`` of the active set ``state`` against every optimality
    condition (feasibility; the multipliers' signs, from its residual r = H cand + g, into
    ``resid``) and move each contact that fails one to the state it asks for. Returns the
    number moved (0: ``cand`` is the optimum)."""
    n = 2 * nc
    fscale = MJ_MINVAL
    gscale = MJ_MINVAL
    for i in range(n):
        fscale = max(fscale, abs(cand[i]))
        gscale = max(gscale, abs(g[i]))
    hscale = MJ_MINVAL
    for i in range(n):
        acc = g[i]
        for j in range(n):
            acc += H[i, j] * cand[j]
            hscale = max(hscale, abs(H[i, j]))
        resid[i] = acc
    tol_f = ACTIVE_SET_TOLERANCE * fscale
    tol_r = ACTIVE_SET_TOLERANCE * (gscale + hscale * fscale)
    moved = 0
    own = np.empty(2)
    for c in range(nc):
        i0 = 2 * c
        fn = cand[i0]
        ft = cand[i0 + 1]
        rn = resid[i0]
        rt = resid[i0 + 1]
        st = state[c]
        new = st
        if st == STICK:
            if fn < -tol_f:
                new = OFF
            elif ft > mu * fn + tol_f:
                new = SLIDE_POS
            elif ft < -mu * fn - tol_f:
                new = SLIDE_NEG
        elif st == SLIDE_POS or st == SLIDE_NEG:
            if fn < -tol_f:
                new = OFF
            elif (rt > tol_r) if st == SLIDE_POS else (rt < -tol_r):
                new = STICK  # the friction's multiplier has the wrong sign
        elif rn < mu * abs(rt) - tol_r:
            # an idle contact that wants force: where its own best force lies
            own[0] = rn
            own[1] = rt
            bn, bt = _block(H, own, cand, i0, mu)
            if bn > 0.0:
                new = STICK if abs(bt) < mu * bn * (1.0 - ACTIVE_SET_TOLERANCE) else (
                    SLIDE_POS if bt > 0.0 else SLIDE_NEG)
        if new != st:
            state[c] = new
            moved += 1
    return moved


@njit(cache=True)
def solve_contacts(H, g, mu, nc, f, sweeps, tol, state, res, Hr, gr, col_row, col_coef):
    """The dual's optimum into ``f`` (warm start: ``f`` on entry). Active-set steps from
    the warm start's states (each contact that violates an optimality condition moved to the
    state it asks for) until one is optimal; where they cycle, Gauss-Seidel sweeps and the
    active-set steps again from the sweeps' states. Returns the active-set steps taken plus
    100 times the sweeps run; negative: the sweeps' forces kept, no active set verified."""
    n = 2 * nc
    cand = gr[n:]  # work space after the reduced system's right-hand side
    classify(f, mu, nc, state)
    steps = 0
    done = 0
    for attempt in range(2):
        for k in range(MAX_PIVOTS):
            steps += 1
            if not reduced_solve(H, g, mu, nc, state, cand, Hr, gr, col_row, col_coef):
                break
            if pivot(H, g, mu, nc, state, cand, res) == 0:
                for i in range(n):
                    f[i] = cand[i]
                return steps + 100 * done
        if attempt == 1:
            break
        done = gauss_seidel(H, g, mu, nc, f, res, sweeps, tol)
        classify(f, mu, nc, state)
    return -(steps + 100 * done)


# --- Python views (tests, diagnostics) ------------------------------------------------------
def contacts_at(model, state, obstacle=None) -> list[dict]:
    """The contacts of ``state`` (a :class:`~hexleap.model.sagittal.state.SagittalState`):
    body, kind, signed distance, point (world) and normal (on the robot), as the step sees
    them, against the floor and ``obstacle``
    (:class:`~hexleap.model.sagittal.simulate.Obstacle`, optional)."""
    from hexleap.model.sagittal.state import body_states

    q, qd = state.vectors(model)
    bs = body_states(model, q, qd)
    obst = obstacle.array() if obstacle is not None else np.zeros(N_O)
    lateral = int(model.consts[K_LATERAL])
    ncmax = contact_capacity(model.nb, lateral)
    con_f = np.zeros((ncmax, N_CF))
    con_i = np.zeros((ncmax, N_CI), dtype=np.int64)
    clearance = np.array([1e300])
    n = detect(model.body_f, model.body_i, model.consts, bs, q[0], q[1], roll_angle(model, q),
               obst, model.settings.contacts_per_piece, con_f, con_i, np.zeros(5), clearance)
    kinds = ("floor_piece", "floor_shell", "obstacle_piece", "obstacle_shell")
    return [{"body": int(con_i[c, C_BODY]), "kind": kinds[con_i[c, C_KIND]],
             "leg": int(con_i[c, C_LEG]), "dist": float(con_f[c, C_DIST]),
             "point": (float(q[0] + con_f[c, C_PX]), float(q[1] + con_f[c, C_PZ])),
             "y": float(con_f[c, C_PY]),
             "normal": (float(con_f[c, C_NX]), float(con_f[c, C_NZ]))} for c in range(n)]


def roll_angle(model, q) -> float:
    """The roll angle in q (0 for a model without roll)."""
    r = int(model.consts[K_ROLL_DOF])
    return float(q[r]) if r >= 0 else 0.0


def clearance_at(model, state, obstacle) -> float:
    """Smallest signed distance [m] of the robot (every rim piece, and the shell if it
    collides) to ``obstacle`` in ``state``, uncapped (the detection's own, every body
    measured: as a ghost obstacle's)."""
    from hexleap.model.sagittal.state import body_states

    q, qd = state.vectors(model)
    bs = body_states(model, q, qd)
    obst = obstacle.array()
    obst[O_ON] = 2.0  # measured, not touched
    lateral = int(model.consts[K_LATERAL])
    ncmax = contact_capacity(model.nb, lateral)
    clearance = np.array([math.inf])
    detect(model.body_f, model.body_i, model.consts, bs, q[0], q[1], roll_angle(model, q),
           obst, model.settings.contacts_per_piece, np.zeros((ncmax, N_CF)),
           np.zeros((ncmax, N_CI), dtype=np.int64), np.zeros(5), clearance)
    return float(clearance[0])
