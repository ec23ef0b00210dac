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
from hexleap.robot.motor import eq8_torque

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
    from hexleap.sensors.rangefinder import BEAM_TILT_DEG
    tilt = np.radians(BEAM_TILT_DEG)
    assert d.site_xmat[ir].reshape(3, 3)[:, 2] == pytest.approx(
        [np.cos(tilt), 0, -np.sin(tilt)], abs=1e-6)
    tops = [d.site_xpos[model.site(s).id][2] for s in C.MARKERS]
    assert min(tops) > d.xpos[model.body(C.CHASSIS).id][2] + P.body.thickness / 2
    assert model.sensor(C.IR_SENSOR).type == mujoco.mjtSensor.mjSENS_RANGEFINDER


def test_dc_motor_torque_is_eq8_over_a_grid_of_voltages_and_speeds():
    m = compile_scene(P, ModelConfig(leg_variant="rigid"))
    d = mujoco.MjData(m)
    dof = m.jnt_dofadr[m.joint(C.hip_joint("front_left")).id]
    volts = np.linspace(-30.0, 30.0, 13)  # beyond the 24 V supply: clipped
    speeds = np.linspace(-35.0, 35.0, 15)  # rad/s, past the no-load speed both ways
    worst = 0.0
    for v in volts:
        for w in speeds:
            mujoco.mj_resetData(m, d)
            d.ctrl[:] = v
            d.qvel[dof] = w
            mujoco.mj_forward(m, d)
            expected = eq8_torque(P, v, w)
            worst = max(worst, abs(d.qfrc_actuator[dof] - expected))
    # the MJCF stores 6 significant digits: agreement to 1e-5 of the stall torque
    assert worst < 1e-5 * P.stall_torque
    # and the torque is not trivially small: stall torque at full voltage
    assert eq8_torque(P, 24.0, 0.0) == pytest.approx(P.stall_torque)


def test_checked_in_models_are_what_the_code_generates():
    for name, text in model_files(P).items():
        path = MODELS / name
        assert path.exists(), f"{path} missing: run `hexleap sim build-models`"
        assert path.read_text() == text, f"{path} is stale: run `hexleap sim build-models`"


def test_scene_file_opens_and_contains_the_robot():
    m = mujoco.MjModel.from_xml_path(str(MODELS / C.SCENE_XML))
    assert m.nu == 6 and m.geom(C.FLOOR).id >= 0 and m.camera(C.TRACKING_CAMERA).id >= 0
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
