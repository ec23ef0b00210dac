"""MJCF of the RHex-style robot, built with ``mujoco.MjSpec`` from the one parameter set.

``robot_spec(params, config)`` builds the robot (its meshes in ``spec.assets``, so
``spec.compile()`` works after a scene adds obstacles to it); ``robot_xml``, ``scene_xml`` and
``mesh_files`` are the files checked in under ``models/`` (Menagerie layout: the scene includes
the robot and adds a plain floor, light and cameras; meshes in ``assets/``). To compile a
scene XML of your own that includes ``rhex.xml``, pass :func:`model_assets` as MuJoCo's asset
dict, as :func:`compile_scene` does. Element order in the files is MjSpec's fixed one
(compiler, option, default, asset, worldbody, actuator, sensor, keyframe). Every body, joint,
geom, site, actuator and sensor is named (:mod:`hexleap.robot.constants`). The robot's geoms
carry the contact model (priority 1, ``models/README.md``). The leg rig of the Fig. 9 test
builds its legs with the same :func:`add_defaults` and :func:`add_leg_chain`.

Frames: the chassis frame sits at the shell's geometric centre, which is also the middle hips'
midpoint (hips at mid-thickness, at x = -l_h, 0, +l_h). The chassis' explicit inertial is
chosen so that the whole robot with its legs at angle 0 has the parameter set's mass, COM
(``l_c`` ahead of the middle hips, ``h_c`` below the hip line) and pitch inertia about that COM.
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.config import ModelConfig
from hexleap.robot.flexure import rim_stiffness
from hexleap.robot.legs import (
    LegShape,
    MassProps,
    RimPiece,
    leg_mass_props_at_hip,
    mesh_obj,
)
from hexleap.robot.motor import dcmotor_constants, force_limit
from hexleap.robot.mounts import DownRangerMount, RangerMount

LEG_LATERAL_GAP_M = 0.01
"""Clearance between the shell's side and a leg's tread [m]. Ours (room for the hub)."""
MARKER_INSET_M = 0.03
"""Motion-capture LEDs sit this far inside the shell's top edges [m]. Ours."""
START_CLEARANCE_M = 0.002
"""The robot's bodies are placed with its toes this far above the floor [m] (qpos0; the
``home`` keyframe puts the toes on the floor)."""
CONTACT_DAMPRATIO = 1.0
"""solref damping ratio of every robot contact (critically damped)."""
SOLIMP_MIDPOINT_POWER = (0.5, 2.0)
"""solimp's midpoint and power, after ``[model] contact_solimp`` (dmin, dmax, width)."""
ROBOT_CONTACT_PRIORITY = 1
"""Geom priority of every robot geom: its contact parameters win against any scene geom of
priority 0, so floors and obstacles need not restate them (models/README.md)."""

_LEG_RGBA = (0.15, 0.15, 0.15, 1.0)
_SHELL_RGBA = (0.75, 0.55, 0.2, 1.0)


def hip_positions(p: RobotParams) -> dict[str, tuple[float, float, float]]:
    """Chassis-frame (x, y, z) of every hip axis."""
    lh = p.body.hip_spacing
    y = p.body.width / 2 + LEG_LATERAL_GAP_M + p.leg.width / 2
    xs = {"front": lh, "middle": 0.0, "hind": -lh}
    ys = {"left": y, "right": -y}
    out = {}
    for leg in C.LEGS:
        fore, side = leg.split("_")
        out[leg] = (xs[fore], ys[side], 0.0)
    return out


