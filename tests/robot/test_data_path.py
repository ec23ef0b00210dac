"""The data path reads one way: light package faces, no import back up the path."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("mujoco", "numba", "dask", "distributed", "rerun", "matplotlib", "pyarrow")
"""What a light face must not load: the simulator, the compiler, the cluster, the recorder,
the plotter and the table store."""


def _loaded_after(statement: str) -> list[str]:
    code = (f"import sys, json\n{statement}\n"
            f"heavy = {HEAVY!r}\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in heavy "
            "or m.startswith('hexleap.sim'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("statement", [
    "import hexleap.control.buehler_clock",  # needs only the leg names
    "import hexleap.robot",
    "import hexleap.robot.constants, hexleap.robot.config",
    "import hexleap.cli.plan, hexleap.planning.stride_map_file",
    "import hexleap.params, hexleap.config_tables, hexleap.files",
    "import hexleap.sensors.rangefinder, hexleap.robot.mounts",
    "import hexleap.cli; hexleap.cli.build_parser()",  # the command line's start
])
def test_module_does_not_load_a_heavy_library_or_the_simulation(statement):
    assert _loaded_after(statement) == []


def test_robot_package_face_still_offers_the_builder():
    from hexleap import robot
    from hexleap.robot.builder import compile_scene
    assert robot.compile_scene is compile_scene


def test_planner_reads_the_robot_stride_map_as_data():
    loaded = _loaded_after("from hexleap.planning.stride_map_file import robot_stride_map\n"
                           "robot_stride_map()")
    assert loaded == []
