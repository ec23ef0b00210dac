"""The MuJoCo robot: MJCF builder, legs, motors (see ``docs/robot.md``, ``models/README.md``).

Main entry points: :func:`compile_scene` (params + :class:`ModelConfig` -> ``MjModel`` of the
scene, compiled exactly as ``models/scene.xml``), :func:`robot_spec` (the robot as an
``MjSpec``, for scenes that add obstacles), and the element names in
:mod:`hexleap.robot.constants`.

The package face is light: importing :mod:`hexleap.robot` or its constants does not load
MuJoCo; the builder's names load it on first use.
"""

from __future__ import annotations

import importlib

from hexleap.robot.config import ModelConfig

_LAZY = {name: "hexleap.robot.builder"
         for name in ("compile_scene", "robot_spec", "robot_xml", "scene_xml")}

__all__ = ["ModelConfig", "compile_scene", "robot_spec", "robot_xml", "scene_xml"]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
