"""The sagittal copy of the robot, packed for the compiled kernels.

:func:`build_model` turns the robot's parameter set and MuJoCo settings into a
:class:`SagittalModel`: a tree of planar rigid bodies with one degree of freedom each, the
chassis first (three: x, z, pitch; four with ``[sagittal] roll``: and roll), then per leg its
rim pieces from the hip
(:meth:`hexleap.robot.legs.LegShape.pieces`, the builder's own layout: ``flexible`` six pieces
on five flexure hinges, ``rslip`` a link and the rim on the torsion hinge, ``rigid`` one
piece), with their masses, centres and pitch inertias (:meth:`LegShape.piece_mass_props`), the
chassis' own inertial (:func:`hexleap.robot.builder.chassis_inertial`), the hinge stiffness
(:func:`hexleap.robot.flexure.rim_stiffness`) and damping (``[model] hinge_damping_time``),
the hip armature N_g^2 J_r, the motor of eq. (8) and the contact parameters of ``[model]``.
Nothing is restated: each number is read where the MuJoCo builder reads it.

Frames (:mod:`hexleap.model.leg`'s): x forward, z up, angles about +y, positive swinging a
down-pointing vector backward (pitch positive = head down). A body's frame has its origin at
its joint; body 0 (the chassis) has its origin at the chassis frame (the middle hips'
midpoint, the shell's centre). Left and right legs at the same x share the plane: each has its
own angle, rate and contacts.

**Roll** (small-angle): the body turns by phi about the forward axis through the chassis
origin, which lifts every point at lateral offset y by y phi (the lateral shift -z phi and the
terms of order phi^2 are left out: at the robot's few degrees they move a contact by a few
millimetres sideways and by well under a millimetre in height). The axis is held in the world
(the chassis' own forward axis at zero pitch; their rolls differ by 1 - cos(pitch), 1.5 % at
a stance's 10 degrees), which keeps the roll's angular momentum exact in free flight. Each leg
stays in its vertical plane at its hip's lateral offset
(:func:`hexleap.robot.builder.hip_positions`), so to the planar tree a roll lifts every leg's
subtree at its hip by y_leg phi: one more dof (``ROLL``, after pitch, the legs' parent) whose
motion on leg l's subtree is that lift, the pitch then turning the subtree about its lifted
origin, plus the rotational inertia no lift carries (``roll_inertia``: the whole robot's I_xx
about the forward axis with the legs straight down, from the builder's inertials, less the
legs' y^2 m). A contact at lateral place y has y n_z in the roll's Jacobian column.

Packed arrays (index constants ``B_*``, ``D_*``, ``K_*`` below):

* ``body_f`` (nb, N_BF) floats and ``body_i`` (nb, N_BI) ints per body;
* ``dof_f`` (nv, N_DF) and ``dof_i`` (nv, N_DI) per degree of freedom; ``dof_i[D_MADR]``
  addresses the dof's row of the tree-sparse mass matrix (itself, then its ancestors);
* ``leg_i`` (nlegs, N_LI) per model leg; ``consts`` (N_K) the scalars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.sagittal.settings import SagittalSettings
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import (CONTACT_DAMPRATIO, SOLIMP_MIDPOINT_POWER, chassis_inertial,
                                   hip_positions, robot_spec)
from hexleap.robot.config import ModelConfig
from hexleap.robot.flexure import rim_stiffness
from hexleap.robot.legs import LegShape

SIX_LEGS = C.LEGS
"""The six-leg model's legs, in the robot's order."""
PAIRS = ("front", "middle", "hind")
"""The lumped model's legs: each the pair (``front_left``, ``front_right``) etc."""
PAIR_LEGS = {pair: (f"{pair}_left", f"{pair}_right") for pair in PAIRS}

# --- dof kinds --------------------------------------------------------------------------
SLIDE_X, SLIDE_Z, HINGE, ROLL = 0, 1, 2, 3

# --- body_f columns -----------------------------------------------------------------------
(B_JX, B_JZ, B_MASS, B_CX, B_CZ, B_INERTIA, B_ARC_X, B_ARC_Z, B_ARC_LO, B_ARC_HI,
 B_BOUND_X, B_BOUND_Z, B_BOUND_R, B_DIAG_FLOOR, B_DIAG_OBSTACLE) = range(15)
