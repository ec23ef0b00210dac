"""Batch experiments: deterministic trial specs, bad input, a real Dask LocalCluster, resuming
after kill -9, failures recorded per trial, the running trial kind."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.lab.batch import execute, run_batch
from hexleap.lab.batch_config import load_batch_config
from hexleap.lab.store import ResultStore, table_manifest, trial_path

REPO = Path(__file__).resolve().parents[2]

SYNTHETIC = """
[batch]
trials = {trials}
seed = 7
[trial]
kind = "synthetic"
duration = 2.0
start_distance = 1.2
[set]
"synthetic.raise_in" = [3]
"synthetic.sleep_s" = {sleep}
[vary]
"trial.start_distance" = {{ linspace = [1.1, 1.28, 4] }}
"synthetic.vz" = {{ normal = [1.2, 0.05], min = 1.1, max = 1.3 }}
"synthetic.speed" = {{ uniform = [0.9, 1.1] }}
"""


def _config(tmp_path: Path, trials: int = 6, sleep: float = 0.0, name: str = "syn.toml") -> Path:
    path = tmp_path / name
    path.write_text(SYNTHETIC.format(trials=trials, sleep=sleep))
    return path


# -- trial specs ----------------------------------------------------------------------------------


def test_specs_depend_on_seed_and_index_only_and_draws_respect_their_distributions(tmp_path):
    config = load_batch_config(_config(tmp_path, trials=40))
    specs = [config.spec(i) for i in range(40)]
    again = load_batch_config(_config(tmp_path, trials=3, name="other.toml"))
    assert [config.spec(i) for i in (5, 0, 39)] == [specs[5], specs[0], specs[39]]
    assert again.spec(5) == specs[5]  # the trial count does not change a trial
    assert config.config_hash == again.config_hash  # nor the identity of the batch
    vz = np.array([s.values["synthetic.vz"] for s in specs])
    speed = np.array([s.values["synthetic.speed"] for s in specs])
    assert vz.min() >= 1.1 and vz.max() <= 1.3 and len(set(vz)) == 40
    assert speed.min() >= 0.9 and speed.max() <= 1.1
    starts = [s.start_distance for s in specs]
    assert starts[:5] == pytest.approx([1.1, 1.16, 1.22, 1.28, 1.1])
    assert len({s.seed for s in specs}) == 40
    assert specs[2].experiment["synthetic"]["raise_in"] == [3]


def test_adding_a_drawn_name_leaves_the_other_draws_unchanged(tmp_path):
    base = load_batch_config(_config(tmp_path))
    path = tmp_path / "more.toml"
    path.write_text(_config(tmp_path).read_text()
                    + '"synthetic.height" = { uniform = [0.14, 0.15] }\n')
    more = load_batch_config(path)
    assert base.config_hash != more.config_hash
    for i in range(4):
        a, b = base.spec(i).values, more.spec(i).values
        assert a["synthetic.vz"] == b["synthetic.vz"] and a["synthetic.speed"] == b[
            "synthetic.speed"]


def test_every_holds_a_cycling_entry_for_that_many_trials_and_trial_seed_sets_the_seed(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('[batch]\ntrials = 12\n[trial]\nkind = "synthetic"\n[vary]\n'
                    '"synthetic.speed" = { values = [0.9, 1.0, 1.1], every = 2 }\n'
                    '"synthetic.vz" = { linspace = [1.0, 1.2, 2], every = 6 }\n'
                    '"trial.seed" = { values = [10, 11, 12] }\n')
    config = load_batch_config(path)
    specs = [config.spec(i) for i in range(12)]
    assert [s.values["synthetic.speed"] for s in specs] == [0.9, 0.9, 1.0, 1.0, 1.1, 1.1] * 2
    assert [s.values["synthetic.vz"] for s in specs] == [1.0] * 6 + [1.2] * 6
    assert [s.seed for s in specs] == [10, 11, 12] * 4
    assert all(isinstance(s.seed, int) for s in specs)


def test_leap_start_distance_is_the_trials_start_distance_in_a_leap_trial(tmp_path):
    """In a leap trial the leap starts at the trial's start distance: ``leap.start_distance``
    in [set] or [vary] sets it (it was ignored before), and saying both is refused."""
    base = (REPO / "experiments" / "hurdle.toml").as_posix()
    path = tmp_path / "leap.toml"
    path.write_text(f'base = "{base}"\n[trial]\nkind = "leap"\n[vary]\n'
                    '"leap.start_distance" = { values = [2.95, 3.05] }\n')
    config = load_batch_config(path)
    assert [config.spec(i).start_distance for i in range(3)] == [2.95, 3.05, 2.95]
    from hexleap.lab.kinds import leap_config
    assert leap_config(config.spec(1))[1].start_distance == 3.05
    path.write_text(path.read_text() + '[set]\n"trial.start_distance" = 3.0\n')
    with pytest.raises(HexleapError, match="'leap.start_distance' is 'trial.start_distance'"):
        load_batch_config(path)


@pytest.mark.parametrize("line, message", [
    ('"trial.seed" = { uniform = [0, 10] }', "a seed is given by values or choice"),
    ('"trial.seed" = { values = [1.5] }', "1.5 is not a seed"),
    ('"trial.seed" = { values = [-1] }', "-1.0 is not a seed"),
    ('"synthetic.speed" = { uniform = [0.9, 1.1], every = 2 }', "every = 2 is for linspace"),
    ('"synthetic.speed" = { values = [0.9], every = 0 }', "every = 0 must be in [1, "),
])
def test_bad_seeds_and_every_are_one_line_errors(tmp_path, line, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'[trial]\nkind = "synthetic"\n[vary]\n{line}\n')
    with pytest.raises(HexleapError) as err:
        load_batch_config(path)
    assert message in str(err.value) and "\n" not in str(err.value)


# -- bad input -------------------------------------------------------------------------------------


@pytest.mark.parametrize("text, message", [
    ("[batch\ntrials = 2", "not valid TOML"),
    ("[batch]\ntrials = -1", "[batch] trials = -1 must be in [1, "),
    ('[batch]\nseed = "x"', "[batch] seed = 'x' must be an integer"),
    ("[trial]\nduration = 0", "[trial] duration = 0 must be in (0, 3600] s"),
    ("[trial]\ninstruments = 3", "[trial] instruments = 3 must be a list"),
    ('[trial]\ninstruments = ["camera"]', "instruments: unknown ['camera']; known: markers"),
    ('[trial]\nkind = "synthetic"\n[set]\n"synthetic.speed" = -1.0',
     "[synthetic] speed = -1.0 must be > 0 m/s"),
    ("[batch]\ntrial = 2", "unknown key [batch] 'trial'"),
    ("[trails]\n", "unknown section 'trails'"),
    ('[trial]\nkind = "jump"', "kind = 'jump'"),
    ('[trial]\nkind = "hurdle"', "needs a leap experiment"),
    ('base = "nowhere.toml"', "not found"),
    ('[trial]\nexperiment = "run.toml"',
     "[trial] experiment = 'run.toml' is the old form; write base = \"run.toml\" at the top"),
    ('[vary]\n"params.ground.friction" = { uniform = [1.2, 0.8] }', "low must be below high"),
    ('[vary]\n"params.ground.friction" = { gauss = [1, 0.1] }', "unknown key 'gauss'"),
    ('[vary]\n"friction" = { uniform = [0.8, 1.2] }', "'friction' must be"),
    ('[vary]\n"params.ground.grip" = { uniform = [0.8, 1.2] }', "unknown key [ground] 'grip'"),
    ('[vary]\n"params.ground.friction" = { normal = [-1.0, 0.1] }', "trial 0"),
    ('[vary]\n"gait.slow_angle" = { values = [50.0] }', "unknown key [gait] 'slow_angle'"),
])
def test_bad_config_is_a_one_line_error_with_status_2(tmp_path, capsys, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code = main(["batch", str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert not (tmp_path / "out" / "trials").exists()


def test_a_bad_trial_without_drawn_values_names_no_empty_list(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[trial]\nkind = "synthetic"\n[set]\n"synthetic.speed" = -1.0')
    assert main(["batch", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: trial 0: [synthetic] speed" in err and "()" not in err, err


def test_missing_config_and_unwritable_out_are_one_line_errors(tmp_path, capsys):
    assert main(["batch", str(tmp_path / "none.toml")]) == 2
    assert "not found" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["batch", str(_config(tmp_path, trials=1)), "--out", str(blocker / "sub"),
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write" in err and err.count("\n") == 1, err


def test_a_directory_of_another_config_or_foreign_files_is_refused_and_kept(tmp_path, capsys):
    out = tmp_path / "out"
    store = ResultStore(out)
    store.open({"config_hash": "0" * 64, "config_name": "other"})
    (out / "trials" / "trial_0000.npz").write_bytes(b"someone's result")
    code = main(["batch", str(_config(tmp_path)), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "another config" in err and err.count("\n") == 1
    assert (out / "trials" / "trial_0000.npz").read_bytes() == b"someone's result"
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "cat.jpg").write_bytes(b"meow")
    assert main(["batch", str(_config(tmp_path)), "--out", str(foreign), "--no-progress"]) == 2
    assert "not a hexleap results directory" in capsys.readouterr().err
    assert sorted(p.name for p in foreign.iterdir()) == ["cat.jpg"]


# -- running on Dask, killing, resuming ------------------------------------------------------------


def _table_rows(path: Path) -> list[dict]:
    return pq.read_table(path).to_pylist()


def _in_process_rows(config_path: Path, n: int) -> list[dict]:
    """The rows as one process computes them, without Dask, through the same store."""
    from hexleap.lab.batch import manifest
    from hexleap.lab.store import results_table

    config = load_batch_config(config_path)
    return results_table([execute(config.spec(i)).row for i in range(n)],
                         manifest(config)).to_pylist()


def test_kill_9_then_resume_on_two_workers_gives_the_rows_of_one_process(tmp_path):
    """A subprocess batch on one Dask worker killed with SIGKILL after a few trials, resumed
    on two workers, against the same trials run in this process: the same rows bit for bit;
    no finished trial is run again; a half-written trial file does not count; the raising
    trial is a failed row with its reason."""
    n = 6
    config_path = _config(tmp_path, trials=n, sleep=0.15)

    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-m", "hexleap", "batch", str(config_path),
                             "--out", str(out), "--workers", "1", "--no-progress"],
                            env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while len(list((out / "trials").glob("trial_*.npz"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the batch and its Dask workers, mid-batch
    proc.wait()
    before = {p.name: p.stat().st_ino for p in (out / "trials").glob("trial_*.npz")}
    assert 3 <= len(before) < n
    missing = next(i for i in range(n) if trial_path(out, i).name not in before)
    half = out / "trials" / f".trial_{missing:04d}.npz.abc.tmp"
    half.write_bytes(b"PK\x03\x04 half a zip")

    ran = []
    resumed = run_batch(load_batch_config(config_path), out, workers=2, progress=False,
                        on_result=lambda i, o: ran.append(i))
    assert sorted(ran) == sorted(set(range(n)) - {int(k[6:10]) for k in before})
    assert missing in ran and not half.exists()
    after = {p.name: p.stat().st_ino for p in (out / "trials").glob("trial_*.npz")}
    assert all(after[k] == ino for k, ino in before.items())  # never rewritten
    assert len(after) == n

    rows = _table_rows(resumed.table)
    assert resumed.failed == 1
    assert rows == _in_process_rows(config_path, n)
    assert [r["trial"] for r in rows] == list(range(n))
    failed = [r for r in rows if r["failed"]]
    assert [r["trial"] for r in failed] == [3]
    assert "RuntimeError: synthetic failure in trial 3" in failed[0]["reason"]
    meta = table_manifest(pq.read_table(resumed.table))
    assert meta["config_hash"] == load_batch_config(config_path).config_hash
    assert meta["seed"] == 7 and "synthetic" in meta["config_text"] and meta["hexleap_version"]
    trial = ResultStore(out).load(2)
    assert trial.row == rows[2] and trial.arrays["markers_com"].shape[1] == 3


@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_ends_quietly_and_the_rerun_resumes_with_nothing_lost_or_repeated(
        tmp_path, presses, as_a_terminal_starts_it):
    """Ctrl-C as a terminal sends it, to the whole process group (the batch and its Dask
    workers), once or twice: one line on stderr naming the trials stored and how to resume,
    no traceback from the client or the workers, exit status 130; the rerun runs exactly the
    trials not stored, and the rows are those of one process."""
    n = 12  # seconds of trials left after the third: the signal lands mid-batch on a busy machine
    config_path = _config(tmp_path, trials=n, sleep=0.6)
    out = tmp_path / "interrupted"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-m", "hexleap", "batch", str(config_path),
                             "--out", str(out), "--workers", "2"],
                            env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=as_a_terminal_starts_it)
    deadline = time.monotonic() + 60
    while len(list((out / "trials").glob("trial_*.npz"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    for _ in range(presses):
        os.killpg(proc.pid, signal.SIGINT)
        time.sleep(0.2)
    _, err = proc.communicate(timeout=60)
    before = {p.name: p.stat().st_ino for p in (out / "trials").glob("trial_*.npz")}
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = [ln for ln in err.splitlines() if "%|" not in ln and ln.strip()]  # not the bar
    assert lines == [f"hexleap: interrupted: {len(before)} of {n} trials stored in {out}; "
                     "run the same command again to resume"], err
    assert 3 <= len(before) < n

    ran = []
    resumed = run_batch(load_batch_config(config_path), out, workers=2, progress=False,
                        on_result=lambda i, o: ran.append(i))
    assert sorted(ran) == sorted(set(range(n)) - {int(k[6:10]) for k in before})
    after = {p.name: p.stat().st_ino for p in (out / "trials").glob("trial_*.npz")}
    assert all(after[k] == ino for k, ino in before.items()) and len(after) == n
    assert _table_rows(resumed.table) == _in_process_rows(config_path, n)


# -- the running trial kind (real physics) ---------------------------------------------------------


def test_running_trial_records_the_true_state_and_the_drawn_parameters(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text(f"""
base = "{REPO / 'experiments' / 'run.toml'}"
[trial]
kind = "run"
duration = 0.3
[vary]
"params.ground.friction" = {{ uniform = [0.8, 1.2] }}
""")
    spec = load_batch_config(path).spec(0)
    outcome = execute(spec)
    row, arrays = outcome.row, outcome.arrays
    assert not outcome.failed, row["reason"]
    assert 0.8 <= row["params.ground.friction"] <= 1.2 and row["seed"] == spec.seed
    n = len(arrays["sim_time_s"])
    assert n == 150 and np.all(np.diff(arrays["sim_time_s"]) > 0)
    qpos = arrays["sim_qpos"]
    assert qpos.shape[0] == n and np.allclose(qpos[:, 0:3].mean(0)[2], arrays["sim_com"][:, 2]
                                              .mean(), atol=0.03)
    # the COM rides between the hips, whose paths (rebuilt from the 5 mm-noise markers) are
    # ~2 hip spacings apart along x
    gap = arrays["markers_hip_front"][:, 0] - arrays["markers_hip_rear"][:, 0]
    assert np.all(gap > 0.2) and math.isclose(np.ptp(gap), 0.0, abs_tol=0.04)
    json.dumps(row)  # plain scalars only


# -- the main job ----------------------------------------------------------------------------------


def test_lab_run_writes_batch_and_report_and_says_where_they_are(tmp_path, capsys):
    path = _config(tmp_path, trials=2)
    out = tmp_path / "lab"
    assert main(["lab", "run", str(path), "--out", str(out), "--workers", "1",
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert f"report:    {out / 'report' / 'report.html'}" in text
    assert "recording:" in text  # made, or said why not
    assert (out / "results.parquet").is_file() and (out / "report" / "report.md").is_file()


def test_a_result_that_cannot_be_stored_becomes_a_failed_row_not_a_lost_batch(tmp_path):
    from hexleap.lab.batch import _save
    from hexleap.lab.trial import TrialOutcome

    config = load_batch_config(_config(tmp_path))
    store = ResultStore(tmp_path / "out")
    store.open(manifest_of(config))
    spec = config.spec(1)
    saved = _save(store, spec, TrialOutcome(spec.row(), {"sim_bad": np.array([{}], object)}))
    assert saved.failed and "not storable" in saved.row["reason"]
    assert store.finished() == [1] and store.load(1).row["failed"] is True


def manifest_of(config):
    from hexleap.lab.batch import manifest

    return manifest(config)


def test_a_diverging_running_trial_is_a_failed_row_with_mujocos_reason(tmp_path):
    """A stiff spring, 1 kV and a huge gain at a 2 ms timestep: MuJoCo's bad-qacc warning
    stops the trial; the row says so and the arrays end where the state was still valid."""
    path = tmp_path / "div.toml"
    path.write_text(f"""
