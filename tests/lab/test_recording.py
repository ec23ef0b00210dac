"""Rerun recordings: read back with rerun's own reader, every entity is there, and the 3-D
robot in the file is the simulated one (geom positions rebuilt from the logged transforms)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.lab.recording import TIMELINE, check_recording_path, write_recording
from hexleap.lab.instrumented import Instruments, run_instrumented
from hexleap.robot.scenes import HURDLE as HURDLE_NAME
from hexleap.robot.scenes import compile_obstacle_scene
from hexleap.sim.config import ExperimentConfig

DURATION_S = 0.2
RUN_TOML = str(Path(__file__).resolve().parents[2] / "experiments" / "run.toml")


class _PhasedClock:
    """The default clock, reporting a phase that changes once (as a leap controller would)."""

    def __init__(self):
        self.phase = "run"

    def __call__(self, sim):
        self.phase = "run" if sim.time < 0.1 else "leap"
        return sim.voltages(None)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    rr.set_strict_mode(True)  # a logging mistake raises instead of warning
    config = ExperimentConfig()
    model = compile_obstacle_scene("hurdle", config.params, config.model, 0.6)
    out = run_instrumented(config, seed=2, duration=DURATION_S, controller=_PhasedClock(),
                           instruments=Instruments(full_state=True), model=model)
    # a stand-in model prediction: the sim's own COM shifted up 1 cm
    a = out.arrays
    a.update(model_time_s=a["sim_time_s"], model_x=a["sim_com"][:, 0],
             model_z=a["sim_com"][:, 2] + 0.01, model_pitch=a["sim_pitch"], model_vx=a["sim_vx"],
             model_vz=a["sim_vz"], model_pitch_rate=a["sim_pitch_rate"])
    path = tmp_path_factory.mktemp("rec") / "trial.rrd"
    write_recording(path, model, out)
    chunks = {}
    for ch in RrdReader(path).stream():
        chunks.setdefault(ch.entity_path, []).append(ch.to_record_batch())
    return model, out, chunks


def _column(chunks, entity, component):
    for rb in chunks[entity]:
        if component in rb.schema.names:
            return rb
    raise KeyError(f"{entity} has no {component}")


def test_every_promised_entity_is_in_the_file(recorded):
    _, _, chunks = recorded
    need = ["/world/robot/chassis", "/world/robot/chassis/chassis_shell",
            "/world/robot/leg_front_left/leg_front_left_rim0", f"/world/scenery/{HURDLE_NAME}",
            "/world/markers/leds", "/world/markers/com", "/world/grf", "/world/force_plate",
            "/world/com_path/sim", "/world/com_path/model", "/phase",
            "/plots/vx/sim", "/plots/vz/sim", "/plots/pitch_deg/sim", "/plots/vx/model",
            "/plots/pitch_deg/model", "/plots/pitch_deg/markers", "/plots/vx/markers",
            "/plots/grf/z"]
    missing = [e for e in need if e not in chunks]
    assert not missing
    assert "Mesh3D:vertex_positions" in _column(
        chunks, "/world/robot/leg_front_left/leg_front_left_rim0",
        "Mesh3D:vertex_positions").schema.names


def test_series_have_every_sample_on_the_sim_time_timeline(recorded):
    _, out, chunks = recorded
    rb = _column(chunks, "/plots/vx/sim", "Scalars:scalars")
    assert rb.num_rows == len(out.arrays["sim_time_s"])
    assert TIMELINE in rb.schema.names
    vx = np.array([v[0] for v in rb.column("Scalars:scalars").to_pylist()])
    np.testing.assert_allclose(vx, out.arrays["sim_vx"])
    phases = [t[0] for t in _column(chunks, "/phase", "TextLog:text")
              .column("TextLog:text").to_pylist()]
    assert phases == ["run", "leap"]


def test_logged_transforms_put_each_geom_where_mujoco_has_it(recorded):
    """World geom position = body transform (per frame) x geom transform (static)."""
    model, out, chunks = recorded
    rb = _column(chunks, "/world/robot/leg_front_left_seg3", "Transform3D:translation")
    k = rb.num_rows // 2
    t_body = np.array(rb.column("Transform3D:translation").to_pylist()[k][0])
    q_body = np.array(rb.column("Transform3D:quaternion").to_pylist()[k][0])  # xyzw
    geom_rb = _column(chunks, "/world/robot/leg_front_left_seg3/leg_front_left_rim3",
                      "Transform3D:translation")
    t_geom = np.array(geom_rb.column("Transform3D:translation").to_pylist()[0][0])
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, q_body[[3, 0, 1, 2]])
    logged = r.reshape(3, 3) @ t_geom + t_body
    # MuJoCo at the same frame: the frame's time is on the timeline column
    time_s = rb.column(TIMELINE).to_pylist()[k].total_seconds()
    i = int(np.argmin(np.abs(out.arrays["sim_time_s"] - time_s)))
    d = mujoco.MjData(model)
    d.qpos[:] = out.arrays["sim_qpos"][i]
    mujoco.mj_kinematics(model, d)
    np.testing.assert_allclose(logged, d.geom_xpos[model.geom("leg_front_left_rim3").id],
                               atol=1e-6)


def test_sim_run_record_flag_writes_a_recording(tmp_path, capsys):
    path = tmp_path / "run.rrd"
    assert main(["sim", "run", RUN_TOML, "--duration", "0.05", "--record", str(path)]) == 0
    assert f"rerun {path}" in capsys.readouterr().out
    assert "/world/robot/chassis" in {ch.entity_path for ch in RrdReader(path).stream()}


@pytest.mark.parametrize("name", ["trial.txt", "missing_dir/trial.rrd"])
def test_bad_recording_path_is_one_clear_error(tmp_path, name):
    with pytest.raises(HexleapError, match="recording|cannot write"):
        check_recording_path(tmp_path / name)
    assert main(["sim", "run", RUN_TOML, "--duration", "0.05", "--record",
                 str(tmp_path / name)]) == 2


def test_one_recorded_run_gives_the_printed_result(tmp_path):
    """`sim run --record` needs one run: record_trial's result is run_trial's, field for field."""
    from hexleap.lab.recording import record_trial
    from hexleap.sim.config import load_config
    from hexleap.sim.simulation import run_trial

    config = load_config(RUN_TOML).with_changes(run={"measure_after": 0.1})
    outcome = record_trial(config, tmp_path / "run.rrd", duration=0.5)
    plain = run_trial(config, 0.5)
    assert plain.measured and outcome.result == plain
    assert (tmp_path / "run.rrd").stat().st_size > 0
