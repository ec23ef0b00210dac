"""The paper's Fig. 9 leg test in MuJoCo: clamped legs pressed by frictionless plates.

Protocol (:mod:`hexleap.robot.plate_protocol`, the same as
:func:`hexleap.model.leg.frictionless_plate_force`): the hip is clamped, turned so that the
rim point at ``contact_deg`` from the toe faces straight down; a flat, frictionless plate below
it touches the unloaded rim there and is pushed up (toward the hip) by ``deflection``; the
plate's force is recorded.

The rig (:func:`plate_rig`) holds six clamped legs, one per contact point, built by the robot's
own :func:`hexleap.robot.builder.add_leg_chain`, each over its own plate on a vertical slide
joint driven by a stiff position actuator; gravity is off and the plate moves quasi-statically.
The plate's force is the sum of its contact normal forces; the leg's deflection is the plate's
travel minus the contact penetration, so the contact's own softness does not count as leg
compliance.

* ``rslip``: one hinge with the model's K_t at the model's spring point -- the rig must
  reproduce the model curve (a check of the builder's geometry and signs);
* ``flexible``: n - 1 flexure hinges, fitted by :mod:`hexleap.sim.leg_fit`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, frictionless_plate_force
from hexleap.params import RobotParams
from hexleap.robot.builder import add_defaults, add_leg_chain, add_rim_meshes
from hexleap.robot.config import ModelConfig
from hexleap.robot.flexure import rim_stiffness
from hexleap.robot.legs import LegShape
from hexleap.robot.plate_protocol import (
    CONTACTS_DEG,
    DEFLECTIONS_M,
    model_contact_angle,
)
from hexleap.sim.mujoco_checks import active_warnings

RSLIP_TOLERANCE = 0.05
"""Largest relative force error (vs the model, at each on-rim point) the ``rslip`` leg -- the
model's own mechanism -- must meet (it reaches ~2.5 %). The ``flexible`` leg cannot: a hinge
chain on the physical rim has no counterpart of the model's off-rim pivot, and its best fit
reaches ~38 % rms, ~75 % max (docs/robot.md); its test bound is
:data:`hexleap.sim.leg_fit.FLEXIBLE_RMS_BOUND`."""

_RIG_TIMESTEP = 0.0002
_RIG_SPACING_M = 0.5
_RIG_HEIGHT_M = 0.3
_PLATE_KP = 2.0e5  # N/m: the plate's position servo
_PLATE_PRIORITY = 2  # above the robot geoms' 1: the plate's frictionless contact governs
_RAMP_S = 0.08
_HOLD_S = 0.06
_AVERAGE_S = 0.02


@dataclass(frozen=True)
class PlateTest:
    """One variant's Fig. 9 data: arrays of shape (contacts, deflections)."""

    contacts_deg: np.ndarray
    deflection: np.ndarray
    """Leg deflection [m] actually reached (plate travel minus contact penetration)."""
    force: np.ndarray
    """Plate force [N] in MuJoCo."""
    model_force: np.ndarray
    """The three-leg model's force at the same deflection [N]."""

    on_rim: np.ndarray
    """True where the model's contact stays on the physical rim. The model's circle goes on
    past the toe; where a load rolls its contact off the toe the MuJoCo leg, which ends there,
    cannot follow, so those points are shown but not used for fits and tolerances."""

    @property
    def relative_error(self) -> np.ndarray:
        return (self.force - self.model_force) / self.model_force

    @property
    def max_error_on_rim(self) -> float:
        return float(np.abs(self.relative_error[self.on_rim]).max())

    @property
    def rms_error_on_rim(self) -> float:
        return float(np.sqrt(np.mean(self.relative_error[self.on_rim] ** 2)))


