"""The MuJoCo robot: MJCF builder, legs, motors (see ``docs/robot.md``).

Main entry points: :func:`compile_scene` (params + :class:`ModelConfig` -> ``MjModel`` of the
scene, compiled exactly as ``models/scene.xml``), :func:`robot_spec` (the robot as an
``MjSpec``, for scenes that add obstacles), and the element names in
:mod:`hexleap.robot.constants`.
"""

from hexleap.robot.builder import compile_scene, robot_spec, robot_xml, scene_xml
from hexleap.robot.config import ModelConfig

__all__ = ["ModelConfig", "compile_scene", "robot_spec", "robot_xml", "scene_xml"]
