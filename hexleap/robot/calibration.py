"""Force-deflection calibration of the leg: the paper's Fig. 9 protocol, in MuJoCo.

Protocol (the same as :func:`hexleap.model.leg.frictionless_plate_force`): the hip is clamped,
turned so that the rim point at ``contact_deg`` from the toe faces straight down; a flat,
frictionless plate below it touches the unloaded rim there and is pushed up (toward the hip)
by ``deflection``; the plate's force is recorded. Six contact points 10 deg apart (0-50 deg)
and five deflection levels (2-10 mm), as in the paper.

The MuJoCo rig (:func:`plate_rig`) holds six clamped legs, one per contact point, each over
its own plate on a vertical slide joint driven by a stiff position actuator; gravity is off
and the plate is moved quasi-statically. The plate's force is the sum of its contact normal
forces; the leg's deflection is the plate's travel minus the contact penetration, so the
contact's own softness does not count as leg compliance.

* ``rslip``: one hinge with the model's K_t at the model's spring point -- the rig must
  reproduce the model curve (a check of the builder's geometry and signs).
* ``flexible``: n - 1 flexure hinges; their stiffnesses are fitted so the rig reproduces the
  model curve. :func:`fit_flexible` first solves the small-deflection compliance problem
  (linear in the hinge compliances), then refines in MuJoCo with scipy least squares. The
  result, as ratios k_i / K_t (they depend only on the leg's geometry), is cached in
  :mod:`hexleap.robot.flex_calibration` and used by the builder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, frictionless_plate_force
from hexleap.params import RobotParams
from hexleap.robot.config import ModelConfig
from hexleap.robot.legs import LegShape, RimPiece

CONTACTS_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0)
DEFLECTIONS_M = (0.002, 0.004, 0.006, 0.008, 0.010)
FIT_TOLERANCE = 0.05
"""Largest relative force error (vs the model, at each of the 30 points) the flexible leg's
calibration must meet; the rslip leg must meet it as well."""

_RIG_TIMESTEP = 0.0002
_RIG_SPACING_M = 0.5
_PLATE_KP = 2.0e5  # N/m: the plate's position servo
_RAMP_S = 0.08
_HOLD_S = 0.06
_AVERAGE_S = 0.02
_STIFF_BOUNDS = (2.0, 40.0)
"""Bounds of the flexible fit's k_i / K_t: below 2 the toe piece folds under running loads."""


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


def model_contact_angle(p: RobotParams, contact_deg: float, deflection: float) -> float:
    """Rim angle [rad] of the model leg's contact in the plate test (the same construction as
    :func:`hexleap.model.leg.frictionless_plate_force`): the arc turns to gamma and touches at
    rim angle -gamma; negative means past the toe, off the physical rim."""
    from hexleap.model.leg import rotate

    g = LegGeometry.from_params(p).as_array()
    beta = -math.radians(contact_deg)
    sz = rotate(beta, g[1], g[2])[1]

    def lowest(gamma):
        return sz + rotate(gamma, g[3], g[4])[1] - g[0]

    target = lowest(beta) + deflection
    turn = 1.0 if lowest(beta + 1e-6) > lowest(beta) else -1.0
    lo, hi = beta, beta + turn * 1.5
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lowest(mid) < target else (lo, mid)
    return -0.5 * (lo + hi)


