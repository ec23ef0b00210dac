"""MJCF of the RHex-style robot, built with ``mujoco.MjSpec`` from the one parameter set.

``robot_spec(params, config)`` builds the robot; ``robot_xml`` / ``scene_xml`` are the two files
checked in under ``models/`` (Menagerie layout: the scene includes the robot and adds floor,
light and cameras). Element order in the files is MjSpec's fixed one (compiler, option,
default, asset, worldbody, actuator, sensor, keyframe). Every body, joint, geom, site, actuator
and sensor is named (:mod:`hexleap.robot.constants`).

Frames: the chassis frame sits at the shell's geometric centre, which is also the middle hips'
midpoint (hips at mid-thickness, at x = -l_h, 0, +l_h). The chassis' explicit inertial is
chosen so that the whole robot with its legs at angle 0 has the parameter set's mass, COM
(``l_c`` ahead of the middle hips, ``h_c`` below the hip line) and pitch inertia about that COM.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.config import ModelConfig
from hexleap.robot.legs import LegShape, RimPiece, leg_mass_props_at_hip
from hexleap.robot.motor import dcmotor_constants
from hexleap.sensors.rangefinder import RangerMount

LEG_LATERAL_GAP_M = 0.01
"""Clearance between the shell's side and a leg's tread [m]. Ours (room for the hub)."""
MARKER_INSET_M = 0.03
"""Motion-capture LEDs sit this far inside the shell's top edges [m]. Ours."""
START_CLEARANCE_M = 0.002
"""The robot starts with its toes this far above the floor [m]."""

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


def rim_stiffness(p: RobotParams, config: ModelConfig, pieces: list[RimPiece]) -> list[float]:
    """Stiffness [N m/rad] of the hinge above each piece k >= 1."""
    if config.leg_variant == "rslip":
        return [p.leg.spring_stiffness]
    if config.leg_variant == "flexible":
        from hexleap.robot.calibration import flexible_stiffness
        return list(flexible_stiffness(p, config))
    return []


def _chassis_inertial(p: RobotParams, shape: LegShape, pieces: list[RimPiece]):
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


