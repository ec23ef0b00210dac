"""Obstacle scenes: the paper's hurdle and ditch are real, named, colliding geoms of the size
the experiment's [scene] gives; a moved obstacle collides exactly as one compiled there; the
driver's current limit clips the motor torque; the checked-in scene files are fresh
(test_model.py)."""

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
    for field in ("geom_pos", "geom_size", "geom_aabb", "geom_rbound", "bvh_aabb"):
        np.testing.assert_allclose(getattr(moved, field), getattr(built, field), atol=1e-12,
                                   err_msg=field)


def test_a_scene_is_compiled_from_its_settings(params):
    """A 0.085 m hurdle is 0.085 m high in MuJoCo (its box geom), a 0.3 m ditch 0.3 m wide."""
    scene = S.SceneSettings(hurdle_height=0.085, hurdle_depth=0.03, ditch_width=0.3)
    m = S.compile_obstacle_scene("hurdle", params, obstacle_x=2.0, scene=scene)
    h = m.geom(S.HURDLE).id
    assert 2 * m.geom_size[h, 2] == pytest.approx(0.085)
    assert 2 * m.geom_size[h, 0] == pytest.approx(0.03)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.geom_xpos[h, 2] + m.geom_size[h, 2] == pytest.approx(0.085)  # on the floor
    assert S.scene_of(m, "hurdle") == pytest.approx({"hurdle_height": 0.085, "hurdle_depth": 0.03})
    ditch = S.compile_obstacle_scene("ditch", params, obstacle_x=2.0, scene=scene)
    assert S.scene_of(ditch, "ditch")["ditch_width"] == pytest.approx(0.3)
    S.check_scene(m, "hurdle", scene)
    S.check_scene(ditch, "ditch", scene)


@pytest.mark.parametrize("kind", ["hurdle", "ditch"])
def test_the_default_scene_is_todays(params, kind):
    """The default [scene] is the paper's 0.095 m by 0.02 m hurdle and 0.4 m ditch, and its
    MJCF is the checked-in scene file's byte for byte (built before the sizes were settings),
    whether the settings are left out or given as the defaults."""
    from pathlib import Path
    assert (S.DEFAULT_SCENE.hurdle_height, S.DEFAULT_SCENE.hurdle_depth,
            S.DEFAULT_SCENE.ditch_width) == (0.095, 0.02, 0.4)
    shipped = (Path(__file__).resolve().parents[2] / "models" / f"scene_{kind}.xml").read_text()
    assert S.obstacle_scene_xml(kind, params) == shipped
    assert S.obstacle_scene_xml(kind, params, scene=S.SceneSettings(0.095, 0.02, 0.4)) == shipped


@pytest.mark.parametrize("table, message", [
    ({"hurdle_height": -0.05}, r"\[scene\] hurdle_height = -0.05 must be in \(0, 0.3\] m"),
    ({"hurdle_height": "high"}, r"\[scene\] hurdle_height = 'high' must be a number"),
    ({"hurdle_height": "0.1"}, r"\[scene\] hurdle_height = '0.1' must be a number"),
    ({"ditch_width": 0}, r"\[scene\] ditch_width = 0 must be in \(0, 1\] m"),
    ({"hurdle_depth": True}, r"\[scene\] hurdle_depth = True must be a number"),
    ({"hurdel_height": 0.1}, r"unknown key \[scene\] 'hurdel_height'; known keys: hurdle_height"),
])
def test_a_bad_scene_setting_is_a_one_line_error(table, message):
    from hexleap.config_tables import from_table
    from hexleap.errors import HexleapError
    with pytest.raises(HexleapError, match=message) as err:
        from_table(S.SceneSettings, table, "scene")
    assert "\n" not in str(err.value)


def test_a_compiled_scene_of_another_size_is_refused(params):
    from hexleap.errors import HexleapError
    m = S.compile_obstacle_scene("hurdle", params, obstacle_x=2.0)
    with pytest.raises(HexleapError, match="hurdle_height = 0.085 m, but the compiled"):
        S.check_scene(m, "hurdle", S.SceneSettings(hurdle_height=0.085))


def _contacts(m, d):
    return sorted((int(c.geom[0]), int(c.geom[1]), round(float(c.dist), 9),
                   *np.round(c.pos, 9)) for c in d.contact[:d.ncon])


def _poses(m, rng, n, x_range):
    """Random robot poses around the obstacle: chassis x and height, six hip angles."""
    hips = [m.jnt_qposadr[m.joint(C.hip_joint(leg)).id] for leg in C.LEGS]
    for _ in range(n):
        yield rng.uniform(*x_range), rng.uniform(-0.02, 0.12), hips, rng.uniform(-np.pi, np.pi, 6)


def _contact_sets(models, poses):
    datas = [mujoco.MjData(m) for m in models]
    for x, z, hips, q in poses:
        out = []
        for m, d in zip(models, datas):
            mujoco.mj_resetDataKeyframe(m, d, m.key(C.HOME_KEY).id)
            d.qpos[0], d.qpos[2] = x, z
            d.qpos[hips] = q
            mujoco.mj_forward(m, d)
            out.append(_contacts(m, d))
        yield out


@pytest.mark.parametrize("kind, x, probe", [("ditch", 1.9, S.DITCH_WALL_NEAR),
                                            ("ditch", 2.15, S.DITCH_WALL_FAR),
                                            ("hurdle", 1.9, S.HURDLE)])
def test_a_moved_obstacle_gives_the_contacts_of_one_compiled_there(params, kind, x, probe):
    """Robot poses around the obstacle (legs in the walls, on the edges, on the hurdle): the
    contacts of the scene compiled at 2.0 m and moved to x are those of the scene compiled at
    x, geom for geom, to the nanometre. Without the world body's refitted bounding-volume
    hierarchy the ditch moved toward the robot hides its near wall from the legs."""
    built = S.compile_obstacle_scene(kind, params, obstacle_x=x)
    moved = S.compile_obstacle_scene(kind, params, obstacle_x=2.0)
    stale = S.compile_obstacle_scene(kind, params, obstacle_x=2.0)
    S.place_obstacle(moved, kind, x)
    boxes = stale.bvh_aabb.copy()
    S.place_obstacle(stale, kind, x)
    stale.bvh_aabb[:] = boxes  # what moving the geoms alone leaves
    g = built.geom(probe).id
    poses = list(_poses(built, np.random.default_rng(0), 120, (x - 0.4, x + 0.6)))
    touching = stale_differs = 0
    for b, m, st in _contact_sets((built, moved, stale), poses):
        assert m == b
        touching += any(g in c[:2] for c in b)
        stale_differs += st != b
    assert touching >= 10  # the poses do touch the moved obstacle
    if (kind, probe) == ("ditch", S.DITCH_WALL_NEAR):
        assert stale_differs >= 10
