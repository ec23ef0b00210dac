"""The obstacle's size as settings: a leap experiment's ``[scene]`` table, and its defaults.

The one place the hurdle's and the ditch's sizes are written (the paper's, Sec. V):
:mod:`hexleap.robot.scenes` compiles every scene from a :class:`SceneSettings`, and code with
no experiment in hand (the three-leg model's design, the sagittal model's default obstacle,
the dm_control task) reads :data:`DEFAULT_SCENE` through the names below. No MuJoCo here, so
the models can import it.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexleap.config_tables import check_fields, setting

__all__ = ["DEFAULT_SCENE", "DITCH_WIDTH_M", "HURDLE_DEPTH_M", "HURDLE_HEIGHT_M",
           "SceneSettings"]


@dataclass(frozen=True)
class SceneSettings:
    """The ``[scene]`` table of a leap experiment: the obstacle's size (its kind is ``[leap]
    scene``, its place ``[leap] start_distance``). Every scene is compiled from these."""

    hurdle_height: float = setting(
        0.095, "Height of the hurdle (the paper's, Sec. V: above the robot's 0.082 m ground "
        "clearance; at most 0.3 m, twice the robot's standing height).", unit="m", lo=0.0,
        lo_open=True, hi=0.3)
    hurdle_depth: float = setting(
        0.02, "Depth of the hurdle along the runway (ours: a board; the paper does not give "
        "it; at most 0.5 m, a body length: deeper is a step up, not a hurdle).", unit="m",
        lo=0.0, lo_open=True, hi=0.5)
    ditch_width: float = setting(
        0.4, "Width of the ditch's gap along the runway (the paper's, Sec. V; at most 1 m, two "
        "body lengths).", unit="m", lo=0.0, lo_open=True, hi=1.0)

    def __post_init__(self) -> None:
        check_fields(self, "scene")

    def depth(self, kind: str) -> float:
        """The obstacle's extent along the runway [m], near face to far face (0: flat)."""
        return {"hurdle": self.hurdle_depth, "ditch": self.ditch_width}.get(kind, 0.0)


DEFAULT_SCENE = SceneSettings()
"""The paper's scene. A trial reads its experiment's ``[scene]`` (``config.scene``); the
names below are this default's, for code that has no experiment in hand (the sagittal
model's default obstacle, the dm_control task)."""
HURDLE_HEIGHT_M = DEFAULT_SCENE.hurdle_height
"""The default hurdle's height [m] (:class:`SceneSettings`)."""
HURDLE_DEPTH_M = DEFAULT_SCENE.hurdle_depth
"""The default hurdle's depth along the runway [m] (:class:`SceneSettings`)."""
DITCH_WIDTH_M = DEFAULT_SCENE.ditch_width
"""The default ditch's width [m] (:class:`SceneSettings`)."""