B_VERTEX = 15
"""+ 2k, 2k + 1 (k = 0..3): the hull's corners in the body frame: outer rim at theta_lo, at
theta_hi, inner rim at theta_lo, at theta_hi."""
B_EDGE_NORMAL = 23
"""+ 2k, 2k + 1 (k = 0..2): outward unit normals of the hull's straight edges in the body
frame: the end at theta_lo, the end at theta_hi, the inner chord."""
B_MESH_N = 29
"""Equal arc intervals of the piece's mesh (the MuJoCo robot collides its vertices)."""
B_Y = 30
"""The body's lateral offset [m] (its leg's hip's; 0 for the chassis, and without roll): the
centre line of its tread, which a roll lifts by B_Y phi."""
N_BF = 31
# --- body_i columns -----------------------------------------------------------------------
B_PARENT, B_DOF, B_LEG, B_HAS_ARC, B_LIFT = range(5)
N_BI = 5
"""B_LIFT: the roll dof that lifts the body at its joint (a leg's first piece), else -1."""
# --- dof_f / dof_i columns ----------------------------------------------------------------
D_STIFFNESS, D_DAMPING, D_ARMATURE = range(3)
N_DF = 3
D_PARENT, D_BODY, D_KIND, D_MADR, D_NANC, D_LEG = range(6)
N_DI = 6
# --- leg_i columns ------------------------------------------------------------------------
L_HIP_DOF, L_FIRST_BODY, L_NBODY = range(3)
N_LI = 3
# --- consts -------------------------------------------------------------------------------
(K_RADIUS, K_RADIUS_IN, K_GRAVITY, K_TIMESTEP, K_TIMECONST, K_DAMPRATIO, K_DMIN, K_DMAX,
 K_WIDTH, K_MIDPOINT, K_POWER, K_IMPRATIO, K_TORQUE_PER_AMP, K_BACK_EMF, K_RESISTANCE,
 K_CURRENT_LIMIT, K_SUPPLY, K_MOTORS, K_SHELL, K_SHELL_HALF_LENGTH, K_SHELL_HALF_THICKNESS,
 K_SHELL_DIAG_FLOOR, K_SWEEPS, K_TOLERANCE, K_ROLL_DOF, K_ROOT_DOFS, K_LATERAL,
 K_TREAD_HALF_WIDTH, K_SHELL_HALF_WIDTH) = range(29)
N_K = 29
"""K_ROLL_DOF: the roll dof (-1: none); K_ROOT_DOFS: the chassis' dofs (3 or 4), which every
leg's dof path ends in; K_LATERAL: floor contacts across a tread with roll (0: without roll,
the planar contacts); the tread's and the shell's half widths."""



@dataclass(frozen=True, eq=False)
class SagittalModel:
    """The packed sagittal robot. The arrays are the kernels' (read-only by convention)."""

    params: RobotParams
    config: ModelConfig
    settings: SagittalSettings
    legs: tuple[str, ...]
    """The model's legs: :data:`SIX_LEGS`, or :data:`PAIRS` when lumped."""
    legs_per_model_leg: int
    nb: int
    nv: int
    body_f: np.ndarray
    body_i: np.ndarray
    dof_f: np.ndarray
    dof_i: np.ndarray
    leg_i: np.ndarray
    consts: np.ndarray
    n_mass: int
    """Stored entries of the tree-sparse mass matrix (sum of the dofs' ancestor counts)."""
    hip_dofs: np.ndarray
    rim_dofs: tuple[tuple[int, ...], ...]
    """Per leg: its rim hinges' dofs, hip to toe (empty for a rigid leg)."""
    body_names: tuple[str, ...] = field(default=())
    """The MuJoCo body each sagittal body copies (a left leg's for a lumped pair)."""
    roll_dof: int = -1
    """The roll's dof (3), or -1 when roll is held at zero (``[sagittal] roll = false``, or
    lumped pairs)."""

    @property
    def has_roll(self) -> bool:
        return self.roll_dof >= 0

    @property
    def roll_inertia(self) -> float:
        """The roll's own inertia [kg m^2] beside the legs' lifts (the armature of its dof;
        0 without roll)."""
        return float(self.dof_f[self.roll_dof, D_ARMATURE]) if self.has_roll else 0.0

    @property
    def nlegs(self) -> int:
        return len(self.legs)

    @property
    def layout(self) -> str:
        return self.config.leg_variant

    @property
    def mass(self) -> float:
        """The whole robot's mass [kg] (the parameter set's)."""
        return float(self.body_f[:, B_MASS].sum())

    def hinges_per_leg(self) -> int:
        return len(self.rim_dofs[0])

    def dense_mass(self, M: np.ndarray) -> np.ndarray:
        """The packed joint-space inertia ``M`` (rows along each dof's ancestors, as the
        dynamics fill it) as a dense symmetric nv x nv matrix: for inspection and checks."""
        out = np.zeros((self.nv, self.nv))
        for i in range(self.nv):
            adr, j, t = self.dof_i[i, D_MADR], i, 0
            while j >= 0:
                out[i, j] = out[j, i] = M[adr + t]
                t, j = t + 1, self.dof_i[j, D_PARENT]
        return out

    def with_settings(self, **changes) -> "SagittalModel":
        """The same robot with changed sagittal settings (rebuilt: variants change the tree)."""
        return build_model(self.params, self.config, replace(self.settings, **changes))