def chassis_inertial(p: RobotParams, shape: LegShape, pieces: list[RimPiece]):
    """Mass, COM and diagonal inertia of the chassis alone, so that the robot totals match."""
    m_leg, c_leg, i_leg = leg_mass_props_at_hip(shape, pieces)
    m_total = p.body.mass
    m_body = m_total - 6 * m_leg
    target = np.array([p.body.com_ahead_of_mid_hip, 0.0, -p.body.com_below_hips])
    leg_coms = [np.array(h) + c_leg for h in hip_positions(p).values()]
    c_body = (m_total * target - m_leg * sum(leg_coms)) / m_body
    # pitch inertia about the robot's COM: chassis + legs (parallel axes)
    def yy(c, m):
        d = c - target
        return m * (d[0] ** 2 + d[2] ** 2)
    legs_yy = sum(i_leg[1, 1] + yy(c, m_leg) for c in leg_coms)
    iyy = p.body.pitch_inertia - legs_yy - yy(c_body, m_body)
    L, W, T = p.body.length, p.body.width, p.body.thickness
    ixx = m_body * (W ** 2 + T ** 2) / 12  # ours: roll and yaw of a uniform box
    izz = m_body * (L ** 2 + W ** 2) / 12
    if iyy <= 0 or ixx + iyy < izz or izz + iyy < ixx:
        raise HexleapError(
            f"[body] pitch_inertia = {p.body.pitch_inertia} kg m^2 cannot be met: the legs "
            f"alone give {legs_yy:.4g} and a {L} x {W} m shell needs at least "
            f"{max(izz - ixx, 0) + legs_yy:.4g}")
    return m_body, c_body, (ixx, iyy, izz)


def mesh_file(variant: str, k: int) -> str:
    return f"{variant}_rim{k}.obj"


def add_rim_meshes(spec: mujoco.MjSpec, shape: LegShape, pieces: list[RimPiece],
                   variant: str) -> dict[str, str]:
    """One mesh asset per rim piece (shared by every leg), as OBJ files in ``spec.assets``;
    returns {file name: OBJ text}."""
    files = {}
    for pc in pieces:
        if pc.span <= 0:
            continue
        v, f = shape.mesh(pc)
        name = mesh_file(variant, pc.index)
        files[name] = mesh_obj(v, f, f"{variant} leg, rim piece {pc.index} (generated by "
                               "`hexleap sim build-models`; leg frame, metres)")
        spec.add_mesh(name=name.removesuffix(".obj"), file=name)
    spec.assets = {**spec.assets, **{k: t.encode() for k, t in files.items()}}
    return files


def add_defaults(spec: mujoco.MjSpec, p: RobotParams, config: ModelConfig) -> dict:
    """The default classes of the robot (and of the leg rig): {name: MjsDefault}.
    ``rhex`` carries the robot's contact model (friction, solref, solimp) with priority 1, so
    it governs every contact of a robot geom with a plain scene geom (floor, obstacles)."""
    top = spec.add_default("rhex", spec.default)
    top.geom.friction = [p.ground.friction, 0.005, 0.0001]
    top.geom.solref = [config.contact_timeconst, CONTACT_DAMPRATIO]
    top.geom.solimp = list(config.contact_solimp) + list(SOLIMP_MIDPOINT_POWER)
    top.geom.priority = ROBOT_CONTACT_PRIORITY
    hip = spec.add_default("hip", top)
    hip.joint.type = mujoco.mjtJoint.mjJNT_HINGE
    hip.joint.axis = [0, 1, 0]
    hip.joint.armature = p.motor.rotor_inertia * p.motor.gear_ratio ** 2
    hip.joint.damping = [config.hip_damping, 0, 0]
    rim = spec.add_default("rim", top)
    rim.joint.type = mujoco.mjtJoint.mjJNT_HINGE
    rim.joint.axis = [0, 1, 0]
    leg = spec.add_default("leg", top)
    leg.geom.type = mujoco.mjtGeom.mjGEOM_MESH
    leg.geom.contype = 1
    leg.geom.conaffinity = 0  # legs touch the world, never each other or the shell
    leg.geom.rgba = list(_LEG_RGBA)
    shell = spec.add_default("shell", top)
    shell.geom.type = mujoco.mjtGeom.mjGEOM_BOX
    shell.geom.contype = 1
    shell.geom.conaffinity = 0
    shell.geom.rgba = list(_SHELL_RGBA)
    visual = spec.add_default("visual", top)
    visual.geom.contype = 0
    visual.geom.conaffinity = 0
    visual.geom.group = 2
    visual.geom.rgba = [0.6, 0.6, 0.6, 1.0]
    marker = spec.add_default("marker", top)
    marker.site.size = [0.008, 0, 0]
    marker.site.rgba = [1.0, 0.1, 0.1, 1.0]
    motor = spec.add_default("motor", top)
    k, r_eff = dcmotor_constants(p)
    motor.actuator.set_to_dcmotor(motorconst=[k, k], resistance=r_eff)
    motor.actuator.ctrlrange = [-p.motor.voltage, p.motor.voltage]
    # the driver's current limit, as the actuator's force limit (motor side, before the gear)
    motor.actuator.forcelimited = True
    motor.actuator.forcerange = [-force_limit(p), force_limit(p)]
    motor.actuator.gear = [p.motor.gear_ratio, 0, 0, 0, 0, 0]
    return {"rhex": top, "hip": hip, "rim": rim, "leg": leg, "shell": shell, "visual": visual,
            "marker": marker, "motor": motor}


