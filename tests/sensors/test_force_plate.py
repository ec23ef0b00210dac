"""Force plate: sees only its own patch of floor; bad specs are one clear error. (The standing
robot's weight, impulse and centre of pressure: tests/lab/test_standing_instruments.py.)"""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.params import default_params
from hexleap.robot.builder import compile_scene
from hexleap.sensors.force_plate import ForcePlate, PlateSpec


@pytest.fixture(scope="module")
def model():
    return compile_scene(default_params())


def test_plate_off_the_robot_reads_nothing(model):
    import mujoco
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] -= 0.004  # toes 2 mm into the floor: contacts with force
    mujoco.mj_forward(model, data)
    under = ForcePlate(model).force(data)[0]
    away = ForcePlate(model, PlateSpec(center=(1.0, 0.0))).force(data)[0]
    assert under[2] > 0 and np.all(away == 0)


@pytest.mark.parametrize("kwargs", [{"rate": 3000.0}, {"rate": -1.0}, {"size": (0.4, 0.0)}])
def test_bad_plate_spec_is_one_clear_error(kwargs, model):
    with pytest.raises(HexleapError, match=r"\[instruments.plate\] (rate|size\[1\]) = "):
        ForcePlate(model, PlateSpec(**kwargs))


def test_vectorised_contact_forces_equal_mujocos_mj_contactforce(model):
    import mujoco
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] -= 0.004
    data.qvel[0] = 0.5  # sliding: friction forces too
    mujoco.mj_forward(model, data)
    fast, slow = ForcePlate(model), ForcePlate(model)
    slow._elliptic = False  # the mj_contactForce loop
    a, b = fast.force(data), slow.force(data)
    assert data.ncon > 6 and abs(a[0][0]) > 0.1
    np.testing.assert_allclose(a[0], b[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], rtol=1e-12, atol=1e-12)


def test_the_plate_skips_no_contact_when_the_robot_is_far(model):
    """The plate looks at contacts only while the robot could reach its rectangle: a robot
    stood on the plate's edge, its legs turned every way, is inside that reach."""
    import mujoco
    data = mujoco.MjData(model)
    plate = ForcePlate(model)
    legs = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
            and "hip" in mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
    assert len(legs) == 6
    far = 0.0
    for angle in np.linspace(0, 2 * np.pi, 13):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        for j in legs:
            data.qpos[model.jnt_qposadr[j]] = angle
        mujoco.mj_kinematics(model, data)
        robot = np.flatnonzero(model.geom_bodyid != 0)
        root = data.xpos[plate._root, :2]
        far = max(far, (np.linalg.norm(data.geom_xpos[robot, :2] - root, axis=1)
                        + model.geom_rbound[robot]).max())
    assert far < plate.reach
