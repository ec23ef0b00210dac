"""Geometry and mass of the half-circular leg, cut into rigid pieces.

The geometry is :class:`hexleap.model.leg.LegGeometry`'s, read from it rather than restated:
leg frame with the hip at the origin, x forward, z up, leg pointing straight down at leg angle
0; the circle of radius ``r`` is centred ``e = r - r_s`` below the hip; the physical rim is the
half circle of rim angles ``theta`` in [0, pi] (``LegGeometry.rim_point``: 0 = toe, growing
toward the back and the top); the R-SLIP pivot S is ``LegGeometry.spring_point``. MuJoCo's
hinge about +y has the model's sign (a positive angle swings a down-pointing leg backward).

A leg is a list of :class:`RimPiece`, ordered from the hip. Piece 0 turns with the hip joint;
piece k >= 1 hangs from piece k-1 on a hinge at its ``origin``:

* ``rigid``: one piece, the whole rim;
* ``rslip``: piece 0 is the model's rigid upper link (hip -> S, no rim of its own: a small hub
  mass), piece 1 the whole rim, hinged at S with the model's K_t -- the model's own leg;
* ``flexible``: ``n`` equal rim pieces of pi/n from the top down to the toe, piece 0 clamped to
  the hub, joined by ``n - 1`` flexure hinges on the rim (a discretised bending strip).

Each rim piece is a closed ring-sector mesh (the tread strip: outer radius r, radial thickness
``rim_thickness``, lateral ``width``). MuJoCo collides a mesh by its convex hull; against a flat
floor or plate that is the same outer arc, sampled every half degree, so
the leg rolls as a circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry
from hexleap.params import RobotParams

_MESH_STEP_RAD = math.radians(0.5)
"""Angular spacing of the mesh's rim samples (0.5 deg: the contact point is within 0.3 mm
of the true circle's, which the plate test near the R-SLIP pivot line needs)."""
HUB_MASS_FRACTION = 0.02
"""rslip only: share of the leg mass on the rigid upper link (the hub); the rest is the rim."""


@dataclass(frozen=True)
class RimPiece:
    index: int
    theta_lo: float
    """Rim angle of the toe-side end [rad]."""
    theta_hi: float
    """Rim angle of the hip-side end [rad] (equal to theta_lo: no rim, a bare link)."""
    origin: tuple[float, float]
    """Leg-frame (x, z) of the piece's frame: the hip for piece 0, else its hinge."""

    @property
    def span(self) -> float:
        return self.theta_hi - self.theta_lo