def add_leg_chain(classes: dict, parent, leg: str, pos, shape: LegShape,
                  pieces: list[RimPiece], masses: list[MassProps], stiffness, damping,
                  variant: str, *, quat=None, hip_joint: bool = True):
    """One leg under ``parent``: body :func:`C.leg_body` at ``pos`` (turning on a hip joint
    if ``hip_joint``, else fixed), then each rim piece k >= 1 on a rim hinge of stiffness
    ``stiffness[k-1]`` and damping ``damping[k-1]``. The robot and the leg rig both build
    their legs here. Returns the leg's hip body."""
    hub_r = min(0.012, 0.4 * shape.radius)
    body, prev = parent, (0.0, 0.0)
    hip_body = None
    for pc, mp in zip(pieces, masses):
        ox, oz = pc.origin
        if pc.index == 0:
            kw = {} if quat is None else {"quat": list(quat)}
            body = body.add_body(name=C.leg_body(leg), pos=list(pos), **kw)
            if hip_joint:
                body.add_joint(classes["hip"], name=C.hip_joint(leg))
            body.add_geom(classes["visual"], name=f"leg_{leg}_hub",
                          type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[hub_r, shape.width / 2, 0],
                          quat=[math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0])
            hip_body = body
        else:
            body = body.add_body(name=C.segment_body(leg, pc.index),
                                 pos=[ox - prev[0], 0.0, oz - prev[1]])
            body.add_joint(classes["rim"], name=C.rim_joint(leg, pc.index),
                           stiffness=[float(stiffness[pc.index - 1]), 0, 0],
                           damping=[float(damping[pc.index - 1]), 0, 0])
        body.explicitinertial = True
        body.mass = mp.mass
        body.ipos = list(mp.com)
        body.fullinertia = list(mp.fullinertia)
        if pc.span > 0:
            body.add_geom(classes["leg"], name=C.segment_geom(leg, pc.index),
                          meshname=mesh_file(variant, pc.index).removesuffix(".obj"))
        else:  # the rslip leg's rigid upper link, hip -> pivot: drawn, never touches
            nxt = pieces[pc.index + 1].origin
            body.add_geom(classes["visual"], name=f"leg_{leg}_link",
                          type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                          fromto=[0, 0, 0, nxt[0] - ox, 0, nxt[1] - oz], size=[0.004, 0, 0])
        prev = (ox, oz)
    return hip_body


def standing_height(p: RobotParams) -> float:
    """Chassis-frame height [m] with the legs straight down and the toes on the floor."""
    shape = LegShape.from_params(p)
    return shape.radius + shape.hip_to_centre


