"""Closed-loop running: 10 s upright, flight, determinism, warnings, timestep, random voltages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene
from hexleap.robot.config import ModelConfig
from hexleap.params import default_params
from hexleap.sim.config import ExperimentConfig, load_config
from hexleap.sim.simulation import RobotSim, SimulationDiverged, run_trial

RUN_TOML = Path(__file__).resolve().parents[2] / "experiments" / "run.toml"


@pytest.fixture(scope="module")
def ten_seconds():
    return run_trial(load_config(RUN_TOML), 10.0)


def test_runs_ten_seconds_upright_at_rhex_speed_with_a_flight_phase_every_stride(ten_seconds):
    r = ten_seconds
    assert not r.failed and r.warnings == []
    assert r.duration == pytest.approx(10.0, abs=0.01)
    assert r.min_upright > 0.95  # never tilts more than ~18 deg
    assert 0.5 < r.forward_speed < 1.5  # m/s, RHex-class running
    assert 0.10 < r.stride_length < 0.18
    assert r.strides_with_flight >= 0.95 and r.flight_fraction > 0.1
    assert r.max_penetration < 0.003  # contact penetration stays below 3 mm


def test_standing_height_comes_out_of_the_leg_geometry(standing):
    p = default_params()
    sim = standing
    reach = p.leg.radius + p.hip_to_centre  # hip height of an unloaded vertical leg
    hip = sim.root_position()[2]
    assert reach - 0.006 < hip < reach  # legs sag a few mm under the robot's weight
    top, bottom = hip + p.body.thickness / 2, hip - p.body.thickness / 2
    # paper: 0.14 m standing height, 0.082 m clearance; see docs/robot.md for the 1.1 cm gap
    assert abs(top - 0.14) < 0.025 and abs(bottom - 0.082) < 0.025


def test_same_config_and_seed_give_an_identical_trajectory():
    cfg = ExperimentConfig().with_changes(run={"initial_noise": 0.02, "seed": 7})
    a, b = RobotSim(cfg), RobotSim(cfg)
    ta, tb = a.run(1.0), b.run(1.0)
    assert np.array_equal(ta.root_qpos, tb.root_qpos)
    assert np.array_equal(ta.voltage, tb.voltage)
    c = RobotSim(cfg.with_changes(run={"seed": 8})).run(1.0)
    assert not np.array_equal(ta.root_qpos, c.root_qpos)


def test_a_divergence_stops_the_trial_with_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs warnings to ./MUJOCO_LOG.TXT
    sim = RobotSim(ExperimentConfig())
    sim.step()
    sim.data.qvel[0] = np.nan  # what an exploding stiff leg looks like to MuJoCo
    with pytest.raises(SimulationDiverged, match="mjWARN_BAD.*trial is stopped, not reset"):
        sim.step()
    assert sim.data.time > 0.003  # the state was not silently reset to t = 0


def test_a_diverging_config_gives_a_failed_trial_record(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # the flexible leg's stiff hinges at a 2 ms step without contact softening explode
    cfg = ExperimentConfig().with_changes(model={"timestep": 0.002, "contact_timeconst": 0.004},
                                          gait={"kp": 3000.0, "kd": 0.0})
    r = run_trial(cfg, 2.0)
    assert r.failed and r.warnings and r.warnings[0].startswith("mjWARN_")
    assert "diverged" in r.error and r.duration < 2.0


def test_halving_the_timestep_changes_running_speed_by_less_than_5_percent():
    base = ExperimentConfig()
    dt = base.model.timestep
    fine = base.with_changes(model={"timestep": dt / 2})
    v1 = run_trial(base.with_changes(run={"measure_after": 1.5}), 4.0).forward_speed
    v2 = run_trial(fine.with_changes(run={"measure_after": 1.5}), 4.0).forward_speed
    assert v1 > 0.3
    assert abs(v2 - v1) / v1 < 0.05


@pytest.mark.parametrize("variant", ["flexible", "rslip", "rigid"])
def test_scene_survives_random_voltages_without_any_warning(variant):
    # Menagerie-style: the scene under random controls must never warn
    m = compile_scene(default_params(), ModelConfig(leg_variant=variant))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(C.HOME_KEY).id)
    rng = np.random.default_rng(0)
    n_hold = round(0.02 / m.opt.timestep)
    for _ in range(int(3.0 / 0.02)):
        d.ctrl[:] = rng.uniform(-24.0, 24.0, m.nu)
        mujoco.mj_step(m, d, n_hold)
        assert not d.warning.number.any(), [mujoco.mjtWarning(i).name for i in
                                            np.flatnonzero(d.warning.number)]
    assert np.isfinite(d.qpos).all() and d.time == pytest.approx(3.0, abs=1e-6)


def test_cli_run_prints_the_json_record():
    out = subprocess.run([sys.executable, "-m", "hexleap", "sim", "run", str(RUN_TOML),
                          "--duration", "1", "--json"], capture_output=True, text=True,
                         check=True)
    rec = json.loads(out.stdout)
    for key in ("forward_speed", "stride_length", "min_upright", "duration", "warnings"):
        assert key in rec
    assert rec["duration"] == pytest.approx(1.0, abs=0.01) and rec["warnings"] == []


def test_cli_rejects_a_bad_config(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[gait]\nslow_angel_deg = 50\n")
    out = subprocess.run([sys.executable, "-m", "hexleap", "sim", "run", str(bad)],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "slow_angel_deg" in out.stderr


def test_docs_list_every_experiment_config_key_as_the_code_documents_it():
    from hexleap.config_tables import describe
    from hexleap.control import GaitParams
    from hexleap.robot.config import ModelConfig
    from hexleap.robot.scene_settings import SceneSettings
    from hexleap.sim.config import RunSettings
    doc = (Path(__file__).resolve().parents[2] / "docs" / "robot.md").read_text()
    for cls, section in ((ModelConfig, "model"), (GaitParams, "gait"), (RunSettings, "run"),
                         (SceneSettings, "scene")):
        assert describe(cls, section) in doc, f"docs/robot.md [{section}] table is stale"


def test_the_mirrored_start_runs_the_mirrored_gait():
    """The robot is mirror-symmetric (tripod A's legs are B's across the body's mid-plane), so
    starting with B in mid-stance instead of A must give the mirror image of the gait: each
    tripod's touch-down state is what the other one's was, with roll and lateral speed
    reversed. (The gait alternates between two touch-down states, the starting tripod's and
    the other's, which is why the leap may have a sequence per lead tripod: docs/leap.md.)"""
    from hexleap.sim.leap_config import load_leap_config
    from hexleap.sim.running_state import measure_running_state

    config, _, _ = load_leap_config(Path(__file__).resolve().parents[2] / "experiments"
                                    / "hurdle.toml")
    a = measure_running_state(config, duration=5.0).by_tripod
    b = measure_running_state(config.with_changes(run={"first_stance": "B"}),
                              duration=5.0).by_tripod
    for mine, theirs in (("A", "B"), ("B", "A")):
        x, y = a[mine], b[theirs]
        assert x["forward_speed"] == pytest.approx(y["forward_speed"], abs=0.015)
        assert x["pitch_rate_deg_s"] == pytest.approx(y["pitch_rate_deg_s"], abs=3.0)
        assert x["roll_rate_deg_s"] == pytest.approx(-y["roll_rate_deg_s"], abs=3.0)
        assert x["lateral_speed"] == pytest.approx(-y["lateral_speed"], abs=0.02)


def test_a_bad_first_stance_is_named():
    with pytest.raises(HexleapError, match="first_stance = 'C'"):
        ExperimentConfig().with_changes(run={"first_stance": "C"})
