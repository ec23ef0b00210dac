"""Lab scenes: the robot's scene plus a box hurdle across the runway.

A stopgap until the autonomous-leap work's hurdle and ditch scenes land: the paper's obstacle
(Sec. V, Fig. 11) is a 0.095 m tall block, higher than the robot's 0.082 m standing clearance.
The box is added to the compiled scene's MjSpec (the checked-in models are untouched).
"""

from __future__ import annotations

import mujoco

from hexleap.config_tables import check_number
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import model_assets, scene_xml
from hexleap.robot.config import ModelConfig

HURDLE_NAME = "lab_hurdle"
HURDLE_HEIGHT_M = 0.095
"""The paper's obstacle height [m] (Sec. V)."""
HURDLE_DEPTH_M = 0.05
"""Fore-aft thickness of the block [m] (ours)."""
HURDLE_WIDTH_M = 0.8
"""Across the runway [m] (ours: wider than the robot, narrower than the floor slab)."""


def hurdle_scene(p: RobotParams, config: ModelConfig | None = None, distance: float = 1.0,
                 height: float = HURDLE_HEIGHT_M) -> mujoco.MjModel:
    """The scene with a box hurdle whose near face is ``distance`` m ahead of the start."""
    config = config or ModelConfig()
    check_number("hurdle height", height, lo=0.0, hi=1.0, lo_open=True, hi_open=True, unit="m")
    check_number("hurdle distance", distance, lo=0.0, lo_open=True, unit="m")
    assets = model_assets(p, config)
    spec = mujoco.MjSpec.from_string(scene_xml(p, config), assets)
    spec.assets = assets  # the meshes are read at compile time
    spec.worldbody.add_geom(name=HURDLE_NAME, type=mujoco.mjtGeom.mjGEOM_BOX,
                            pos=[distance + HURDLE_DEPTH_M / 2, 0.0, height / 2],
                            size=[HURDLE_DEPTH_M / 2, HURDLE_WIDTH_M / 2, height / 2],
                            rgba=[0.8, 0.25, 0.25, 1.0])
    return spec.compile()
