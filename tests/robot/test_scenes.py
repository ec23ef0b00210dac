"""Obstacle scenes: the paper's hurdle and ditch are real, named, colliding geoms; the driver's
current limit clips the motor torque; the checked-in scene files are fresh (test_model.py)."""

import mujoco
import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.robot import constants as C
from hexleap.robot import scenes as S



@pytest.fixture(scope="module")
def params():
    return default_params()  # the robot of the leap experiments


def _collides(m, a, b):
    return bool((m.geom_contype[a] & m.geom_conaffinity[b]) or
                (m.geom_contype[b] & m.geom_conaffinity[a]))


def test_hurdle_is_the_papers_and_collides_with_legs_and_shell(params):
    m = S.compile_obstacle_scene("hurdle", params, obstacle_x=2.0)
    h = m.geom(S.HURDLE).id
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    top = d.geom_xpos[h, 2] + m.geom_size[h, 2]
    assert top == pytest.approx(S.HURDLE_HEIGHT_M) and S.HURDLE_HEIGHT_M == 0.095
    assert d.geom_xpos[h, 0] - m.geom_size[h, 0] == pytest.approx(2.0)
    for name in (C.CHASSIS_GEOM, C.segment_geom("front_left", 1)):
        assert _collides(m, h, m.geom(name).id)


def test_place_obstacle_moves_it_without_recompiling(params):
    m = S.compile_obstacle_scene("ditch", params, obstacle_x=2.0)
    S.place_obstacle(m, "ditch", 3.5)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    near = m.geom(S.DITCH_WALL_NEAR).id
    far = m.geom(S.DITCH_WALL_FAR).id
    gap = (d.geom_xpos[far, 0] - m.geom_size[far, 0]) - (d.geom_xpos[near, 0] + m.geom_size[near, 0])
    assert gap == pytest.approx(S.DITCH_WIDTH_M)
    assert d.geom_xpos[near, 0] + m.geom_size[near, 0] == pytest.approx(3.5)
    runway = m.geom(S.RUNWAY_NEAR).id
    assert d.geom_xpos[runway, 0] + m.geom_size[runway, 0] == pytest.approx(3.5)
    far_runway = m.geom(S.RUNWAY_FAR).id
    assert d.geom_xpos[far_runway, 0] - m.geom_size[far_runway, 0] == pytest.approx(3.5 + S.DITCH_WIDTH_M)
    # the walls are the faces below the edge's top: a toe on the edge is on the runway
    for wall in (near, far):
        top = d.geom_xpos[wall, 2] + m.geom_size[wall, 2]
        assert top == pytest.approx(-S.DITCH_WALL_TOP_M)
    assert m.geom(C.FLOOR).pos[2] == pytest.approx(-S.DITCH_DEPTH_M)


def test_robot_stands_on_the_hurdle_scene_floor(params):
    """A robot dropped on the runway settles on it (the obstacle does not disturb the floor)."""
    m = S.compile_obstacle_scene("ditch", params, obstacle_x=2.0)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_step(m, d, 2000)
    assert 0.08 < d.qpos[2] < 0.16


def test_obstacle_scenes_clip_the_stall_torque_at_the_current_limit(params):
    """The scenes carry the robot's motors as built: the driver's current limit binds."""
    m = S.compile_obstacle_scene("hurdle", params)
    d = mujoco.MjData(m)
    d.ctrl[:] = params.motor.voltage
    mujoco.mj_forward(m, d)
    dof = m.jnt_dofadr[m.actuator_trnid[0, 0]]
    mt = params.motor
    limit = mt.current_limit * mt.torque_constant * mt.gear_ratio * mt.gear_efficiency
    assert limit < params.stall_torque
    assert d.qfrc_actuator[dof] == pytest.approx(limit, rel=1e-6)
    d.ctrl[:] = 1.0  # below the limit: eq. (8)
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[dof] == pytest.approx(params.stall_torque / mt.voltage, rel=1e-6)


def test_unknown_scene_is_an_error(params):
    from hexleap.errors import HexleapError
    with pytest.raises(HexleapError):
        S.obstacle_scene_xml("wall", params)


@pytest.mark.parametrize("kind", ["hurdle", "ditch"])
@pytest.mark.parametrize("x", [1.9, 2.3])
def test_a_moved_obstacle_is_the_compiled_one(params, kind, x):
    """place_obstacle leaves the model as compiling it there would, down to the broad phase's
    bounding boxes (a stale box once let toes through the ditch's edge)."""
    moved = S.compile_obstacle_scene(kind, params, obstacle_x=2.0)
    S.place_obstacle(moved, kind, x)
    built = S.compile_obstacle_scene(kind, params, obstacle_x=x)
    for field in ("geom_pos", "geom_size", "geom_aabb", "geom_rbound"):
        np.testing.assert_allclose(getattr(moved, field), getattr(built, field), atol=1e-12,
                                   err_msg=field)
