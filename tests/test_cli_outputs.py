"""Every CLI option that writes a file or a directory is checked before the work (an
unwritable --plot must not be found only after a minute of work): a one-line error naming the
path, exit status 2, no traceback, and the work never started (each command's work function
is replaced by one that fails the test if called). The check tries to create the file, so it
holds also where ``os.access`` says yes (root, ``/proc``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.files import check_output_file, output_dir, save_figure, writing

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
RUN_TOML = str(EXPERIMENTS / "run.toml")
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
HAS_PROC = Path("/proc").is_dir()


def _no_work(monkeypatch, *targets):
    """Replace each ``module:function`` by one that fails the test if the work starts."""
    import importlib

    def started(*args, **kwargs):
        raise AssertionError("the work started before the output was checked")
    for target in targets:
        module, name = target.split(":")
        monkeypatch.setattr(importlib.import_module(module), name, started)


# (argv before the output path, option, work functions that must not run)
FILE_OUTPUTS = {
    "plan leap --out": (["plan", "leap"], "--out", ["hexleap.planning.leap_design:design_leap"]),
    "plan leap --sequence": (["plan", "leap", "--gait-config", str(EXPERIMENTS / "hurdle.toml")],
                             "--sequence", ["hexleap.planning.leap_design:design_leap"]),
    "sim stride-map --plot": (["sim", "stride-map"], "--plot",
                              ["hexleap.sim.stride_map:measure_stride_map"]),
    "sim stride-map --write": (["sim", "stride-map"], "--write",
                               ["hexleap.sim.stride_map:measure_stride_map"]),
    "sim calibrate-leg --plot": (["sim", "calibrate-leg"], "--plot",
                                 ["hexleap.sim.leg_fit:fit_flexible"]),
    "sim calibrate-leg --write": (["sim", "calibrate-leg"], "--write",
                                  ["hexleap.sim.leg_fit:fit_flexible"]),
    "sim run --record": (["sim", "run", RUN_TOML], "--record",
                         ["hexleap.sim.simulation:run_trial", "hexleap.lab.recording:record_trial"]),
    "sim refine --out": (["sim", "refine", str(EXPERIMENTS / "refine_hurdle.toml")], "--out",
                         ["hexleap.sim.leap_refine:refine"]),
}
DIR_OUTPUTS = {
    "model calibrate --out": (["model", "calibrate", str(EXPERIMENTS / "calibration.toml"),
                               "--maxiter", "1"], "--out",
                              ["hexleap.model.calibration:calibrate"], "calibration.md"),
    "model study --out": (["model", "study", str(EXPERIMENTS / "studies" / "fig5_leg_forces.toml")], "--out",
                          ["hexleap.model.studies:_leg_forces", "hexleap.model.studies:_leap_sweep"],
                          "fig5_leg_forces.png"),
    "sim build-models --out": (["sim", "build-models"], "--out",
                               ["hexleap.robot.build_models:model_files"], None),
    "batch --out": (["batch", str(EXPERIMENTS / "lab_default.toml"), "--no-progress"], "--out",
                    ["hexleap.lab.batch:run_on_client"], None),
    "sim run --out (a sweep)": (["sim", "run", str(EXPERIMENTS / "hurdle_sweep.toml")],
                                "--out", ["hexleap.lab.batch:run_on_client"], None),
    "lab map --out": (["lab", "map", str(EXPERIMENTS / "hurdle.toml"),
                       "--x", "leap.start_distance=2.95:3.05:2",
                       "--y", "params.ground.friction=0.9:1.1:2",
                       "--trials-per-cell", "1", "--no-progress"], "--out",
                      ["hexleap.lab.batch:run_on_client"], "success_map.png"),
}


def _file_targets(tmp_path: Path, suffix: str):
    """Unwritable file paths: (id, path) -- under a missing directory, an existing directory,
    under a file, under /proc (nothing can be created there, root or not), under a read-only
    directory (only meaningful when not root)."""
    (tmp_path / "a_file").write_text("")
    out = [("missing-dir", tmp_path / "no_such_dir" / f"x{suffix}"),
           ("is-a-directory", tmp_path),
           ("under-a-file", tmp_path / "a_file" / f"x{suffix}")]
    if HAS_PROC:
        out.append(("proc", Path(f"/proc/hexleap_test{suffix}")))
    if not ROOT:
        ro = tmp_path / "read_only"
        ro.mkdir()
        ro.chmod(0o555)
        out.append(("read-only-dir", ro / f"x{suffix}"))
    return out


def _suffix(option: str, argv: list[str]) -> str:
    if option == "--record":
        return ".rrd"
    if option == "--plot":
        return ".png"
    if option == "--write":
        return ".toml"
    return ".json"


def _one_line_error(capsys, path) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith("hexleap: error: "), err
    assert str(path) in lines[0], (str(path), lines[0])
    return lines[0]


@pytest.mark.parametrize("name", list(FILE_OUTPUTS))
def test_cli_unwritable_output_file_is_refused_before_the_work(name, tmp_path, monkeypatch,
                                                                capsys):
    argv, option, work = FILE_OUTPUTS[name]
    _no_work(monkeypatch, *work)
    for kind, path in _file_targets(tmp_path, _suffix(option, argv)):
        assert main([*argv, option, str(path)]) == 2, kind
        _one_line_error(capsys, path)
        assert not path.exists() or path.is_dir(), kind
    assert not (tmp_path / "no_such_dir").exists()
    if HAS_PROC:
        assert not Path("/proc/hexleap_test.png").exists()


@pytest.mark.parametrize("name", list(DIR_OUTPUTS))
def test_cli_unwritable_output_directory_is_refused_before_the_work(name, tmp_path, monkeypatch,
                                                                     capsys):
    argv, option, work, report_file = DIR_OUTPUTS[name]
    _no_work(monkeypatch, *work)
    (tmp_path / "a_file").write_text("")
    targets = [("is-a-file", tmp_path / "a_file"), ("under-a-file", tmp_path / "a_file" / "d")]
    if HAS_PROC:
        targets.append(("proc", Path("/proc/hexleap_test_dir")))
    if not ROOT:
        ro = tmp_path / "read_only"
        ro.mkdir()
        ro.chmod(0o555)
        targets.append(("read-only-dir", ro))
    for kind, path in targets:
        assert main([*argv, option, str(path)]) == 2, kind
        _one_line_error(capsys, path)
    if report_file:  # one of the files the command writes in the directory is a directory
        d = tmp_path / "out"
        (d / report_file).mkdir(parents=True)
        assert main([*argv, option, str(d)]) == 2
        assert report_file in _one_line_error(capsys, d / report_file)


def test_cli_running_state_write_is_checked_before_the_runs(tmp_path, monkeypatch, capsys):
    config = tmp_path / "run.toml"
    config.write_text(Path(RUN_TOML).read_text())
    (tmp_path / "state.toml").mkdir()  # where --write would write
    _no_work(monkeypatch, "hexleap.sim.running_state:measure_running_state")
    assert main(["sim", "running-state", str(config), "--write",
                 str(tmp_path / "state.toml")]) == 2
    _one_line_error(capsys, tmp_path / "state.toml")


def test_cli_running_state_writes_the_packages_file_by_default(monkeypatch):
    """A bare --write goes to the planner's default, the package's data file (as a bare
    stride-map --write does), never beside the config."""
    from hexleap.planning.leap_design import ROBOT_RUNNING_STATE_FILE
    checked = []
    monkeypatch.setattr("hexleap.cli.sim.check_output_file",
                        lambda path, flag: (checked.append(Path(path)), _fail())[1])

    def _fail():
        raise HexleapError("stop here")
    assert main(["sim", "running-state", str(RUN_TOML), "--write"]) == 2
    assert checked == [ROBOT_RUNNING_STATE_FILE]


def test_cli_plan_leap_sequence_needs_gait_config_before_the_design(tmp_path, monkeypatch,
                                                                    capsys):
    _no_work(monkeypatch, "hexleap.planning.leap_design:design_leap")
    assert main(["plan", "leap", "--sequence", str(tmp_path / "s.json")]) == 2
    assert "--gait-config" in capsys.readouterr().err
    assert main(["plan", "leap", "--sequence", str(tmp_path / "s.txt"), "--gait-config",
                 str(EXPERIMENTS / "hurdle.toml")]) == 2
    assert "s.txt" in _one_line_error(capsys, tmp_path / "s.txt")
    assert not (tmp_path / "s.json").exists()


def test_cli_stride_map_plot_that_fails_after_the_work_is_one_line(tmp_path, monkeypatch,
                                                                   capsys):
    """The guarded write at the end: the directory goes away during the runs."""
    from hexleap.sim import stride_map as sm

    plot_dir = tmp_path / "plots"
    plot_dir.mkdir()
    plot = plot_dir / "map.png"

    def measured(config, duration, on_angle=None):
        plot_dir.rmdir()
        a = np.array([50.0, 60.0, 70.0])
        return sm.StrideMeasurement(a, 0.002 * a, np.ones(3), np.ones(3), 0.002, 0.0, 1.0,
                                    np.ones(3, bool))
    monkeypatch.setattr(sm, "measure_stride_map", measured)
    assert main(["sim", "stride-map", "--plot", str(plot)]) == 2
    assert "cannot be written" in _one_line_error(capsys, plot)


# --- the one mechanism: hexleap.files ------------------------------------------------------

@pytest.mark.skipif(not HAS_PROC, reason="needs /proc")
def test_check_output_file_tries_instead_of_trusting_os_access():
    # root: os.access says /proc is writable; nothing can be created there
    with pytest.raises(HexleapError, match=r"/proc/x\.png cannot be written"):
        check_output_file("/proc/x.png", "--plot")
    with pytest.raises(HexleapError, match="/proc/version cannot be written"):
        check_output_file("/proc/version")


def test_check_output_file_keeps_an_existing_file_and_leaves_no_new_one(tmp_path):
    old = tmp_path / "old.txt"
    old.write_text("kept")
    assert check_output_file(old) == old and old.read_text() == "kept"
    new = tmp_path / "new.png"
    assert check_output_file(new) == new and not new.exists()


def test_writing_and_save_figure_turn_os_errors_into_one_line(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = tmp_path / "gone" / "x.txt"
    with pytest.raises(HexleapError, match="cannot be written"):
        with writing(path, "--out"):
            path.write_text("x")
    fig = plt.figure()
    with pytest.raises(HexleapError, match="x.png cannot be written"):
        save_figure(fig, tmp_path / "gone" / "x.png")
    assert not plt.fignum_exists(fig.number)


def test_output_dir_checks_the_files_it_will_hold(tmp_path):
    (tmp_path / "d" / "report.md").mkdir(parents=True)
    with pytest.raises(HexleapError, match="report.md is a directory"):
        output_dir(tmp_path / "d", ["report.md"])
    assert output_dir(tmp_path / "e" / "f", ["a.csv"]).is_dir()
    assert not (tmp_path / "e" / "f" / "a.csv").exists()


def test_a_reader_that_stops_early_gets_no_traceback():
    """``hexleap params | head -1``: the command stops quietly when its reader goes away."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "hexleap", "params"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # the reader leaves before the command has printed everything
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