def robot_spec(p: RobotParams, config: ModelConfig | None = None) -> mujoco.MjSpec:
    """The robot as an MjSpec (not compiled; its meshes are in ``spec.assets``)."""
    config = config or ModelConfig()
    shape = LegShape.from_params(p)
    pieces = shape.pieces(config.leg_variant, config.flex_segments)
    stiffness = rim_stiffness(p, config)

    spec = mujoco.MjSpec()
    spec.modelname = C.MODEL_NAME
    spec.meshdir = C.ASSETS_DIR
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = config.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    # Sparse: MuJoCo's "auto" picks dense below 60 dofs, but this tree (six chains of rim
    # segments on a free body) has a sparse mass matrix; the same equations, 2.6x faster
    # a step here (hexleap sim bench; the constraint solver was 60 % of a dense step).
    opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    # never continue from MuJoCo's silent reset: a diverged state stays diverged (and flagged)
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET

    classes = add_defaults(spec, p, config)
    add_rim_meshes(spec, shape, pieces, config.leg_variant)

    # -- bodies ---------------------------------------------------------------------------------
    start_z = standing_height(p) + START_CLEARANCE_M
    chassis = spec.worldbody.add_body(name=C.CHASSIS, pos=[0, 0, start_z], childclass="rhex")
    chassis.add_freejoint(name=C.ROOT_JOINT)
    m_body, c_body, i_body = chassis_inertial(p, shape, pieces)
    chassis.explicitinertial = True
    chassis.mass = m_body
    chassis.ipos = c_body.tolist()
    chassis.inertia = list(i_body)
    L, W, T = p.body.length, p.body.width, p.body.thickness
    chassis.add_geom(classes["shell"], name=C.CHASSIS_GEOM, size=[L / 2, W / 2, T / 2])
    chassis.add_site(name=C.IMU_SITE, pos=[0, 0, 0], size=[0.01, 0, 0])
    top_z = T / 2 + 0.004
    marker_pos = {
        "marker_front": [L / 2 - MARKER_INSET_M, 0.0, top_z],
        "marker_rear_left": [-L / 2 + MARKER_INSET_M, W / 2 - MARKER_INSET_M, top_z],
        "marker_rear_right": [-L / 2 + MARKER_INSET_M, -W / 2 + MARKER_INSET_M, top_z],
    }
    for name in C.MARKERS:
        chassis.add_site(classes["marker"], name=name, pos=marker_pos[name])
    # the rangefinder looks along its site's +z: turn +z to the robot's forward +x, tilted
    # down; mounted on a post above the shell, set back (hexleap.sensors.rangefinder says why)
    ir = RangerMount()
    turn = math.pi / 2 + math.radians(ir.tilt_deg)
    chassis.add_site(name=C.IR_SITE, pos=list(ir.site_position(L, T)), size=[0.01, 0, 0],
                     quat=[math.cos(turn / 2), 0, math.sin(turn / 2), 0])
    # the downward rangefinder: on a bracket ahead of the front face, looking forward-down
    down = DownRangerMount(tilt_deg=config.down_ranger_tilt_deg)
    turn = math.pi / 2 + math.radians(down.tilt_deg)
    chassis.add_site(name=C.IR_DOWN_SITE, pos=list(down.site_position(L, T)), size=[0.01, 0, 0],
                     quat=[math.cos(turn / 2), 0, math.sin(turn / 2), 0])
    chassis.add_camera(name=C.TRACKING_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                       pos=[0, -1.4, 0.35], xyaxes=[1, 0, 0, 0, 0.24, 1])

    hips = hip_positions(p)
    masses = shape.piece_mass_props(pieces)
    damping = [k * config.hinge_damping_time for k in stiffness]
    for name in C.LEGS:
        add_leg_chain(classes, chassis, name, hips[name], shape, pieces, masses, stiffness,
                      damping, config.leg_variant)

    # -- actuators and sensors ------------------------------------------------------------------
    for name in C.LEGS:
        spec.add_actuator(classes["motor"], name=C.motor(name), target=C.hip_joint(name),
                          trntype=mujoco.mjtTrn.mjTRN_JOINT)
    S = mujoco.mjtSensor
    for name in C.LEGS:
        spec.add_sensor(name=C.hip_angle_sensor(name), type=S.mjSENS_JOINTPOS,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=C.hip_joint(name))
    for name in C.LEGS:
        spec.add_sensor(name=C.hip_speed_sensor(name), type=S.mjSENS_JOINTVEL,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=C.hip_joint(name))
    for name in C.LEGS:
        spec.add_sensor(name=C.motor_torque_sensor(name), type=S.mjSENS_ACTUATORFRC,
                        objtype=mujoco.mjtObj.mjOBJ_ACTUATOR, objname=C.motor(name))
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name=C.IMU_QUAT, type=S.mjSENS_FRAMEQUAT, objtype=site, objname=C.IMU_SITE)
    spec.add_sensor(name=C.IMU_GYRO, type=S.mjSENS_GYRO, objtype=site, objname=C.IMU_SITE)
    spec.add_sensor(name=C.IMU_ACCEL, type=S.mjSENS_ACCELEROMETER, objtype=site,
                    objname=C.IMU_SITE)
    for name in C.MARKERS:
        spec.add_sensor(name=C.marker_sensor(name), type=S.mjSENS_FRAMEPOS, objtype=site,
                        objname=name)
    ir = spec.add_sensor(name=C.IR_SENSOR, type=S.mjSENS_RANGEFINDER, objtype=site,
                         objname=C.IR_SITE)
    ir.intprm[0] = 1  # data="dist": one distance per ray
    body = mujoco.mjtObj.mjOBJ_BODY
    spec.add_sensor(name=C.COM_POS_SENSOR, type=S.mjSENS_SUBTREECOM, objtype=body,
                    objname=C.CHASSIS)
    spec.add_sensor(name=C.COM_VEL_SENSOR, type=S.mjSENS_SUBTREELINVEL, objtype=body,
                    objname=C.CHASSIS)
    # last, so the other sensors keep their sensordata addresses
    ir_down = spec.add_sensor(name=C.IR_DOWN_SENSOR, type=S.mjSENS_RANGEFINDER, objtype=site,
                              objname=C.IR_DOWN_SITE)
    ir_down.intprm[0] = 1  # data="dist"

    # -- keyframe: standing, legs straight down, toes on the floor, motors at 0 V ------------
    n_rim = 6 * (len(pieces) - 1)
    qpos = [0.0, 0.0, standing_height(p), 1.0, 0.0, 0.0, 0.0] + [0.0] * (6 + n_rim)
    spec.add_key(name=C.HOME_KEY, qpos=qpos, ctrl=[0.0] * len(C.LEGS))
    return spec