@dataclass(frozen=True)
class MassProps:
    mass: float
    com: tuple[float, float, float]
    fullinertia: tuple[float, float, float, float, float, float]
    """About the COM, in the piece frame: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""


@dataclass(frozen=True)
class LegShape:
    """Leg geometry (metres, radians) from a parameter set: the model's plus the strip's."""

    geometry: LegGeometry
    thickness: float
    width: float
    mass: float

    @classmethod
    def from_params(cls, p: RobotParams) -> "LegShape":
        if p.leg.rim_thickness >= p.leg.radius:
            raise HexleapError(f"[leg] rim_thickness = {p.leg.rim_thickness} must be smaller "
                               f"than [leg] radius = {p.leg.radius}")
        return cls(LegGeometry.from_params(p), p.leg.rim_thickness, p.leg.width, p.leg.mass)

    @property
    def radius(self) -> float:
        return self.geometry.radius

    @property
    def hip_to_centre(self) -> float:
        return self.geometry.hip_to_centre

    # -- layout ----------------------------------------------------------------------------
    def pieces(self, variant: str, flex_segments: int = 6) -> list[RimPiece]:
        if variant == "rigid":
            return [RimPiece(0, 0.0, math.pi, (0.0, 0.0))]
        if variant == "rslip":
            return [RimPiece(0, math.pi, math.pi, (0.0, 0.0)),
                    RimPiece(1, 0.0, math.pi, tuple(self.geometry.spring_point))]
        if variant == "flexible":
            if flex_segments < 5:
                raise HexleapError(f"flexible leg needs >= 5 pieces, got {flex_segments}")
            cuts = [math.pi * (flex_segments - k) / flex_segments
                    for k in range(flex_segments + 1)]
            return [RimPiece(k, cuts[k + 1], cuts[k],
                             (0.0, 0.0) if k == 0 else self.rim_point(cuts[k]))
                    for k in range(flex_segments)]
        raise HexleapError(f"unknown leg variant {variant!r}")

    def rim_point(self, theta: float, rho: float | None = None) -> tuple[float, float]:
        """(x, z) of the rim at angle theta and radius rho (default: outer), leg frame."""
        x, z = self.geometry.rim_point(theta)
        if rho is None:
            return x, z
        s = rho / self.radius
        oz = -self.hip_to_centre
        return s * x, oz + s * (z - oz)

    def outward(self, theta: float) -> np.ndarray:
        """Unit outward normal of the rim at theta (3-vector, leg frame)."""
        x, z = self.rim_point(theta)
        n = np.array([x, 0.0, z + self.hip_to_centre])
        return n / np.linalg.norm(n)

    # -- mesh ------------------------------------------------------------------------------
    def mesh_intervals(self, piece: RimPiece) -> int:
        """Equal arc intervals of the piece's mesh (its rim sampled every 0.5 deg or finer,
        ends included)."""
        return max(2, math.ceil(piece.span / _MESH_STEP_RAD))

    def mesh(self, piece: RimPiece) -> tuple[np.ndarray, np.ndarray]:
        """Closed ring-sector mesh of the piece, in its frame: (vertices (n,3), faces (m,3))."""
        n = self.mesh_intervals(piece)
        th = np.linspace(piece.theta_lo, piece.theta_hi, n + 1)
        ox, oz = piece.origin
        r_out, r_in, hw = self.radius, self.radius - self.thickness, self.width / 2
        verts = []
        for t in th:
            for rho in (r_out, r_in):
                x, z = self.rim_point(float(t), rho)
                for y in (hw, -hw):
                    verts.append((x - ox, y, z - oz))
        v = np.array(verts)

        def idx(i, ring, side):  # ring 0 outer / 1 inner, side 0 +y / 1 -y
            return 4 * i + 2 * ring + side

        faces = []

        def quad(a, b, c, d, outward):
            for tri in ((a, b, c), (a, c, d)):
                p0, p1, p2 = v[list(tri)]
                nrm = np.cross(p1 - p0, p2 - p0)
                faces.append(tri if nrm @ outward >= 0 else (tri[0], tri[2], tri[1]))

        if piece.span <= 0:
            raise HexleapError("a bare link has no rim mesh")
        for i in range(n):
            radial = self.outward(0.5 * (th[i] + th[i + 1]))
            quad(idx(i, 0, 0), idx(i + 1, 0, 0), idx(i + 1, 0, 1), idx(i, 0, 1), radial)
            quad(idx(i, 1, 0), idx(i + 1, 1, 0), idx(i + 1, 1, 1), idx(i, 1, 1), -radial)
            quad(idx(i, 0, 0), idx(i + 1, 0, 0), idx(i + 1, 1, 0), idx(i, 1, 0),
                 np.array([0.0, 1.0, 0.0]))
            quad(idx(i, 0, 1), idx(i + 1, 0, 1), idx(i + 1, 1, 1), idx(i, 1, 1),
                 np.array([0.0, -1.0, 0.0]))
        for i, sign in ((0, -1.0), (n, 1.0)):
            a, b = self.rim_point(float(th[i]) - 1e-4), self.rim_point(float(th[i]) + 1e-4)
            tangent = sign * np.array([b[0] - a[0], 0.0, b[1] - a[1]])
            quad(idx(i, 0, 0), idx(i, 0, 1), idx(i, 1, 1), idx(i, 1, 0), tangent)
        return v, np.array(faces, dtype=int)

    # -- mass ------------------------------------------------------------------------------
    def mass_props(self, piece: RimPiece, variant_has_hub: bool = False) -> MassProps:
        """Mass, COM and inertia of a piece: a uniform tread strip, the leg's mass shared by
        rim angle; a bare link (rslip upper link) is a small hub mass at the hip."""
        hub = self.mass * HUB_MASS_FRACTION
        if piece.span <= 0:
            i = hub * 0.012 ** 2 / 2
            return MassProps(hub, (0.0, 0.0, 0.0), (i, i, i, 0.0, 0.0, 0.0))
        mass = self.mass * piece.span / math.pi
        if variant_has_hub:
            mass -= hub * piece.span / math.pi
        n_t, n_r = 181, 5
        th = np.linspace(piece.theta_lo, piece.theta_hi, 2 * n_t + 1)[1::2]
        r_in = self.radius - self.thickness
        rho = r_in + self.thickness * (np.arange(n_r) + 0.5) / n_r
        T, R = np.meshgrid(th, rho, indexing="ij")
        w = R / R.sum()  # area element rho drho dtheta, uniform grid
        ox, oz = piece.origin
        px = np.array([[self.rim_point(float(t), float(r))[0] for r in rho] for t in th])
        pz = np.array([[self.rim_point(float(t), float(r))[1] for r in rho] for t in th])
        x, z = px - ox, pz - oz
        cx, cz = float((w * x).sum()), float((w * z).sum())
        dx, dz = x - cx, z - cz
        y2 = self.width ** 2 / 12
        ixx = mass * float((w * (dz ** 2)).sum() + y2)
        iyy = mass * float((w * (dx ** 2 + dz ** 2)).sum())
        izz = mass * float((w * (dx ** 2)).sum() + y2)
        ixz = -mass * float((w * dx * dz).sum())
        return MassProps(mass, (cx, 0.0, cz), (ixx, iyy, izz, 0.0, ixz, 0.0))

    def piece_mass_props(self, pieces: list[RimPiece]) -> list[MassProps]:
        """Mass properties of every piece of one leg (they sum to the leg's mass)."""
        has_hub = any(pc.span <= 0 for pc in pieces)
        return [self.mass_props(pc, has_hub) for pc in pieces]


def leg_mass_props_at_hip(shape: LegShape, pieces: list[RimPiece]) -> tuple[float, np.ndarray,
                                                                               np.ndarray]:
    """Whole leg at rest (leg angle 0): mass, COM (3,) and inertia about the COM (3,3),
    in the leg frame (origin at the hip)."""
    total = 0.0
    first = np.zeros(3)
    second = np.zeros((3, 3))
    for pc, mp in zip(pieces, shape.piece_mass_props(pieces)):
        ox, oz = pc.origin
        c = np.array(mp.com) + np.array([ox, 0.0, oz])
        ixx, iyy, izz, ixy, ixz, iyz = mp.fullinertia
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        total += mp.mass
        first += mp.mass * c
        second += inertia + mp.mass * (c @ c * np.eye(3) - np.outer(c, c))
    com = first / total
    about_com = second - total * (com @ com * np.eye(3) - np.outer(com, com))
    return total, com, about_com


def mesh_obj(vertices: np.ndarray, faces: np.ndarray, comment: str) -> str:
    """Wavefront OBJ text of a triangle mesh (vertices to 9 significant digits, 1-based
    faces): the file format of ``models/assets/``."""
    lines = [f"# {comment}"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"
