"""The compiled MuJoCo robot against the parameter set: mass, COM, inertia, motors, files."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.robot import constants as C
from hexleap.robot.build_models import model_files
from hexleap.robot.builder import compile_scene
from hexleap.robot.config import ModelConfig
from hexleap.robot.motor import eq8_torque, hip_torque_limit

MODELS = Path(__file__).resolve().parents[2] / "models"
P = default_params()


@pytest.fixture(scope="module", params=["flexible", "rslip", "rigid"])
def model(request):
    return compile_scene(P, ModelConfig(leg_variant=request.param))


def _robot_totals(m):
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    root = m.body(C.CHASSIS).id
    mass = m.body_subtreemass[root]
    com = d.subtree_com[root]
    inertia = np.zeros((3, 3))
    for b in range(1, m.nbody):
        R = d.ximat[b].reshape(3, 3)
        r = d.xipos[b] - com
        inertia += R @ np.diag(m.body_inertia[b]) @ R.T + m.body_mass[b] * (
            r @ r * np.eye(3) - np.outer(r, r))
    com_body = d.xmat[root].reshape(3, 3).T @ (com - d.xpos[root])
    return mass, com_body, inertia


def test_mass_com_and_pitch_inertia_match_the_parameter_set(model):
    mass, com, inertia = _robot_totals(model)
    assert mass == pytest.approx(P.body.mass, rel=1e-5)
    # COM l_c ahead of the middle hips, h_c below the hip line (chassis frame = hip line)
    assert com[0] == pytest.approx(P.body.com_ahead_of_mid_hip, abs=1e-5)
    assert com[1] == pytest.approx(0.0, abs=1e-9)
    assert com[2] == pytest.approx(-P.body.com_below_hips, abs=1e-5)
    assert inertia[1, 1] == pytest.approx(P.body.pitch_inertia, rel=1e-4)


def test_six_legs_of_the_paper_mass(model):
    for leg in C.LEGS:
        bid = model.body(C.leg_body(leg)).id
        assert model.body_subtreemass[bid] == pytest.approx(P.leg.mass, rel=1e-5)


def test_every_element_is_named(model):
    kinds = [(model.nbody, mujoco.mjtObj.mjOBJ_BODY), (model.njnt, mujoco.mjtObj.mjOBJ_JOINT),
             (model.ngeom, mujoco.mjtObj.mjOBJ_GEOM), (model.nsite, mujoco.mjtObj.mjOBJ_SITE),
             (model.nu, mujoco.mjtObj.mjOBJ_ACTUATOR),
             (model.nsensor, mujoco.mjtObj.mjOBJ_SENSOR)]
    for n, obj in kinds:
        start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # the world body
        for i in range(start, n):
            assert mujoco.mj_id2name(model, obj, i), f"unnamed {obj.name} {i}"


def test_hips_turn_about_plus_y_and_the_actuators_are_the_six_motors(model):
    for k, leg in enumerate(C.LEGS):
        j = model.joint(C.hip_joint(leg))
        assert np.allclose(j.axis, [0, 1, 0])
        assert model.actuator(C.motor(leg)).id == k
    assert model.actuator_ctrlrange[:, 1] == pytest.approx([P.motor.voltage] * 6)


def test_sites_for_markers_and_rangefinder_point_forward(model):
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    ir = model.site(C.IR_SITE).id
    # forward, tilted down by the mount's beam tilt (hexleap.sensors.rangefinder)
    from hexleap.robot.mounts import BEAM_TILT_DEG
    tilt = np.radians(BEAM_TILT_DEG)
    # (the MJCF keeps the quaternion to 6 decimals: a few 1e-6 in the axis)
    assert d.site_xmat[ir].reshape(3, 3)[:, 2] == pytest.approx(
        [np.cos(tilt), 0, -np.sin(tilt)], abs=5e-6)
    tops = [d.site_xpos[model.site(s).id][2] for s in C.MARKERS]
    assert min(tops) > d.xpos[model.body(C.CHASSIS).id][2] + P.body.thickness / 2
    assert model.sensor(C.IR_SENSOR).type == mujoco.mjtSensor.mjSENS_RANGEFINDER


def test_dc_motor_torque_is_eq8_with_the_current_clip_over_a_grid_of_voltages_and_speeds():
    m = compile_scene(P, ModelConfig(leg_variant="rigid"))
    d = mujoco.MjData(m)
    dof = m.jnt_dofadr[m.joint(C.hip_joint("front_left")).id]
    volts = np.linspace(-30.0, 30.0, 13)  # beyond the 24 V supply: clipped
    speeds = np.linspace(-35.0, 35.0, 15)  # rad/s, past the no-load speed both ways
    limit = hip_torque_limit(P)
    worst, binds = 0.0, 0
    for v in volts:
        for w in speeds:
            mujoco.mj_resetData(m, d)
            d.ctrl[:] = v
            d.qvel[dof] = w
            mujoco.mj_forward(m, d)
            expected = eq8_torque(P, v, w)
            worst = max(worst, abs(d.qfrc_actuator[dof] - expected))
            unclipped = (np.clip(v, -24, 24) - P.motor.back_emf_constant * P.motor.gear_ratio
                         * w) * P.motor_torque_gain
            binds += abs(unclipped) > limit
    # the MJCF stores 6 significant digits: agreement to 1e-5 of the stall torque
    assert worst < 1e-5 * P.stall_torque
    # the grid reaches the driver's limit (back-driven legs against full voltage) ...
    assert binds >= 10
    # ... which is I_max through eq. (8)'s constants, and the torque is never above it
    m_ = P.motor
    assert limit == pytest.approx(m_.torque_constant * m_.gear_efficiency * m_.gear_ratio
                                  * m_.current_limit)
    assert abs(eq8_torque(P, 24.0, -35.0)) == pytest.approx(limit)
    # below the limit it is plain eq. (8): at stall, a voltage that draws half of I_max
    v_half = 0.5 * m_.current_limit * m_.resistance
    assert eq8_torque(P, v_half, 0.0) == pytest.approx(v_half * P.motor_torque_gain)
    # at full voltage the stall current (V_s / R) is clipped when it exceeds I_max
    stall_current = m_.voltage / m_.resistance
    assert eq8_torque(P, 24.0, 0.0) == pytest.approx(
        min(P.stall_torque, limit) if stall_current > m_.current_limit else P.stall_torque)


def test_checked_in_models_are_what_the_code_generates():
    files = model_files(P)
    assert any(name.startswith(f"{C.ASSETS_DIR}/") for name in files)
    for name, text in files.items():
        path = MODELS / name
        assert path.exists(), f"{path} missing: run `hexleap sim build-models`"
        assert path.read_text() == text, f"{path} is stale: run `hexleap sim build-models`"
    extra = {f"{C.ASSETS_DIR}/{f.name}" for f in (MODELS / C.ASSETS_DIR).iterdir()} - set(files)
    assert not extra, f"stale files in models/: {sorted(extra)}"


def test_robot_file_has_no_writer_noise_and_a_real_home_keyframe():
    text = (MODELS / C.ROBOT_XML).read_text()
    assert 'quat="1 0 0 0"' not in text and "vertex=" not in text  # meshes live in assets/
    m = mujoco.MjModel.from_xml_path(str(MODELS / C.SCENE_XML))
    key = m.key(C.HOME_KEY)
    assert key.ctrl.shape == (m.nu,) and np.all(key.ctrl == 0)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, key.id)
    mujoco.mj_forward(m, d)
    # standing: legs straight down, the toes on the floor (within the mesh sampling)
    lowest = min(float((m.mesh_vert[m.mesh_vertadr[m.geom_dataid[g]]:
                                    m.mesh_vertadr[m.geom_dataid[g]]
                                    + m.mesh_vertnum[m.geom_dataid[g]]]
                        @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])[:, 2].min())
                 for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH)
    assert abs(lowest) < 1e-4
    assert np.all(d.qpos[[m.jnt_qposadr[m.joint(C.hip_joint(leg)).id] for leg in C.LEGS]] == 0)


def test_robot_geoms_carry_the_contact_model_so_scene_geoms_need_not():
    m = compile_scene(P)
    floor = m.geom(C.FLOOR).id
    robot = [g for g in range(m.ngeom) if m.geom_contype[g] and g != floor]
    assert robot and all(m.geom_priority[g] > m.geom_priority[floor] for g in robot)
    assert all(m.geom_friction[g, 0] == pytest.approx(P.ground.friction) for g in robot)


def test_scene_file_opens_and_contains_the_robot():
    m = mujoco.MjModel.from_xml_path(str(MODELS / C.SCENE_XML))
    assert m.nu == 6 and m.geom(C.FLOOR).id >= 0 and m.camera(C.TRACKING_CAMERA).id >= 0
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET


def test_a_back_driven_motor_at_its_current_limit_accelerates_at_the_clipped_torque():
    """Against full voltage at -60 rad/s, eq. (8) asks for ~3x stall; the driver gives the
    clip, a constant torque: w(t) = w0 + tau_max t / J while it binds, in the implicit
    integrator as in RK4 (no implicit damping from the clamped back-EMF term)."""
    from hexleap.robot.builder import add_defaults

    speeds = {}
    for integrator in (mujoco.mjtIntegrator.mjINT_IMPLICITFAST, mujoco.mjtIntegrator.mjINT_RK4):
        spec = mujoco.MjSpec()
        spec.option.gravity = [0, 0, 0]
        spec.option.integrator = integrator
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        classes = add_defaults(spec, P, ModelConfig())
        body = spec.worldbody.add_body(name="leg")
        body.add_joint(classes["hip"], name="hip")
        body.explicitinertial, body.mass, body.inertia = True, 0.068, [1e-4, 1e-4, 1e-4]
        spec.add_actuator(classes["motor"], name="motor", target="hip",
                          trntype=mujoco.mjtTrn.mjTRN_JOINT)
        m = spec.compile()
        d = mujoco.MjData(m)
        d.qvel[0], d.ctrl[0] = -60.0, P.motor.voltage
        n = round(0.003 / m.opt.timestep)
        mujoco.mj_step(m, d, n)
        speeds[integrator] = d.qvel[0]
        J = m.dof_armature[0] + 1e-4
    t = d.time
    expected = -60.0 + hip_torque_limit(P) * t / J
    # eq. (8) unclipped at the end speed still exceeds the limit: it binds throughout
    unclipped = (P.motor.voltage - P.motor.back_emf_constant * P.motor.gear_ratio * expected) \
        * P.motor_torque_gain
    assert unclipped > hip_torque_limit(P)
    for w in speeds.values():
        assert w == pytest.approx(expected, rel=1e-6)


def test_model_and_mujoco_robot_clip_the_same_torque():
    """The three-leg model's motor (hexleap.model.motor, eq. 8 + current limit) and the MuJoCo
    robot's dcmotor give the same hip torque wherever the supply allows the voltage, clipped
    or not: forward-driven, stalled, and back-driven against full voltage."""
    from hexleap.model.motor import motor_current, motor_torque, torque_limit

    m = compile_scene(P, ModelConfig(leg_variant="rigid"))
    d = mujoco.MjData(m)
    dof = m.jnt_dofadr[m.joint(C.hip_joint("middle_left")).id]
    clipped = 0
    for v in np.linspace(-P.motor.voltage, P.motor.voltage, 9):
        for w in np.linspace(-60.0, 60.0, 13):
            mujoco.mj_resetData(m, d)
            d.ctrl[:] = v
            d.qvel[dof] = w
            mujoco.mj_forward(m, d)
            assert d.qfrc_actuator[dof] == pytest.approx(motor_torque(P, v, w),
                                                         abs=1e-5 * P.stall_torque)
            clipped += abs(motor_current(P, v, w, limit=False)) > P.motor.current_limit
    assert clipped >= 20  # the comparison covers the limit, not only eq. (8)'s linear part
    assert hip_torque_limit(P) == torque_limit(P)