def _rim_local(shape: LegShape, theta: float, rho: float, origin) -> tuple[float, float]:
    x, z = shape.rim_point(theta, rho)
    return x - origin[0], z - origin[1]


@lru_cache(maxsize=8)
def _mujoco_facts(p: RobotParams, config: ModelConfig) -> tuple[dict[str, float], float]:
    """What MuJoCo derives from the robot: every body's ``body_invweight0`` (translational),
    by name, and the option ``impratio``; from the builder's robot compiled (a few ms; no
    scene needed, the floor is static)."""
    m = robot_spec(p, config).compile()
    return ({m.body(i).name: float(m.body_invweight0[i, 0]) for i in range(m.nbody)},
            float(m.opt.impratio))


def build_model(params: RobotParams, config: ModelConfig | None = None,
                settings: SagittalSettings | None = None) -> SagittalModel:
    """The sagittal model of the robot ``params`` as the builder makes it with ``config``."""
    config = config or ModelConfig()
    settings = settings or SagittalSettings()
    p = params
    shape = LegShape.from_params(p)
    pieces = shape.pieces(config.leg_variant, config.flex_segments)
    masses = shape.piece_mass_props(pieces)
    stiffness = rim_stiffness(p, config)
    if len(stiffness) != len(pieces) - 1:
        raise HexleapError(f"{config.leg_variant} leg: {len(pieces)} pieces but "
                           f"{len(stiffness)} hinge stiffnesses")
    m_body, c_body, i_body = chassis_inertial(p, shape, pieces)
    hips = hip_positions(p)
    invweight, impratio = _mujoco_facts(p, config)
    n_per = 2 if settings.lumped_pairs else 1
    roll = settings.roll and not settings.lumped_pairs
    legs = PAIRS if settings.lumped_pairs else SIX_LEGS
    robot_leg = {leg: (PAIR_LEGS[leg][0] if settings.lumped_pairs else leg) for leg in legs}
    cpp = settings.contacts_per_piece
    r_out, r_in = shape.radius, shape.radius - shape.thickness
    centre = (0.0, -shape.hip_to_centre)
    mot = p.motor

    bf, bi, names = [], [], []
    df, di = [], []

    def add_dof(parent, body, kind, k=0.0, c=0.0, arm=0.0, leg=-1):
        df.append((k, c, arm))
        di.append([parent, body, kind, 0, 0, leg])
        return len(di) - 1

    # chassis: three dofs on body 0
    row = np.zeros(N_BF)
    row[B_MASS] = m_body
    row[B_CX], row[B_CZ] = c_body[0], c_body[2]
    row[B_INERTIA] = i_body[1]
    row[B_BOUND_R] = math.hypot(p.body.length / 2, p.body.thickness / 2)
    row[B_DIAG_FLOOR] = invweight[C.CHASSIS] / cpp
    row[B_DIAG_OBSTACLE] = invweight[C.CHASSIS]
    bf.append(row)
    bi.append([-1, 3 if roll else 2, -1, 0, -1])
    names.append(C.CHASSIS)
    add_dof(-1, 0, SLIDE_X)
    add_dof(0, 0, SLIDE_Z)
    add_dof(1, 0, HINGE)
    root_dof = 2
    if roll:
        root_dof = add_dof(2, 0, ROLL)

    leg_i, hip_dofs, rim_dofs = [], [], []
    for li, leg in enumerate(legs):
        name = robot_leg[leg]
        first = len(bf)
        hinge_dofs = []
        prev_dof, prev_body, prev_origin = root_dof, 0, None
        for pc, mp in zip(pieces, masses):
            b = len(bf)
            row = np.zeros(N_BF)
            if pc.index == 0:
                row[B_JX], row[B_JZ] = hips[name][0], hips[name][2]
                dof = add_dof(prev_dof, b, HINGE, 0.0, n_per * config.hip_damping,
                              n_per * mot.rotor_inertia * mot.gear_ratio ** 2, li)
                hip_dofs.append(dof)
                body_name = C.leg_body(name)
            else:
                row[B_JX] = pc.origin[0] - prev_origin[0]
                row[B_JZ] = pc.origin[1] - prev_origin[1]
                k = n_per * float(stiffness[pc.index - 1])
                dof = add_dof(prev_dof, b, HINGE, k, k * config.hinge_damping_time, 0.0, li)
                hinge_dofs.append(dof)
                body_name = C.segment_body(name, pc.index)
            row[B_MASS] = n_per * mp.mass
            row[B_CX], row[B_CZ] = mp.com[0], mp.com[2]
            row[B_INERTIA] = n_per * mp.fullinertia[1]
            has_arc = pc.span > 0
            if has_arc:
                cx, cz = centre[0] - pc.origin[0], centre[1] - pc.origin[1]
                row[B_ARC_X], row[B_ARC_Z] = cx, cz
                row[B_ARC_LO], row[B_ARC_HI] = pc.theta_lo, pc.theta_hi
                th = np.linspace(pc.theta_lo, pc.theta_hi, 64)
                pts = [_rim_local(shape, float(t), r_out, pc.origin) for t in th]
                pts += [_rim_local(shape, t, r_in, pc.origin) for t in (pc.theta_lo,
                                                                          pc.theta_hi)]
                pts = np.array(pts)
                lo, hi = pts.min(axis=0), pts.max(axis=0)
                mid = 0.5 * (lo + hi)
                row[B_BOUND_X], row[B_BOUND_Z] = mid
                row[B_BOUND_R] = float(np.max(np.hypot(*(pts - mid).T))) * (1 + 1e-9) + 1e-9
                verts = [_rim_local(shape, pc.theta_lo, r_out, pc.origin),
                         _rim_local(shape, pc.theta_hi, r_out, pc.origin),
                         _rim_local(shape, pc.theta_lo, r_in, pc.origin),
                         _rim_local(shape, pc.theta_hi, r_in, pc.origin)]
                row[B_VERTEX:B_VERTEX + 8] = np.ravel(verts)
                lo_t, hi_t = pc.theta_lo, pc.theta_hi
                chord = np.subtract(verts[3], verts[2])
                n_chord = np.array([chord[1], -chord[0]]) / np.hypot(*chord)
                arc_mid = np.array(_rim_local(shape, 0.5 * (lo_t + hi_t), r_out, pc.origin))
                if n_chord @ (arc_mid - verts[2]) > 0:
                    n_chord = -n_chord
                row[B_MESH_N] = shape.mesh_intervals(pc)
                row[B_EDGE_NORMAL:B_EDGE_NORMAL + 6] = (
                    math.cos(lo_t), -math.sin(lo_t), -math.cos(hi_t), math.sin(hi_t), *n_chord)
            iw = invweight[body_name] / n_per
            row[B_DIAG_FLOOR] = iw / cpp
            row[B_DIAG_OBSTACLE] = iw
            row[B_Y] = hips[name][1] if roll else 0.0
            bf.append(row)
            bi.append([prev_body, dof, li, int(has_arc),
                       root_dof if roll and pc.index == 0 else -1])
            names.append(body_name)
            prev_dof, prev_body, prev_origin = dof, b, pc.origin
        leg_i.append([hip_dofs[-1], first, len(bf) - first])
        rim_dofs.append(tuple(hinge_dofs))

    dof_i = np.array(di, dtype=np.int64)
    nv = len(dof_i)
    # tree-sparse mass matrix rows: the dof, then its ancestors
    adr = 0
    for i in range(nv):
        n, j = 0, i
        while j >= 0:
            n += 1
            j = dof_i[j, D_PARENT]
        dof_i[i, D_MADR], dof_i[i, D_NANC] = adr, n
        adr += n

    consts = np.zeros(N_K)
    consts[K_RADIUS], consts[K_RADIUS_IN] = r_out, r_in
    consts[K_GRAVITY] = GRAVITY
    consts[K_TIMESTEP] = config.timestep
    # MuJoCo's refsafe: the time constant is at least two timesteps ([model] already asks it)
    consts[K_TIMECONST] = max(config.contact_timeconst, 2 * config.timestep)
    consts[K_DAMPRATIO] = CONTACT_DAMPRATIO
    dmin, dmax, width = config.contact_solimp
    consts[K_DMIN], consts[K_DMAX], consts[K_WIDTH] = dmin, dmax, width
    consts[K_MIDPOINT], consts[K_POWER] = SOLIMP_MIDPOINT_POWER
    consts[K_IMPRATIO] = impratio
    consts[K_TORQUE_PER_AMP] = mot.torque_constant * mot.gear_ratio * mot.gear_efficiency
    consts[K_BACK_EMF] = mot.back_emf_constant * mot.gear_ratio
    consts[K_RESISTANCE] = mot.resistance
    consts[K_CURRENT_LIMIT] = mot.current_limit
    consts[K_SUPPLY] = mot.voltage
    consts[K_MOTORS] = n_per
    consts[K_SHELL] = 1.0 if settings.shell_contact else 0.0
    consts[K_SHELL_HALF_LENGTH] = p.body.length / 2
    consts[K_SHELL_HALF_THICKNESS] = p.body.thickness / 2
    consts[K_SHELL_DIAG_FLOOR] = invweight[C.CHASSIS] / cpp
    consts[K_SWEEPS] = settings.contact_sweeps
    consts[K_TOLERANCE] = settings.contact_tolerance
    consts[K_ROLL_DOF] = root_dof if roll else -1
    consts[K_ROOT_DOFS] = root_dof + 1
    consts[K_LATERAL] = cpp if roll else 0
    consts[K_TREAD_HALF_WIDTH] = p.leg.width / 2
    consts[K_SHELL_HALF_WIDTH] = p.body.width / 2

    body_f = np.array(bf)
    dof_f = np.array(df, dtype=float)
    if roll:
        dof_f[root_dof, D_ARMATURE] = _roll_inertia(body_f, np.array(bi, dtype=np.int64),
                                                    i_body[0], c_body[1],
                                                    [mp.fullinertia[0] for mp in masses])

    return SagittalModel(
        params=p, config=config, settings=settings, legs=tuple(legs),
        legs_per_model_leg=n_per, nb=len(bf), nv=nv, body_f=body_f,
        body_i=np.array(bi, dtype=np.int64), dof_f=dof_f, dof_i=dof_i,
        leg_i=np.array(leg_i, dtype=np.int64), consts=consts, n_mass=adr,
        hip_dofs=np.array(hip_dofs, dtype=np.int64), rim_dofs=tuple(rim_dofs),
        body_names=tuple(names), roll_dof=root_dof if roll else -1)