def plate_rig(p: RobotParams, variant: str, stiffness, config: ModelConfig,
              contacts_deg=CONTACTS_DEG) -> mujoco.MjModel:
    """Six clamped legs over six frictionless plates (see module docstring)."""
    shape = LegShape.from_params(p)
    pieces = shape.pieces(variant, config.flex_segments)
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = _RIG_TIMESTEP
    spec.option.gravity = [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    classes = add_defaults(spec, p, config)
    add_rim_meshes(spec, shape, pieces, variant)
    masses = shape.piece_mass_props(pieces)
    # quasi-static: damp each hinge critically (about the whole leg's inertia); damping does
    # not change the static force, only how fast the rig settles
    i_leg = shape.mass * shape.radius ** 2
    damping = [2.0 * math.sqrt(float(k) * i_leg) for k in stiffness]
    for j, c in enumerate(contacts_deg):
        # turn the hub so that the rim's outward normal at the contact points straight down
        nrm = shape.outward(math.radians(c))
        beta = math.atan2(nrm[0], -nrm[2])
        x0 = j * _RIG_SPACING_M
        add_leg_chain(classes, spec.worldbody, f"rig{j}", [x0, 0, _RIG_HEIGHT_M], shape,
                      pieces, masses, stiffness, damping, variant,
                      quat=[math.cos(beta / 2), 0, math.sin(beta / 2), 0], hip_joint=False)
        # unloaded lowest point of the rim under this hub: e below the hub plus r
        lowest = _RIG_HEIGHT_M - shape.hip_to_centre * math.cos(beta) - shape.radius
        plate = spec.worldbody.add_body(name=f"plate{j}", pos=[x0, 0, lowest])
        plate.add_joint(name=f"slide{j}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                        damping=[50.0, 0, 0])
        plate.explicitinertial = True
        plate.mass, plate.inertia = 0.05, [1e-4, 1e-4, 1e-4]
        plate.add_geom(name=f"plate{j}", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[0.12, 0.05, 0.005], pos=[0, 0, -0.005], contype=0, conaffinity=1,
                       condim=1, priority=_PLATE_PRIORITY, solref=[2 * _RIG_TIMESTEP * 2, 1],
                       solimp=[0.99, 0.999, 0.0005, 0.5, 2])
        act = spec.add_actuator(name=f"push{j}", target=f"slide{j}",
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=_PLATE_KP, kv=0.0)
    return spec.compile()


def run_plate_test(p: RobotParams, variant: str, stiffness=None,
                   config: ModelConfig | None = None) -> PlateTest:
    """Simulate the protocol for ``variant`` (stiffness per rim hinge, default the builder's)."""
    config = config or ModelConfig(leg_variant=variant)
    if stiffness is None:
        stiffness = rim_stiffness(p, ModelConfig(leg_variant=variant,
                                                 flex_segments=config.flex_segments))
    m = plate_rig(p, variant, stiffness, config)
    d = mujoco.MjData(m)
    n_c = len(CONTACTS_DEG)
    plate_geoms = np.array([m.geom(f"plate{j}").id for j in range(n_c)])
    slide_q = np.array([m.jnt_qposadr[m.joint(f"slide{j}").id] for j in range(n_c)])
    force = np.zeros((n_c, len(DEFLECTIONS_M)))
    deflection = np.zeros_like(force)
    f6 = np.zeros(6)
    prev = 0.0
    dt = m.opt.timestep
    for i, target in enumerate(DEFLECTIONS_M):
        n_ramp, n_hold = round(_RAMP_S / dt), round(_HOLD_S / dt)
        n_avg = round(_AVERAGE_S / dt)
        acc_f = np.zeros(n_c)
        acc_x = np.zeros(n_c)
        for s in range(n_ramp + n_hold):
            u = prev + (target - prev) * min(1.0, (s + 1) / n_ramp)
            d.ctrl[:] = u
            mujoco.mj_step(m, d)
            if s >= n_ramp + n_hold - n_avg:
                f = np.zeros(n_c)
                pen = np.zeros(n_c)
                for k in range(d.ncon):
                    con = d.contact[k]
                    for j in range(n_c):
                        if plate_geoms[j] in (con.geom1, con.geom2):
                            mujoco.mj_contactForce(m, d, k, f6)
                            f[j] += f6[0]
                            pen[j] = max(pen[j], -con.dist)
                acc_f += f
                acc_x += d.qpos[slide_q] - pen
        force[:, i] = acc_f / n_avg
        deflection[:, i] = acc_x / n_avg
        prev = target
    warnings = active_warnings(d)
    if warnings:
        raise HexleapError(f"plate test: MuJoCo warning {', '.join(warnings)}")
    geom = LegGeometry.from_params(p)
    model = np.array([[frictionless_plate_force(geom, p.leg.spring_stiffness, c, max(x, 0.0))
                       for x in row] for c, row in zip(CONTACTS_DEG, deflection)])
    on_rim = np.array([[model_contact_angle(p, c, x) >= 0.0 for x in DEFLECTIONS_M]
                       for c in CONTACTS_DEG])
    return PlateTest(np.array(CONTACTS_DEG), deflection, force, model, on_rim)
