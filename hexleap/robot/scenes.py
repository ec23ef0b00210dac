"""Obstacle scenes for the leap: the paper's hurdle and ditch, around the robot's scene.

Both build on :func:`hexleap.robot.builder.scene_xml` (same robot include, floor, light,
cameras) and add named geoms, so that "the robot touched the obstacle" is a contact with a
named geom, measurable every step:

* ``hurdle``: a rigid box across the runway, :data:`HURDLE_HEIGHT_M` high (the paper's
  0.095 m obstacle, higher than the robot's ground clearance) and :data:`HURDLE_DEPTH_M` deep,
  with the floor's contact and friction. Geom ``hurdle``.
* ``ditch``: the runway becomes two boxes (``runway_near``, ``runway_far``, top at z = 0)
  with a :data:`DITCH_WIDTH_M` gap; its walls (``ditch_wall_near``, ``ditch_wall_far``: thin
  slabs inside the runways along the gap's vertical faces, from :data:`DITCH_WALL_TOP_M`
  below the top down) and its floor (the scene's ``floor`` plane, :data:`DITCH_DEPTH_M` down)
  are what the robot must not touch. A toe pushing off from, or landing on, the very edge of
  the runway is on the runway (its contact sinks well under a millimetre); a leg that slides
  down a face touches the wall.

The obstacle's near face stands at ``obstacle_x`` in world x (the robot starts at x = 0 with
its front at ``length / 2``: :func:`obstacle_position`); the checked-in files use :data:`DEFAULT_OBSTACLE_X_M`, and a
trial moves the obstacle (:func:`place_obstacle`) to its configured start distance without
recompiling. The obstacle is never smaller, softer or non-colliding than stated here.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import model_assets, scene_xml
from hexleap.robot.config import ModelConfig

SCENES = ("flat", "hurdle", "ditch")
HURDLE_HEIGHT_M = 0.095
"""The paper's hurdle height [m] (Sec. V)."""
HURDLE_DEPTH_M = 0.02
"""Hurdle depth along the runway [m] (ours: a board; the paper does not give it)."""
HURDLE_WIDTH_M = 1.0
"""Hurdle width across the runway [m] (wider than the robot's lateral drift)."""
DITCH_WIDTH_M = 0.4
"""The paper's ditch width [m] (Sec. V)."""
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


def _obstacle_geoms(kind: str, p: RobotParams, config: ModelConfig, x: float) -> str:
    if kind == "flat":
        return ""
    if kind == "hurdle":
        return _geom(HURDLE, (x + HURDLE_DEPTH_M / 2, 0.0, HURDLE_HEIGHT_M / 2),
                     (HURDLE_DEPTH_M / 2, HURDLE_WIDTH_M / 2, HURDLE_HEIGHT_M / 2), p, config,
                     "0.8 0.2 0.1 1")
    if kind == "ditch":
        d, w, wall = DITCH_DEPTH_M, RUNWAY_WIDTH_M / 2, DITCH_WALL_M
        near_len = x - RUNWAY_NEAR_START_M
        far0 = x + DITCH_WIDTH_M
        wz, wh = -(DITCH_WALL_TOP_M + d) / 2, (d - DITCH_WALL_TOP_M) / 2  # wall centre, half
        return "".join([
            _geom(RUNWAY_NEAR, (RUNWAY_NEAR_START_M + near_len / 2, 0, -d / 2),
                  (near_len / 2, w, d / 2), p, config, "0.35 0.35 0.4 1"),
            _geom(DITCH_WALL_NEAR, (x - wall / 2, 0, wz), (wall / 2, w, wh), p, config,
                  "0.8 0.2 0.1 1"),
            _geom(DITCH_WALL_FAR, (x + DITCH_WIDTH_M + wall / 2, 0, wz),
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
                       obstacle_x: float = DEFAULT_OBSTACLE_X_M) -> str:
    """The scene file with the obstacle: ``scene.xml`` plus named obstacle geoms."""
    config = config or ModelConfig()
    base = scene_xml(p, config)
    if kind == "flat":
        return base
    extra = _obstacle_geoms(kind, p, config, obstacle_x)
    if kind == "ditch":  # the plane is the ditch's floor
        base = base.replace('size="0 0 0.05" type="plane"',
                            f'size="0 0 0.05" type="plane" pos="0 0 {-DITCH_DEPTH_M:.6g}"')
    base = base.replace(f'<mujoco model="{C.MODEL_NAME} scene">',
                        f'<mujoco model="{C.MODEL_NAME} {kind} scene">')
    marker = "  </worldbody>"
    base = base.replace(marker, extra + marker, 1)
    return base.replace("</mujoco>", _contact_sensors(kind) + "</mujoco>", 1)


def compile_obstacle_scene(kind: str, p: RobotParams, config: ModelConfig | None = None,
                           obstacle_x: float = DEFAULT_OBSTACLE_X_M) -> mujoco.MjModel:
    config = config or ModelConfig()
    return mujoco.MjModel.from_xml_string(obstacle_scene_xml(kind, p, config, obstacle_x),
                                          model_assets(p, config))


def place_obstacle(m: mujoco.MjModel, kind: str, obstacle_x: float) -> None:
    """Move the obstacle's near face to ``obstacle_x`` [m] in a compiled scene (no recompile)."""
    if kind == "flat":
        return
    if kind == "hurdle":
        m.geom_pos[m.geom(HURDLE).id, 0] = obstacle_x + HURDLE_DEPTH_M / 2
        return
    wall = DITCH_WALL_M
    near = m.geom(RUNWAY_NEAR).id
    near_len = obstacle_x - RUNWAY_NEAR_START_M
    m.geom_pos[near, 0] = RUNWAY_NEAR_START_M + near_len / 2
    m.geom_size[near, 0] = near_len / 2
    m.geom_pos[m.geom(DITCH_WALL_NEAR).id, 0] = obstacle_x - wall / 2
    m.geom_pos[m.geom(DITCH_WALL_FAR).id, 0] = obstacle_x + DITCH_WIDTH_M + wall / 2
    m.geom_pos[m.geom(RUNWAY_FAR).id, 0] = (obstacle_x + DITCH_WIDTH_M
                                            + RUNWAY_FAR_LENGTH_M / 2)
    # broad phase: keep the bounding radius and box in step with the new size (a stale box
    # shorter than the runway lets toes near its edge through the broad phase)
    m.geom_rbound[near] = float(np.linalg.norm(m.geom_size[near]))
    m.geom_aabb[near, 3:] = m.geom_size[near]