def robot_xml(p: RobotParams, config: ModelConfig | None = None) -> str:
    """``models/rhex.xml``: MjSpec's XML without its writer noise (identity quaternions)."""
    spec = robot_spec(p, config)
    return clean_xml(spec.to_xml(), len(spec.actuators))


def clean_xml(xml: str, n_u: int) -> str:
    """Drop what MjSpec's writer adds that means nothing -- ``quat="1 0 0 0"`` (the identity),
    ``content_type="model/obj"`` (MuJoCo reads it from the ``.obj`` name) -- and write back the
    all-zero ``ctrl`` it leaves out of a keyframe, so a keyframe says what the motors do."""
    xml = xml.replace(' quat="1 0 0 0"', "").replace(' content_type="model/obj"', "")
    return re.sub(r'(<key name="[^"]+" qpos="[^"]*")(/>)',
                  lambda m: m.group(1) + ' ctrl="' + " ".join(["0"] * n_u) + '"' + m.group(2)
                  if "ctrl=" not in m.group(0) else m.group(0), xml)


def mesh_files(p: RobotParams, config: ModelConfig | None = None) -> dict[str, str]:
    """{file name: OBJ text} of the robot's meshes (``models/assets/``)."""
    config = config or ModelConfig()
    shape = LegShape.from_params(p)
    spec = mujoco.MjSpec()
    return add_rim_meshes(spec, shape, shape.pieces(config.leg_variant, config.flex_segments),
                          config.leg_variant)


_SCENE_TEMPLATE = """<mujoco model="{model} scene">
  <include file="{robot}"/>

  <statistic center="0 0 0.1" extent="0.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
      width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- plain ground: the robot's geoms carry the contact model (priority 1, rhex.xml) -->
    <geom name="{floor}" size="0 0 0.05" type="plane" material="groundplane"/>
    <camera name="{overview}" pos="1.2 -1.6 0.9" xyaxes="0.8 0.6 0 -0.25 0.33 0.91"/>
  </worldbody>
</mujoco>
"""


def scene_xml(p: RobotParams | None = None, config: ModelConfig | None = None) -> str:
    """The scene file: includes ``rhex.xml``; a plain floor, light, cameras. (The arguments
    are kept for symmetry with :func:`robot_xml`; the scene states no robot fact.)"""
    return _SCENE_TEMPLATE.format(model=C.MODEL_NAME, robot=C.ROBOT_XML, floor=C.FLOOR,
                                  overview=C.OVERVIEW_CAMERA)


def model_assets(p: RobotParams, config: ModelConfig | None = None) -> dict[str, bytes]:
    """Everything ``scene.xml`` needs besides itself, as MuJoCo's asset dict."""
    return {C.ROBOT_XML: robot_xml(p, config).encode(),
            **{k: v.encode() for k, v in mesh_files(p, config).items()}}


def compile_scene(p: RobotParams, config: ModelConfig | None = None) -> mujoco.MjModel:
    """Compile the scene exactly as the checked-in files would be (robot included by name)."""
    config = config or ModelConfig()
    return mujoco.MjModel.from_xml_string(scene_xml(p, config), model_assets(p, config))
