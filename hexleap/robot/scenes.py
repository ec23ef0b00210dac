"""Obstacle scenes for the leap: the paper's hurdle and ditch, around the robot's scene.

Both build on :func:`hexleap.robot.builder.scene_xml` (same robot include, floor, light,
cameras) and add named geoms, so that "the robot touched the obstacle" is a contact with a
named geom, measurable every step. Their sizes are a leap experiment's ``[scene]`` table
(:class:`~hexleap.robot.scene_settings.SceneSettings`; the defaults are the paper's):

* ``hurdle``: a rigid box across the runway, ``hurdle_height`` high (the paper's 0.095 m
  obstacle, higher than the robot's ground clearance) and ``hurdle_depth`` deep, with the
  floor's contact and friction. Geom ``hurdle``.
* ``ditch``: the runway becomes two boxes (``runway_near``, ``runway_far``, top at z = 0)
  with a ``ditch_width`` gap; its walls (``ditch_wall_near``, ``ditch_wall_far``: thin
  slabs inside the runways along the gap's vertical faces, from :data:`DITCH_WALL_TOP_M`
  below the top down) and its floor (the scene's ``floor`` plane, :data:`DITCH_DEPTH_M` down)
  are what the robot must not touch. A toe pushing off from, or landing on, the very edge of
  the runway is on the runway (its contact sinks well under a millimetre); a leg that slides
  down a face touches the wall.

The obstacle's near face stands at ``obstacle_x`` in world x (the robot starts at x = 0 with
its front at ``length / 2``: :func:`obstacle_position`); the checked-in files use
:data:`DEFAULT_OBSTACLE_X_M`. A compiled scene's obstacle can be moved along the runway
(:func:`place_obstacle`: a sweep's or a refinement's next start) but never resized: a
different ``[scene]`` is a different compiled scene (:func:`check_scene` says so). The obstacle
is never smaller, softer or non-colliding than stated here.

Moving a geom of a compiled model is safe only when everything MuJoCo derived from its place
at compile time follows it. The narrow phase reads the geom's own position every step, and
:func:`place_obstacle` keeps its bounding sphere and box (``geom_rbound``, ``geom_aabb``) in
step with a changed size; but the mid phase (``mj_collideTree``, used for every body pair
unless both bodies have a single geom, and the world body has several here) first tests the
world body's bounding-volume hierarchy (``bvh_aabb``, built once by the compiler over its
colliding geoms), and a stale node there hides a moved geom from every robot body: after the
ditch moved 10 cm toward the robot a leg pressed into its near wall made no contact at all.
The hurdle scene's hierarchy is the floor plane's infinite box over two leaves, so it was safe
by luck; :func:`place_obstacle` now refits the world body's boxes bottom-up (each leaf its
geom's box, each node the union of its children), and a test checks that a moved obstacle
gives the contacts of one compiled there.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import model_assets, scene_xml
from hexleap.robot.config import ModelConfig
from hexleap.robot.scene_settings import (  # noqa: F401 -- the sizes' names, here too
    DEFAULT_SCENE, DITCH_WIDTH_M, HURDLE_DEPTH_M, HURDLE_HEIGHT_M, SceneSettings)

SCENES = ("flat", "hurdle", "ditch")
HURDLE_WIDTH_M = 1.0
"""Hurdle width across the runway [m] (wider than the robot's lateral drift)."""
DITCH_DEPTH_M = 0.3
"""Ditch depth [m] (ours: deeper than a leg, so a leg in the ditch is a fall)."""
DITCH_WALL_M = 0.01
"""Thickness of the named wall slabs at the gap's faces [m]."""
DITCH_WALL_TOP_M = 0.003
"""The wall slabs start this far below the runway's top [m]: the edge's top is runway."""
RUNWAY_WIDTH_M = 1.5
RUNWAY_NEAR_START_M = -1.0
"""Where the near runway begins [m] (behind the robot's start)."""
RUNWAY_FAR_LENGTH_M = 6.0
CLEARANCE_CAP_M = 0.1
"""A trial's obstacle clearance above this [m] is reported as this (the distance search stops
there): the robot's trial and the sagittal model's both."""
DEFAULT_OBSTACLE_X_M = 3.0
"""Near face of the obstacle in the checked-in scene files [m]."""

HURDLE = "hurdle"
RUNWAY_NEAR, RUNWAY_FAR = "runway_near", "runway_far"
DITCH_WALL_NEAR, DITCH_WALL_FAR = "ditch_wall_near", "ditch_wall_far"
OBSTACLE_GEOMS = {"flat": (), "hurdle": (HURDLE,),
                  "ditch": (DITCH_WALL_NEAR, DITCH_WALL_FAR, C.FLOOR)}
"""Geoms the robot must not touch, per scene."""
GROUND_GEOMS = {"flat": (C.FLOOR,), "hurdle": (C.FLOOR,), "ditch": (RUNWAY_NEAR, RUNWAY_FAR)}
"""Geoms the robot runs on, per scene."""
TOUCH_SENSOR = "touch_{}"
"""Contact sensor (``data="found"``) of an obstacle geom against the whole robot."""
GROUND_SENSOR = "ground_{}"
"""Contact sensor (``data="found pos"``, the deepest contact) of a ground geom against the
whole robot."""
GROUND_SENSOR_DIM = 4
SHELL_GROUND_SENSOR = "shell_{}"
"""Contact sensor (``data="found"``) of a ground geom against the chassis shell alone: the
shell on the floor (the tail strike of a leap's second touch-down)."""


def obstacle_position(p: RobotParams, start_distance: float) -> float:
    """World x of the obstacle's near face [m] when the robot starts ``start_distance`` m
    before it: the robot's COM starts at x = 0 with its front ``length / 2`` ahead."""
    return p.body.length / 2 + start_distance


def _geom(name: str, centre, half, p: RobotParams, config: ModelConfig, rgba: str) -> str:
    """A static box with no contact parameters of its own: the robot's geoms carry the contact
    (friction, solref, solimp at priority 1, models/README.md), so every surface is the same."""
    return (f'    <geom name="{name}" type="box" pos="{centre[0]:.6g} {centre[1]:.6g} '
            f'{centre[2]:.6g}" size="{half[0]:.6g} {half[1]:.6g} {half[2]:.6g}" rgba="{rgba}"/>\n')


def _obstacle_geoms(kind: str, p: RobotParams, config: ModelConfig, x: float,
                    scene: SceneSettings) -> str:
    if kind == "flat":
        return ""
    if kind == "hurdle":
        h, depth = scene.hurdle_height, scene.hurdle_depth
        return _geom(HURDLE, (x + depth / 2, 0.0, h / 2), (depth / 2, HURDLE_WIDTH_M / 2, h / 2),
                     p, config, "0.8 0.2 0.1 1")
    if kind == "ditch":
        d, w, wall = DITCH_DEPTH_M, RUNWAY_WIDTH_M / 2, DITCH_WALL_M
        near_len = x - RUNWAY_NEAR_START_M
        far0 = x + scene.ditch_width
        wz, wh = -(DITCH_WALL_TOP_M + d) / 2, (d - DITCH_WALL_TOP_M) / 2  # wall centre, half
        return "".join([
            _geom(RUNWAY_NEAR, (RUNWAY_NEAR_START_M + near_len / 2, 0, -d / 2),
                  (near_len / 2, w, d / 2), p, config, "0.35 0.35 0.4 1"),
            _geom(DITCH_WALL_NEAR, (x - wall / 2, 0, wz), (wall / 2, w, wh), p, config,
                  "0.8 0.2 0.1 1"),
            _geom(DITCH_WALL_FAR, (far0 + wall / 2, 0, wz),
                  (wall / 2, w, wh), p, config, "0.8 0.2 0.1 1"),
            _geom(RUNWAY_FAR, (far0 + RUNWAY_FAR_LENGTH_M / 2, 0, -d / 2),
                  (RUNWAY_FAR_LENGTH_M / 2, w, d / 2), p, config, "0.35 0.35 0.4 1"),
        ])
    raise HexleapError(f"scene {kind!r}; known: {', '.join(SCENES)}")


def _contact_sensors(kind: str) -> str:
    """MuJoCo ``contact`` sensors (position stage) for every obstacle and ground geom against
    the robot, and for every ground geom against the shell.

    They are evaluated at every physics step, so a touch that begins and ends between two
    500 Hz control ticks is still seen (a graze of the hurdle lasts ~0.5 ms)."""
    rows = [f'    <contact name="{TOUCH_SENSOR.format(g)}" geom1="{g}" subtree2="{C.CHASSIS}" '
            'data="found"/>\n' for g in OBSTACLE_GEOMS[kind]]
    rows += [f'    <contact name="{GROUND_SENSOR.format(g)}" geom1="{g}" '
             f'subtree2="{C.CHASSIS}" data="found pos" reduce="mindist" num="1"/>\n'
             for g in GROUND_GEOMS[kind]]
    rows += [f'    <contact name="{SHELL_GROUND_SENSOR.format(g)}" geom1="{g}" '
             f'geom2="{C.CHASSIS_GEOM}" data="found"/>\n' for g in GROUND_GEOMS[kind]]
    return "  <sensor>\n" + "".join(rows) + "  </sensor>\n"


def obstacle_scene_xml(kind: str, p: RobotParams, config: ModelConfig | None = None,
                       obstacle_x: float = DEFAULT_OBSTACLE_X_M,
                       scene: SceneSettings | None = None) -> str:
    """The scene file with the obstacle: ``scene.xml`` plus named obstacle geoms of the
    ``scene``'s size (default: the paper's)."""
    config = config or ModelConfig()
    scene = scene or DEFAULT_SCENE
    base = scene_xml(p, config)
    if kind == "flat":
        return base
    extra = _obstacle_geoms(kind, p, config, obstacle_x, scene)
    if kind == "ditch":  # the plane is the ditch's floor
        base = base.replace('size="0 0 0.05" type="plane"',
                            f'size="0 0 0.05" type="plane" pos="0 0 {-DITCH_DEPTH_M:.6g}"')
    base = base.replace(f'<mujoco model="{C.MODEL_NAME} scene">',
                        f'<mujoco model="{C.MODEL_NAME} {kind} scene">')
    marker = "  </worldbody>"
    base = base.replace(marker, extra + marker, 1)
    return base.replace("</mujoco>", _contact_sensors(kind) + "</mujoco>", 1)


def compile_obstacle_scene(kind: str, p: RobotParams, config: ModelConfig | None = None,
                           obstacle_x: float = DEFAULT_OBSTACLE_X_M,
                           scene: SceneSettings | None = None) -> mujoco.MjModel:
    """The compiled scene: the robot of ``p`` and ``config`` before an obstacle of the
    ``scene``'s size whose near face is at ``obstacle_x``."""
    config = config or ModelConfig()
    return mujoco.MjModel.from_xml_string(
        obstacle_scene_xml(kind, p, config, obstacle_x, scene), model_assets(p, config))


def obstacle_near_face(m: mujoco.MjModel, kind: str) -> float:
    """World x [m] of the obstacle's near face in a compiled scene (0 for ``flat``)."""
    if kind == "flat":
        return 0.0
    if kind == "hurdle":
        h = m.geom(HURDLE).id
        return float(m.geom_pos[h, 0] - m.geom_size[h, 0])
    near = m.geom(RUNWAY_NEAR).id
    return float(m.geom_pos[near, 0] + m.geom_size[near, 0])


def scene_of(m: mujoco.MjModel, kind: str) -> dict[str, float]:
    """The obstacle's size [m] as a compiled scene has it: ``[scene]`` keys and values."""
    if kind == "hurdle":
        h = m.geom(HURDLE).id
        return {"hurdle_height": float(2 * m.geom_size[h, 2]),
                "hurdle_depth": float(2 * m.geom_size[h, 0])}
    if kind == "ditch":
        near, far = m.geom(DITCH_WALL_NEAR).id, m.geom(DITCH_WALL_FAR).id
        return {"ditch_width": float((m.geom_pos[far, 0] - m.geom_size[far, 0])
                                     - (m.geom_pos[near, 0] + m.geom_size[near, 0]))}
    return {}


SCENE_TOLERANCE_M = 1e-5
"""A compiled scene is the experiment's when its obstacle's sizes agree to this [m] (the MJCF
writes them to 6 significant digits)."""


def check_scene(m: mujoco.MjModel, kind: str, scene: SceneSettings) -> None:
    """A one-line error unless the compiled scene ``m`` holds the ``scene``'s obstacle: an
    obstacle can be moved inside a compiled model, never resized (a different size is a
    different scene, compiled from its settings)."""
    for key, value in scene_of(m, kind).items():
        want = getattr(scene, key)
        if abs(value - want) > SCENE_TOLERANCE_M:
            raise HexleapError(f"[scene] {key} = {want:g} m, but the compiled {kind} scene's is "
                               f"{value:g} m: a different obstacle is a different scene "
                               "(compile it from its settings)")


def place_obstacle(m: mujoco.MjModel, kind: str, obstacle_x: float) -> None:
    """Move the obstacle's near face to ``obstacle_x`` [m] in a compiled scene (no recompile):
    every obstacle geom shifts along x, the near runway ends at the new face, and what MuJoCo
    derived from their places at compile time follows (the near runway's bounding sphere and
    box, the world body's bounding-volume hierarchy: the module's docstring says why)."""
    if kind == "flat":
        return
    if kind not in SCENES:
        raise HexleapError(f"scene {kind!r}; known: {', '.join(SCENES)}")
    dx = obstacle_x - obstacle_near_face(m, kind)
    if kind == "hurdle":
        m.geom_pos[m.geom(HURDLE).id, 0] += dx
    else:
        for name in (DITCH_WALL_NEAR, DITCH_WALL_FAR, RUNWAY_FAR):
            m.geom_pos[m.geom(name).id, 0] += dx
        near = m.geom(RUNWAY_NEAR).id
        near_len = obstacle_x - RUNWAY_NEAR_START_M
        m.geom_pos[near, 0] = RUNWAY_NEAR_START_M + near_len / 2
        m.geom_size[near, 0] = near_len / 2
        m.geom_rbound[near] = float(np.linalg.norm(m.geom_size[near]))
        m.geom_aabb[near, 3:] = m.geom_size[near]
    refit_world_bvh(m)


def refit_world_bvh(m: mujoco.MjModel) -> None:
    """Recompute the world body's bounding-volume hierarchy (``bvh_aabb``: centre and half
    size per node, world frame) from its geoms' places and boxes now, bottom-up: a leaf is its
    geom's box (``geom_aabb`` about ``geom_pos``, turned by ``geom_quat``), a node the box
    around its two children. A plane's infinite leaf is kept. The tree's shape is the
    compiler's; its boxes bound what they hold, so the mid phase passes every pair the narrow
    phase must see (on a freshly compiled model this reproduces the compiler's boxes)."""
    adr, n = int(m.body_bvhadr[0]), int(m.body_bvhnum[0])
    if adr < 0 or n == 0:
        return
    box = m.bvh_aabb
    for k in range(adr + n - 1, adr - 1, -1):  # children after their parent
        left, right = (int(c) for c in m.bvh_child[k])
        if left < 0 and right < 0:
            g = int(m.bvh_nodeid[k])
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                continue
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, m.geom_quat[g])
            rot = rot.reshape(3, 3)
            box[k, :3] = m.geom_pos[g] + rot @ m.geom_aabb[g, :3]
            box[k, 3:] = np.abs(rot) @ m.geom_aabb[g, 3:]
            continue
        kids = [adr + c for c in (left, right) if c >= 0]
        lo = np.min([box[c, :3] - box[c, 3:] for c in kids], axis=0)
        hi = np.max([box[c, :3] + box[c, 3:] for c in kids], axis=0)
        box[k, :3] = (lo + hi) / 2
        box[k, 3:] = (hi - lo) / 2