def _roll_inertia(body_f, body_i, chassis_ixx: float, chassis_y: float,
                  piece_ixx: list[float]) -> float:
    """The roll's own inertia: the whole robot's I_xx about the forward axis through the
    chassis origin with the legs straight down (every body's own I_xx, as the builder gives
    it, and m (y^2 + z^2) of its centre), less what the legs' lifts carry (m y_leg^2).
    Constant: as the legs turn, their share of the robot's I_xx (m z^2, their pieces'
    orientation) changes by under 2 % of it (tests/model/sagittal/test_roll.py)."""
    nb = body_f.shape[0]
    cz = np.zeros(nb)  # centres' heights below the chassis origin, everything at q = 0
    oz = np.zeros(nb)
    for b in range(1, nb):
        oz[b] = oz[body_i[b, B_PARENT]] + body_f[b, B_JZ]
        cz[b] = oz[b] + body_f[b, B_CZ]
    cz[0] = body_f[0, B_CZ]
    m = body_f[:, B_MASS]
    npieces = len(piece_ixx)
    own = chassis_ixx + sum(piece_ixx[(b - 1) % npieces] for b in range(1, nb))
    return float(own + (m * cz * cz).sum() + m[0] * chassis_y ** 2)


__all__ = ["SagittalModel", "build_model", "SIX_LEGS", "PAIRS", "PAIR_LEGS"]
