"""Write the checked-in model files (``models/``) from a parameter set."""

from __future__ import annotations

from pathlib import Path

from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import robot_xml, scene_xml
from hexleap.files import output_dir
from hexleap.robot.config import ModelConfig


def model_files(p: RobotParams, config: ModelConfig | None = None) -> dict[str, str]:
    """{file name: text} of the generated models (the default leg variant, flexible)."""
    from hexleap.robot.scenes import obstacle_scene_xml  # the leap's scenes (issue 9)

    config = config or ModelConfig()
    return {C.ROBOT_XML: robot_xml(p, config), C.SCENE_XML: scene_xml(p, config),
            "scene_hurdle.xml": obstacle_scene_xml("hurdle", p, config),
            "scene_ditch.xml": obstacle_scene_xml("ditch", p, config)}


def write_models(p: RobotParams, out: Path, config: ModelConfig | None = None) -> list[Path]:
    out = output_dir(out)
    paths = []
    for name, text in model_files(p, config).items():
        path = out / name
        path.write_text(text)
        paths.append(path)
    return paths
