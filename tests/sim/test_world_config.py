"""The world as configuration: a leap experiment's [scene] sizes the obstacle the trial is
compiled with and measured against, [run] start_yaw_deg turns the robot's start; the defaults
are the shipped experiments' world, and a bad value is a one-line error before any physics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.robot import scenes as S
from hexleap.robot.scene_settings import DEFAULT_SCENE, SceneSettings
from hexleap.sim.config import ExperimentConfig, load_config
from hexleap.sim.leap_config import read_experiment
from hexleap.sim.leap_trial import LeapTrial
from hexleap.sim.simulation import RobotSim

REPO = Path(__file__).resolve().parents[2]
EXPERIMENTS = REPO / "experiments"


def _experiment(tmp_path: Path, base: str, text: str) -> Path:
    path = tmp_path / "world.toml"
    path.write_text(f'base = "{(EXPERIMENTS / base).as_posix()}"\n{text}')
    return path


@pytest.mark.parametrize("name", ["hurdle.toml", "ditch.toml", "hurdle_sweep.toml",
                                  "ditch_sweep.toml", "hurdle_heldout.toml",
                                  "regulation_fig10.toml", "run.toml"])
def test_the_shipped_experiments_keep_todays_world(name):
    config, _, _ = read_experiment(EXPERIMENTS / name)
    assert config.scene == DEFAULT_SCENE == SceneSettings(0.095, 0.02, 0.4)
    assert config.run.start_yaw_deg == 0.0


def test_a_scene_table_sizes_the_trials_obstacle(tmp_path):
    """[scene] hurdle_height = 0.085: the trial's compiled hurdle is 0.085 m high and 0.03 m
    deep, and the far face the analysis measures to is the configured one."""
    path = _experiment(tmp_path, "hurdle.toml",
                       "[scene]\nhurdle_height = 0.085\nhurdle_depth = 0.03\n")
    config, leap, base = read_experiment(path)
    assert config.scene == SceneSettings(hurdle_height=0.085, hurdle_depth=0.03)
    trial = LeapTrial(config, leap, base)
    m = trial.sim.model
    h = m.geom(S.HURDLE).id
    assert 2 * m.geom_size[h, 2] == pytest.approx(0.085)
    assert trial.sim.data.geom_xpos[h, 2] + m.geom_size[h, 2] == pytest.approx(0.085)
    assert m.geom_pos[h, 0] - m.geom_size[h, 0] == pytest.approx(trial.obstacle_x)
    assert trial.obstacle_depth == pytest.approx(0.03)
    assert trial._obstacle_far == pytest.approx(trial.obstacle_x + 0.03)
    trial.move_obstacle(trial.obstacle_x + 0.1)  # a refinement's shift keeps the size
    assert trial._obstacle_far == pytest.approx(trial.obstacle_x + 0.03)
    assert S.scene_of(m, "hurdle") == pytest.approx({"hurdle_height": 0.085,
                                                     "hurdle_depth": 0.03})


def test_a_ditch_width_sizes_the_gap(tmp_path):
    config, leap, base = read_experiment(_experiment(tmp_path, "ditch.toml",
                                                     "[scene]\nditch_width = 0.3\n"))
    trial = LeapTrial(config, leap, base)
    assert S.scene_of(trial.sim.model, "ditch")["ditch_width"] == pytest.approx(0.3)
    assert trial.obstacle_depth == pytest.approx(0.3)


def test_a_compiled_scene_of_another_size_is_not_reused(tmp_path):
    config, leap, base = read_experiment(_experiment(tmp_path, "hurdle.toml",
                                                     "[scene]\nhurdle_height = 0.085\n"))
    default = S.compile_obstacle_scene("hurdle", config.params, config.model, 3.0)
    with pytest.raises(HexleapError, match=r"\[scene\] hurdle_height = 0.085 m, but the "
                                           r"compiled hurdle scene's is 0.095 m"):
        LeapTrial(config, leap, base, model=default)


@pytest.mark.parametrize("base, text, words", [
    ("hurdle.toml", "[scene]\nhurdle_height = -0.05\n", "[scene] hurdle_height = -0.05"),
    ("hurdle.toml", '[scene]\nhurdle_height = "tall"\n', "[scene] hurdle_height = 'tall'"),
    ("hurdle.toml", '[scene]\nhurdle_height = "0.1"\n', "[scene] hurdle_height = '0.1'"),
    ("hurdle.toml", "[scene]\nhurdle_depth = 0.0\n", "[scene] hurdle_depth = 0.0"),
    ("ditch.toml", "[scene]\nditch_width = 2.0\n", "[scene] ditch_width = 2.0"),
    ("hurdle.toml", "[scene]\nhurdle_hight = 0.1\n", "unknown key [scene] 'hurdle_hight'"),
    ("hurdle.toml", "[run]\nstart_yaw_deg = 181.0\n", "[run] start_yaw_deg = 181.0"),
    ("hurdle.toml", "[run]\nstart_yaw_deg = -200\n", "[run] start_yaw_deg = -200"),
    ("hurdle.toml", '[run]\nstart_yaw_deg = "3"\n', "[run] start_yaw_deg = '3'"),
    ("run.toml", "[scene]\nhurdle_height = 0.1\n", "[scene] sizes a leap's obstacle"),
])
def test_a_bad_world_value_is_one_line_naming_the_key_and_value(tmp_path, base, text, words):
    """Read from the file, before anything is compiled or stepped."""
    path = _experiment(tmp_path, base, text)
    with pytest.raises(HexleapError) as err:
        read_experiment(path)
    msg = str(err.value)
    assert "\n" not in msg and words in msg and str(path) in msg, msg


def test_a_scene_table_in_a_running_experiment_is_refused(tmp_path):
    with pytest.raises(HexleapError, match=r"\[scene\] sizes a leap's obstacle"):
        load_config(_experiment(tmp_path, "run.toml", "[scene]\nhurdle_height = 0.1\n"))


def _yaw_deg(quat) -> float:
    w, x, y, z = quat
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def test_start_yaw_turns_the_start_about_the_vertical():
    """start_yaw_deg = 3: the freejoint's quaternion is a 3 deg turn about z, the chassis frame
    where the level start has it, on the floor as high; 0 is the level start, unchanged."""
    today = RobotSim(ExperimentConfig())
    zero = RobotSim(ExperimentConfig().with_changes(run={"start_yaw_deg": 0.0}))
    turned = RobotSim(ExperimentConfig().with_changes(run={"start_yaw_deg": 3.0}))
    a = today.index.root_qpos
    np.testing.assert_array_equal(zero.data.qpos, today.data.qpos)
    np.testing.assert_array_equal(today.data.qpos[a + 3:a + 7], [1.0, 0.0, 0.0, 0.0])
    q = turned.data.qpos[a + 3:a + 7]
    assert _yaw_deg(q) == pytest.approx(3.0, abs=1e-9)
    assert q[1] == q[2] == 0.0  # no roll or pitch
    np.testing.assert_allclose(turned.data.qpos[a:a + 3], today.data.qpos[a:a + 3], atol=1e-9)
    np.testing.assert_array_equal(turned.hip_angles(), today.hip_angles())
    assert turned.lowest_leg_point() == pytest.approx(0.001, abs=1e-9)
    # the IMU sees the same turn
    assert _yaw_deg(turned.body_quat()) == pytest.approx(3.0, abs=1e-6)
    left = RobotSim(ExperimentConfig().with_changes(run={"start_yaw_deg": -180.0}))
    assert abs(_yaw_deg(left.data.qpos[a + 3:a + 7])) == pytest.approx(180.0)


def test_a_trial_starts_turned_and_its_reset_keeps_the_turn(tmp_path):
    config, leap, base = read_experiment(_experiment(tmp_path, "hurdle.toml",
                                                     "[run]\nstart_yaw_deg = 3.0\n"))
    trial = LeapTrial(config, leap, base)
    a = trial.sim.index.root_qpos
    assert _yaw_deg(trial.sim.data.qpos[a + 3:a + 7]) == pytest.approx(3.0, abs=1e-9)
    trial.sim.reset()
    assert _yaw_deg(trial.sim.data.qpos[a + 3:a + 7]) == pytest.approx(3.0, abs=1e-9)