def model_curve(p: RobotParams, contacts_deg=CONTACTS_DEG, deflections=DEFLECTIONS_M):
    geom = LegGeometry.from_params(p)
    return np.array([[frictionless_plate_force(geom, p.leg.spring_stiffness, c, x)
                      for x in deflections] for c in contacts_deg])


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
    for pc in pieces:
        if pc.span > 0:
            v, f = shape.mesh(pc)
            mesh = spec.add_mesh(name=f"rim{pc.index}")
            mesh.uservert = v.ravel().tolist()
            mesh.userface = f.ravel().tolist()
    masses = shape.piece_mass_props(pieces)
    # quasi-static: damp each hinge critically (about the whole leg's inertia); damping does
    # not change the static force, only how fast the rig settles
    i_leg = shape.mass * shape.radius ** 2
    height = 0.3
    for j, c in enumerate(contacts_deg):
        # turn the hub so that the rim's outward normal at the contact points straight down
        nrm = shape.outward(math.radians(c))
        beta = math.atan2(nrm[0], -nrm[2])
        x0 = j * _RIG_SPACING_M
        hub = spec.worldbody.add_body(name=f"hub{j}", pos=[x0, 0, height],
                                      quat=[math.cos(beta / 2), 0, math.sin(beta / 2), 0])
        parent, prev = hub, (0.0, 0.0)
        for pc, mp in zip(pieces, masses):
            ox, oz = shape.origin(pc)
            body = parent.add_body(name=f"leg{j}_piece{pc.index}",
                                   pos=[ox - prev[0], 0, oz - prev[1]])
            if pc.index > 0:
                k = float(stiffness[pc.index - 1])
                body.add_joint(name=f"leg{j}_hinge{pc.index}", type=mujoco.mjtJoint.mjJNT_HINGE,
                               axis=[0, 1, 0], stiffness=[k, 0, 0],
                               damping=[2.0 * math.sqrt(k * i_leg), 0, 0])
            body.explicitinertial = True
            body.mass, body.ipos, body.fullinertia = mp.mass, list(mp.com), list(mp.fullinertia)
            if pc.span > 0:
                body.add_geom(name=f"leg{j}_rim{pc.index}", type=mujoco.mjtGeom.mjGEOM_MESH,
                              meshname=f"rim{pc.index}", contype=1, conaffinity=0)
            parent, prev = body, (ox, oz)
        # unloaded lowest point of the rim under this hub: e below the hub plus r
        lowest = height - shape.hip_to_centre * math.cos(beta) - shape.radius
        plate = spec.worldbody.add_body(name=f"plate{j}", pos=[x0, 0, lowest])
        plate.add_joint(name=f"slide{j}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                        damping=[50.0, 0, 0])
        plate.explicitinertial = True
        plate.mass, plate.inertia = 0.05, [1e-4, 1e-4, 1e-4]
        plate.add_geom(name=f"plate{j}", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[0.12, 0.05, 0.005], pos=[0, 0, -0.005], contype=0, conaffinity=1,
                       condim=1, priority=1, solref=[2 * _RIG_TIMESTEP * 2, 1],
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
        from hexleap.robot.builder import rim_stiffness
        shape = LegShape.from_params(p)
        stiffness = rim_stiffness(p, ModelConfig(leg_variant=variant,
                                                 flex_segments=config.flex_segments),
                                  shape.pieces(variant, config.flex_segments))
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
    for w in range(mujoco.mjtWarning.mjNWARNING):
        if d.warning[w].number:
            raise HexleapError(f"plate test: MuJoCo warning {mujoco.mjtWarning(w).name}")
    geom = LegGeometry.from_params(p)
    model = np.array([[frictionless_plate_force(geom, p.leg.spring_stiffness, c, max(x, 0.0))
                       for x in row] for c, row in zip(CONTACTS_DEG, deflection)])
    on_rim = np.array([[model_contact_angle(p, c, x) >= 0.0 for x in DEFLECTIONS_M]
                       for c in CONTACTS_DEG])
    return PlateTest(np.array(CONTACTS_DEG), deflection, force, model, on_rim)


# -- the flexible leg's fit ----------------------------------------------------------------------


def compliance_guess(p: RobotParams, pieces: list[RimPiece]) -> np.ndarray:
    """Small-deflection fit of the hinge stiffness ratios k_i / K_t.

    The plate pushes at the contact point P along the rim's inward normal u. Its moment arm
    about a hinge H is |(P - H) x u|, so the plate compliance of a chain is
    sum_i arm_i^2 / k_i over the hinges between the clamp and the contact, and the model's is
    arm_S^2 / K_t about its pivot S. That is linear in 1/k_i: bounded least squares on the
    relative compliance error.
    """
    from scipy.optimize import lsq_linear

    shape = LegShape.from_params(p)
    S = np.array(shape.geometry.spring_point)

    def arm(theta_c, hinge):
        px, pz = shape.rim_point(theta_c)
        n = shape.outward(theta_c)
        return abs((px - hinge[0]) * n[2] - (pz - hinge[1]) * n[0])

    th_c = np.radians(CONTACTS_DEG)
    hinges = pieces[1:]
    A = np.array([[arm(t, h.origin) ** 2 if h.theta_hi > t else 0.0 for h in hinges]
                  for t in th_c])
    b = np.array([arm(t, S) ** 2 for t in th_c])
    lo, hi = 1.0 / _STIFF_BOUNDS[1], 1.0 / _STIFF_BOUNDS[0]
    res = lsq_linear(A / b[:, None], np.ones_like(b), bounds=(lo, hi))
    return 1.0 / res.x


def fit_flexible(p: RobotParams, config: ModelConfig | None = None, *, refine: bool = True,
                 verbose: bool = False):
    """Fit the flexible leg's hinge stiffness ratios k_i / K_t. Returns (ratios, PlateTest)."""
    from scipy.optimize import least_squares

    config = config or ModelConfig(leg_variant="flexible")
    shape = LegShape.from_params(p)
    pieces = shape.pieces("flexible", config.flex_segments)
    K = p.leg.spring_stiffness
    ratios = compliance_guess(p, pieces)
    lo, hi = np.log(_STIFF_BOUNDS[0]), np.log(_STIFF_BOUNDS[1])
    x0 = np.clip(np.log(ratios), lo + 1e-6, hi - 1e-6)

    def residual(x):
        test = run_plate_test(p, "flexible", K * np.exp(x), config)
        if verbose:
            print("  k/K_t =", np.round(np.exp(x), 4),
                  f" rms {test.rms_error_on_rim:.4f} max {test.max_error_on_rim:.4f}")
        return test.relative_error[test.on_rim]

    if refine:
        sol = least_squares(residual, x0, bounds=(lo, hi), diff_step=0.02, xtol=1e-3,
                            ftol=1e-3, max_nfev=25)
        x0 = sol.x
    ratios = np.exp(x0)
    return ratios, run_plate_test(p, "flexible", K * ratios, config)


def geometry_key(p: RobotParams, config: ModelConfig) -> tuple[float, ...]:
    """What the stiffness ratios depend on (leg geometry, segment count)."""
    return (round(p.leg.radius, 9), round(p.leg.hip_offset, 9), round(p.leg.spring_angle_deg, 9),
            round(p.leg.rim_thickness, 9), round(p.leg.width, 9), round(p.leg.mass, 9),
            float(config.flex_segments))


def flexible_stiffness(p: RobotParams, config: ModelConfig) -> np.ndarray:
    """Hinge stiffness [N m/rad] of the flexible leg: cached ratios x K_t.

    If the leg geometry differs from the one the cache was fitted for, the small-deflection
    fit is used instead (instant, within a few per cent), and ``hexleap sim calibrate-leg``
    refits it in MuJoCo.
    """
    from hexleap.robot import flex_calibration as cache

    key = geometry_key(p, config)
    if tuple(cache.GEOMETRY_KEY) == key:
        ratios = np.array(cache.STIFFNESS_RATIOS)
    else:
        shape = LegShape.from_params(p)
        ratios = compliance_guess(p, shape.pieces("flexible", config.flex_segments))
    return p.leg.spring_stiffness * ratios


def write_cache(path, p: RobotParams, config: ModelConfig, ratios, test: PlateTest) -> None:
    """Write :mod:`hexleap.robot.flex_calibration` (a generated, checked-in data module)."""
    key = geometry_key(p, config)
    text = (
        '"""Fitted flexible-leg hinge stiffness (generated by `hexleap sim calibrate-leg`; do '
        'not edit).\n\nRatios k_i / K_t of the rim hinges from the hip toward the toe, fitted '
        'so the MuJoCo leg\nreproduces the three-leg model\'s Fig. 9 force-deflection; valid '
        'for GEOMETRY_KEY\n(see hexleap.robot.calibration.geometry_key).\n"""\n\n'
        f"GEOMETRY_KEY = {tuple(key)!r}\n"
        f"STIFFNESS_RATIOS = {tuple(round(float(r), 6) for r in ratios)!r}\n"
        f"RMS_RELATIVE_ERROR = {test.rms_error_on_rim:.4f}\n"
        f"MAX_RELATIVE_ERROR = {test.max_error_on_rim:.4f}\n"
    )
    with open(path, "w") as fh:
        fh.write(text)


def calibration_table(tests: dict[str, PlateTest]) -> str:
    """Markdown table: model force and each variant's force and error at every point."""
    names = list(tests)
    first = tests[names[0]]
    head = "| contact [deg] | deflection [mm] | model [N] | " + " | ".join(
        f"{n} [N] (err)" for n in names) + " |"
    sep = "|" + "---|" * (3 + len(names))
    rows = [head, sep]
    for i, c in enumerate(first.contacts_deg):
        for j in range(first.force.shape[1]):
            cells = [f"{c:.0f}", f"{1000 * first.deflection[i, j]:.2f}",
                     f"{first.model_force[i, j]:.2f}"]
            for n in names:
                t = tests[n]
                mark = "" if t.on_rim[i, j] else " *"
                cells.append(f"{t.force[i, j]:.2f} ({100 * t.relative_error[i, j]:+.1f} %){mark}")
            rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def plot_calibration(tests: dict[str, PlateTest], path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tests), figsize=(5.5 * len(tests), 4.2), squeeze=False)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(CONTACTS_DEG)))
    for ax, (name, t) in zip(axes[0], tests.items()):
        for i, c in enumerate(t.contacts_deg):
            ax.plot(1000 * t.deflection[i], t.model_force[i], "-", color=colors[i],
                    label=f"model, {c:.0f} deg")
            ax.plot(1000 * t.deflection[i], t.force[i], "o", color=colors[i], mfc="none")
        ax.set_title(f"{name} leg in MuJoCo (o) vs three-leg model (-)\n"
                     f"on the rim: rms {100 * t.rms_error_on_rim:.1f} %, "
                     f"max {100 * t.max_error_on_rim:.1f} %", fontsize=9)
        off = ~t.on_rim
        ax.plot(1000 * t.deflection[off], t.force[off], "x", color="red", ms=5,
                label="model contact off the toe")
        ax.set_xlabel("leg deflection toward the hip [mm]")
        ax.set_ylabel("frictionless plate force [N]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, title="contact from toe", title_fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