base = "{REPO / 'experiments' / 'run.toml'}"
[trial]
kind = "run"
duration = 0.5
instruments = []   # a 1 kHz force plate cannot sample a 2 ms physics step
[set]
"model.timestep" = 0.002
"model.contact_timeconst" = 0.004
"model.hinge_damping_time" = 0.000001
"params.leg.spring_stiffness" = 500.0
"params.motor.voltage" = 1000.0
"gait.kp" = 100000.0
""")
    outcome = execute(load_batch_config(path).spec(0))
    assert outcome.failed and "mjWARN_BADQACC" in outcome.row["reason"]
    assert "BADQACC" in outcome.row["warnings"]
    assert len(outcome.arrays["sim_time_s"]) < 250
    assert np.all(np.isfinite(outcome.arrays["sim_qpos"]))


def test_a_parameter_file_is_read_into_the_spec_so_workers_need_no_files(tmp_path):
    from hexleap.lab.kinds import experiment_config

    (tmp_path / "robot.toml").write_text("[ground]\nfriction = 0.5\n[motor]\nvoltage = 20.0\n")
    (tmp_path / "exp.toml").write_text('params = "robot.toml"\n')
    (tmp_path / "batch.toml").write_text('base = "exp.toml"\n[vary]\n'
                                         '"params.ground.friction" = { values = [0.7] }\n')
    spec = load_batch_config(tmp_path / "batch.toml").spec(0)
    assert "params" not in spec.experiment
    (tmp_path / "robot.toml").unlink()  # what a remote worker sees
    p = experiment_config(spec).params
    assert p.ground.friction == 0.7 and p.motor.voltage == 20.0  # drawn over file over default


def test_a_hurdle_batch_draws_the_world_as_it_draws_the_robot(tmp_path):
    """"scene.hurdle_height" and "run.start_yaw_deg" drawn per trial: the trial's config has
    them, its compiled scene's hurdle is that high, and the row's obstacle size is the
    configured one (not the module default)."""
    from hexleap.lab.kinds import TRIAL_KINDS, leap_config
    from hexleap.lab.leap_kind import _obstacle_size
    from hexleap.robot.scenes import HURDLE

    (tmp_path / "batch.toml").write_text(
        f'base = "{(REPO / "experiments" / "hurdle.toml").as_posix()}"\n'
        '[trial]\nkind = "hurdle"\nduration = 6.0\nstart_distance = 3.0\n'
        '[vary]\n"scene.hurdle_height" = { values = [0.085, 0.1] }\n'
        '"run.start_yaw_deg" = { values = [3.0, -2.0] }\n')
    batch = load_batch_config(tmp_path / "batch.toml")
    for i, (h, yaw) in enumerate([(0.085, 3.0), (0.1, -2.0)]):
        spec = batch.spec(i)
        config, leap, _ = leap_config(spec)
        assert config.scene.hurdle_height == h and config.run.start_yaw_deg == yaw
        assert _obstacle_size(leap.scene, config.scene) == {"obstacle_height": h,
                                                            "obstacle_depth": 0.02}
        m = TRIAL_KINDS["hurdle"].build_model(spec)
        assert 2 * m.geom_size[m.geom(HURDLE).id, 2] == pytest.approx(h)


def test_a_bad_drawn_scene_value_is_a_one_line_error_with_status_2(tmp_path, capsys):
    (tmp_path / "batch.toml").write_text(
        f'base = "{(REPO / "experiments" / "hurdle.toml").as_posix()}"\n'
        '[trial]\nkind = "hurdle"\n[vary]\n"scene.hurdle_height" = { values = [-0.1] }\n')
    code = main(["batch", str(tmp_path / "batch.toml"), "--out", str(tmp_path / "out"),
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "[scene] hurdle_height = -0.1" in err and err.count("\n") == 1, err


def test_a_runners_record_flattens_to_row_scalars():
    from hexleap.lab.trial import flatten_record
    from hexleap.lab.trial import TrialOutcome

    row = flatten_record({"cleared": True, "d_j": np.float64(0.31), "takeoff": {"vx": 1.2},
                          "transitions": [["run", 0.0], ["leap", 1.4]], "note": None})
    assert row == {"cleared": True, "d_j": 0.31, "takeoff_vx": 1.2,
                   "transitions": '[["run", 0.0], ["leap", 1.4]]'}
    TrialOutcome(row)  # all scalars


def test_the_stored_config_carries_its_base_and_a_changed_base_changes_the_hash(tmp_path):
    """A batch stores its config with the base merged in: the stored text rebuilds the same
    trials without the base file (the report re-poses the robot from it), and a change to
    the base -- not only to the batch config's own file -- changes the config hash (so a
    results directory is never extended with trials of another experiment)."""
    import tomllib

    from hexleap.lab.batch_config import batch_config_from_dict

    sub = tmp_path / "sub"
    sub.mkdir()
    (tmp_path / "robot.toml").write_text("[ground]\nfriction = 0.9\n")
    (tmp_path / "exp.toml").write_text('params = "robot.toml"\n[gait]\nkp = 90.0\n')
    (sub / "batch.toml").write_text('base = "../exp.toml"\n[trial]\nkind = "run"\n'
                                    '[set]\n"lab.note" = "x"\n"gait.kd" = 2.5\n[vary]\n'
                                    '"trial.start_distance" = { linspace = [1.0, 1.2, 3] }\n')
    config = load_batch_config(sub / "batch.toml")
    assert [p.name for p in config.bases] == ["exp.toml"]
    assert config.experiment["gait"] == {"kp": 90.0} and config.experiment["params"] == \
        "../robot.toml"
    rebuilt = batch_config_from_dict(tomllib.loads(config.text), sub / "batch.toml")
    (tmp_path / "exp.toml").unlink()  # what a report rebuilding the scene later may see
    assert [rebuilt.spec(i) for i in range(3)] == [config.spec(i) for i in range(3)]
    assert rebuilt.config_hash == config.config_hash
    (tmp_path / "exp.toml").write_text('params = "robot.toml"\n[gait]\nkp = 80.0\n')
    assert load_batch_config(sub / "batch.toml").config_hash != config.config_hash


def test_a_hurdle_batch_of_trials_too_short_to_leap_counts_them_failed(tmp_path, capsys):
    """[trial] duration = 0.01 in a copy of the main job's config: every trial ends before
    its leap's trigger, so every trial is failed with that reason (not "0 failed")."""
    text = (REPO / "experiments" / "lab_default.toml").read_text()
    lines = [f'base = "{(REPO / "experiments" / "hurdle.toml").as_posix()}"'
             if ln.startswith("base =") else
             "duration = 0.01" if ln.startswith("duration =") else ln
             for ln in text.splitlines()]
    path = tmp_path / "short.toml"
    path.write_text("\n".join(lines) + "\n")
    assert main(["batch", str(path), "--out", str(tmp_path / "out"), "--trials", "2",
                 "--workers", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "2 failed" in out, out
    rows = _table_rows(tmp_path / "out" / "results.parquet")
    assert all(r["failed"] and r["reason"].startswith("ended at 0.01 s, before the leap's "
                                                       "trigger") for r in rows), rows
