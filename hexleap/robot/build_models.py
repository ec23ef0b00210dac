"""Write the checked-in model files (``models/``) from a parameter set: ``rhex.xml``,
``scene.xml`` and the meshes in ``assets/``. ``models/README.md`` and ``CHANGELOG.md`` are
written by people."""

from __future__ import annotations

from pathlib import Path

from hexleap.files import output_dir, write_text
from hexleap.params import RobotParams
from hexleap.robot import constants as C
from hexleap.robot.builder import mesh_files, robot_xml, scene_xml
from hexleap.robot.config import ModelConfig
from hexleap.robot.scenes import obstacle_scene_xml


def model_files(p: RobotParams, config: ModelConfig | None = None) -> dict[str, str]:
    """{path relative to ``models/``: text} of the generated files (default leg: flexible):
    the robot, its scene, the leap's obstacle scenes and the meshes."""

    config = config or ModelConfig()
    files = {C.ROBOT_XML: robot_xml(p, config), C.SCENE_XML: scene_xml(p, config),
             "scene_hurdle.xml": obstacle_scene_xml("hurdle", p, config),
             "scene_ditch.xml": obstacle_scene_xml("ditch", p, config)}
    files.update({f"{C.ASSETS_DIR}/{name}": text for name, text in mesh_files(p, config).items()})
    return files


def write_models(p: RobotParams, out: Path, config: ModelConfig | None = None) -> list[Path]:
    """Write :func:`model_files` under ``out``; mesh files no longer generated are removed
    (so ``assets/`` never holds a stale mesh)."""
    out = output_dir(out)
    files = model_files(p, config)
    assets = output_dir(out / C.ASSETS_DIR)
    for old in assets.glob("*.obj"):
        if f"{C.ASSETS_DIR}/{old.name}" not in files:
            old.unlink()
    paths = []
    for name, text in files.items():
        paths.append(write_text(out / name, text))
    return paths