def robot_spec(p: RobotParams, config: ModelConfig | None = None) -> mujoco.MjSpec:
    """The robot as an MjSpec (not compiled)."""
    config = config or ModelConfig()
    shape = LegShape.from_params(p)
    pieces = shape.pieces(config.leg_variant, config.flex_segments)
    stiffness = rim_stiffness(p, config, pieces)

    spec = mujoco.MjSpec()
    spec.modelname = C.MODEL_NAME
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = config.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    # never continue from MuJoCo's silent reset: a diverged state stays diverged (and flagged)
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET

    # -- defaults ---------------------------------------------------------------------------
    top = spec.add_default("rhex", spec.default)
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
    leg.geom.friction = [p.ground.friction, 0.005, 0.0001]
    leg.geom.solref = [config.contact_timeconst, 1.0]
    leg.geom.solimp = list(config.contact_solimp) + [0.5, 2.0]
    leg.geom.contype = 1
    leg.geom.conaffinity = 0  # legs touch the world, never each other or the shell
    leg.geom.rgba = list(_LEG_RGBA)
    shell = spec.add_default("shell", top)
    shell.geom.type = mujoco.mjtGeom.mjGEOM_BOX
    shell.geom.contype = 1
    shell.geom.conaffinity = 0
    shell.geom.solref = [config.contact_timeconst, 1.0]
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
    motor.actuator.gear = [p.motor.gear_ratio, 0, 0, 0, 0, 0]

    # -- assets: one mesh per rim piece, shared by the six legs --------------------------------
    for pc in pieces:
        if pc.span <= 0:
            continue
        v, f = shape.mesh(pc)
        mesh = spec.add_mesh(name=f"{config.leg_variant}_rim{pc.index}")
        mesh.uservert = v.ravel().tolist()
        mesh.userface = f.ravel().tolist()

    # -- bodies ---------------------------------------------------------------------------------
    start_z = shape.radius + shape.hip_to_centre + START_CLEARANCE_M
    chassis = spec.worldbody.add_body(name=C.CHASSIS, pos=[0, 0, start_z], childclass="rhex")
    chassis.add_freejoint(name=C.ROOT_JOINT)
    m_body, c_body, i_body = _chassis_inertial(p, shape, pieces)
    chassis.explicitinertial = True
    chassis.mass = m_body
    chassis.ipos = c_body.tolist()
    chassis.inertia = list(i_body)
    L, W, T = p.body.length, p.body.width, p.body.thickness
    chassis.add_geom(shell, name=C.CHASSIS_GEOM, size=[L / 2, W / 2, T / 2])
    chassis.add_site(name=C.IMU_SITE, pos=[0, 0, 0], size=[0.01, 0, 0])
    top_z = T / 2 + 0.004
    marker_pos = {
        "marker_front": [L / 2 - MARKER_INSET_M, 0.0, top_z],
        "marker_rear_left": [-L / 2 + MARKER_INSET_M, W / 2 - MARKER_INSET_M, top_z],
        "marker_rear_right": [-L / 2 + MARKER_INSET_M, -W / 2 + MARKER_INSET_M, top_z],
    }
    for name in C.MARKERS:
        chassis.add_site(marker, name=name, pos=marker_pos[name])
    # the rangefinder looks along its site's +z: turn +z to the robot's forward +x, tilted
    # down; mounted under the shell, set back (hexleap.sensors.rangefinder states why)
    ir = RangerMount()
    turn = math.pi / 2 + math.radians(ir.tilt_deg)
    chassis.add_site(name=C.IR_SITE, pos=list(ir.site_position(L, T)), size=[0.01, 0, 0],
                     quat=[math.cos(turn / 2), 0, math.sin(turn / 2), 0])
    chassis.add_camera(name=C.TRACKING_CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                       pos=[0, -1.4, 0.35], xyaxes=[1, 0, 0, 0, 0.24, 1])

    hips = hip_positions(p)
    masses = shape.piece_mass_props(pieces)
    hub_r = min(0.012, 0.4 * shape.radius)
    for name in C.LEGS:
        parent = chassis
        origin_prev = (0.0, 0.0)
        for pc, mp in zip(pieces, masses):
            ox, oz = shape.origin(pc)
            if pc.index == 0:
                body = parent.add_body(name=C.leg_body(name), pos=list(hips[name]))
                body.add_joint(hip, name=C.hip_joint(name))
                body.add_geom(visual, name=f"leg_{name}_hub", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                              size=[hub_r, shape.width / 2, 0],
                              quat=[math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0])
            else:
                body = parent.add_body(name=C.segment_body(name, pc.index),
                                       pos=[ox - origin_prev[0], 0.0, oz - origin_prev[1]])
                kj = stiffness[pc.index - 1]
                body.add_joint(rim, name=C.rim_joint(name, pc.index), stiffness=[kj, 0, 0],
                               damping=[kj * config.hinge_damping_time, 0, 0])
            body.explicitinertial = True
            body.mass = mp.mass
            body.ipos = list(mp.com)
            body.fullinertia = list(mp.fullinertia)
            if pc.span > 0:
                body.add_geom(leg, name=C.segment_geom(name, pc.index),
                              meshname=f"{config.leg_variant}_rim{pc.index}")
            else:  # the rslip leg's rigid upper link, hip -> pivot: drawn, never touches
                nxt = pieces[pc.index + 1].origin
                body.add_geom(visual, name=f"leg_{name}_link", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                              fromto=[0, 0, 0, nxt[0] - ox, 0, nxt[1] - oz], size=[0.004, 0, 0])
            parent, origin_prev = body, (ox, oz)

    # -- actuators and sensors ------------------------------------------------------------------
    for name in C.LEGS:
        spec.add_actuator(motor, name=C.motor(name), target=C.hip_joint(name),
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

    # -- keyframe: standing pose, legs straight down, toes just above the floor --------------
    n_rim = 6 * (len(pieces) - 1)
    qpos = [0.0, 0.0, start_z, 1.0, 0.0, 0.0, 0.0] + [0.0] * (6 + n_rim)
    spec.add_key(name="home", qpos=qpos)
    return spec


def robot_xml(p: RobotParams, config: ModelConfig | None = None) -> str:
    return robot_spec(p, config).to_xml()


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
    <geom name="{floor}" size="0 0 0.05" type="plane" material="groundplane"
      friction="{mu:.6g} 0.005 0.0001" solref="{tc:.6g} 1" solimp="{solimp}"/>
    <camera name="{overview}" pos="1.2 -1.6 0.9" xyaxes="0.8 0.6 0 -0.25 0.33 0.91"/>
  </worldbody>
</mujoco>
"""


def scene_xml(p: RobotParams, config: ModelConfig | None = None) -> str:
    """The scene file: includes ``rhex.xml``; floor with the parameter set's friction."""
    config = config or ModelConfig()
    solimp = " ".join(f"{x:.6g}" for x in (*config.contact_solimp, 0.5, 2.0))
    return _SCENE_TEMPLATE.format(model=C.MODEL_NAME, robot=C.ROBOT_XML, floor=C.FLOOR,
                                  mu=p.ground.friction, tc=config.contact_timeconst,
                                  solimp=solimp, overview=C.OVERVIEW_CAMERA)


def compile_scene(p: RobotParams, config: ModelConfig | None = None) -> mujoco.MjModel:
    """Compile the scene exactly as the two files would be (robot included by name)."""
    config = config or ModelConfig()
    return mujoco.MjModel.from_xml_string(
        scene_xml(p, config), {C.ROBOT_XML: robot_xml(p, config).encode()})
