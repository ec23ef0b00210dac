"""Bad input on the robot, simulation and planning side: a one-line error (exit 2) or an
honest result, never a traceback or a silent wrong answer."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

RUN_TOML = Path(__file__).resolve().parents[2] / "experiments" / "run.toml"


def _hexleap(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hexleap", *args], capture_output=True,
                          text=True, cwd=cwd)


def _one_line_error(out, *words):
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexleap"), out.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize("args", [[], ["model"], ["sim"], ["plan"]])
def test_a_command_without_its_subcommand_prints_the_usage(args):
    out = _hexleap(*args)
    assert out.returncode == 2
    assert out.stderr.startswith("usage: hexleap") and "required" not in out.stderr
    assert "Traceback" not in out.stderr


def test_non_utf8_config_is_a_one_line_error(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("[gait]\n# pas d'\xe9lan\nkp = 100.0\n".encode("latin-1"))
    _one_line_error(_hexleap("sim", "run", str(bad)), "not UTF-8", str(bad))


@pytest.mark.parametrize("cmd", [["sim", "calibrate-leg"], ["sim", "stride-map"]])
def test_unwritable_plot_is_refused_before_any_work(tmp_path, cmd):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    t = time.perf_counter()
    out = _hexleap(*cmd, "--plot", str(blocker / "plot.png"))
    _one_line_error(out, "plot.png", "does not exist")
    assert time.perf_counter() - t < 20  # no fit, no runs (those take a minute or more)


@pytest.mark.parametrize("value", ["1e9", "601", "0", "-1", "nan"])
def test_sim_run_duration_is_bounded(value):
    _one_line_error(_hexleap("sim", "run", str(RUN_TOML), "--duration", value), "--duration",
                    "600" if value != "nan" else "finite")


def test_a_run_shorter_than_its_measuring_window_reports_no_speed():
    out = _hexleap("sim", "run", str(RUN_TOML), "--duration", "0.01", "--json")
    assert out.returncode == 0, out.stderr
    rec = json.loads(out.stdout)
    assert rec["failed"] is False and rec["measured"] is False
    assert rec["forward_speed"] is None and rec["stride_length"] is None
    assert "not measured" in rec["note"]


def test_plan_stride_refuses_an_absurd_distance():
    out = _hexleap("plan", "stride", "--d-m", "1e12", "--d-j", "0.3", "--d-s", "0.125",
                   "--p-inc", "0.36", "--p-dec", "0.12")
    _one_line_error(out, "at most 1000")


def test_build_models_writes_where_it_is_told(tmp_path):
    out = _hexleap("sim", "build-models", "--out", str(tmp_path / "m"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "m" / "rhex.xml").exists() and any((tmp_path / "m" / "assets").glob("*.obj"))
    # the default is models/ in the current directory, not next to the package's source
    out = _hexleap("sim", "build-models", cwd=tmp_path)
    assert out.returncode == 0 and (tmp_path / "models" / "scene.xml").exists()


def test_an_area_that_fails_to_import_is_an_error_not_a_missing_command(monkeypatch):
    from hexleap import cli
    monkeypatch.setattr(cli, "AREAS", [*cli.AREAS, ("no_such_area", "x")])
    with pytest.raises(ModuleNotFoundError, match="hexleap.cli.no_such_area"):
        cli.build_parser()


def test_bench_report_names_the_machine():
    from hexleap.sim.bench import BenchResult, machine_description
    desc = machine_description()
    assert desc.endswith("cores") and desc.split(", ")[-1].split()[0].isdigit()
    assert desc in BenchResult(8000, 1.0, 1.0, 1.0).report()


def test_non_utf8_parameter_file_is_a_one_line_error(tmp_path):
    bad = tmp_path / "params.toml"
    bad.write_bytes("[body]\n# masse \xe0 vide\nmass = 6.2\n".encode("latin-1"))
    _one_line_error(_hexleap("sim", "build-models", "--params", str(bad), "--out",
                             str(tmp_path / "m")), "not UTF-8")


def test_sweep_text_says_why_a_trial_did_not_clear():
    from hexleap.cli.sim import _sweep_line, _sweep_summary

    base = dict(start_distance=3.06, seed=5, failed=False, cleared=False,
                touched_obstacle=["hurdle"], passed_in_flight=False, landed_upright=True,
                obstacle_clearance=-0.0018, d_j=0.3814, second_flight_s=0.22,
                landing_pitch_deg=21.9, resumed_running=False, heading_change_deg=77.2)
    line = _sweep_line(base)
    assert "NOT cleared (touched hurdle; not over it in the second flight)" in line
    assert "-1.8 mm" in line and "did not run on" in line
    no_leap = base | dict(touched_obstacle=[], passed_in_flight=True, landed_upright=False,
                          landing_pitch_deg=None, second_flight_s=None)
    assert "(did not land upright)" in _sweep_line(no_leap)
    assert "landing - deg" in _sweep_line(no_leap)
    crashed = base | dict(failed=True, error="MuJoCo warning: nan in qacc")
    assert "FAILED (MuJoCo warning: nan in qacc)" in _sweep_line(crashed)
    s = _sweep_summary(dict(trials=7, cleared=5, resumed_running=6, d_j_mean=0.37308,
                            d_j_std=0.009, start_span=0.18, landing_pitch_deg_range=[-7.7, 21.9]))
    assert s.startswith("cleared 5 of 7 (71 %)") and "0.373 +- 0.0090 m" in s


def test_takeoff_text_has_units_and_says_what_its_time_counts_from():
    from hexleap.cli.sim import _takeoff_text

    to = dict(t=4.868, x=2.96, z=0.1289, vx=2.52329, vz=0.83195, pitch_deg=0.87191,
              pitch_rate_deg_s=-13.04582)
    text = _takeoff_text(to, "into the trial")
    assert text.startswith("t 4.868 s into the trial")
    assert "vx +2.52 m/s" in text and "pitch rate -13 deg/s" in text
    assert _takeoff_text(None, "into the trial") == "-"


@pytest.mark.parametrize("name, content, message", [
    ("x.json", '{"note": "\xe9lan"}'.encode("latin-1"), "not UTF-8 text"),
    ("x.toml", 'note = "\xe9lan"\n'.encode("latin-1"), "not UTF-8 text"),
    ("x.json", b"", "is empty"),
    ("x.json", b"{q: [", "not valid JSON"),
    ("x.json", None, "is a directory"),
])
def test_a_bad_sequence_file_is_a_one_line_error_naming_it(tmp_path, name, content, message):
    seq = tmp_path / name
    if content is None:
        seq.mkdir()
    else:
        seq.write_bytes(content)
    config = tmp_path / "leap.toml"
    config.write_text(f'[leap]\nscene = "hurdle"\nsequence = "{name}"\n')
    _one_line_error(_hexleap("sim", "run", str(config)), message, name)


def _gait_config(tmp_path, period=0.4):
    path = tmp_path / "gait.toml"
    path.write_text(f"[gait]\nperiod = {period}\n")
    return path


@pytest.mark.parametrize("value", ["2", "0.5", "2.39"])
def test_running_state_too_short_to_measure_names_the_least_duration(tmp_path, value):
    t = time.perf_counter()
    out = _hexleap("sim", "running-state", str(_gait_config(tmp_path)), "--duration", value)
    _one_line_error(out, f"--duration = {value} s", "at least 2.4 s")
    assert "Warning" not in out.stderr and time.perf_counter() - t < 20  # before the run


def test_running_state_at_the_least_duration_measures(tmp_path):
    out = _hexleap("sim", "running-state", str(_gait_config(tmp_path)), "--duration", "2.4")
    assert out.returncode == 0, out.stderr
    assert "[running]" in out.stdout and "Traceback" not in out.stderr


@pytest.mark.parametrize("value", ["2000", "25", "4"])
def test_calibrate_leg_segments_are_bounded(tmp_path, value):
    t = time.perf_counter()
    _one_line_error(_hexleap("sim", "calibrate-leg", "--segments", value), "--segments",
                    value, "[5, 24]")
    assert time.perf_counter() - t < 20
    config = tmp_path / "fine.toml"
    config.write_text(f"[model]\nflex_segments = {value}\n")
    _one_line_error(_hexleap("sim", "run", str(config), "--duration", "0.1"),
                    f"[model] flex_segments = {value} must be")


def test_version_is_one_line_with_mujoco_and_python_without_loading_mujoco():
    import platform

    import mujoco

    import hexleap

    probe = ("import sys\nfrom hexleap.cli import main\ntry:\n    main(['--version'])\n"
             "except SystemExit as exc:\n    print(exc.code, 'mujoco' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    lines = out.stdout.strip().splitlines()
    assert lines == [f"hexleap {hexleap.__version__} (MuJoCo {mujoco.__version__}, Python "
                     f"{platform.python_version()})", "0 False"], out
    assert _hexleap("--version").returncode == 0


@pytest.mark.parametrize("table, message", [
    ("[model]\ntimestep = 1e-9", "[model] timestep = 1e-09 must be in [1e-05, 0.002] s"),
    ("[model]\ncontact_timeconst = 1e308", "contact_timeconst = 1e+308 must be in (0, 0.02] s"),
    ("[gait]\nperiod = 1e308", "[gait] period = 1e+308 must be in (0, 10] s"),
])
def test_absurd_simulation_settings_are_refused_before_the_run(tmp_path, table, message):
    """A 1 ns timestep made 0.3 s of running a hang; a 1e308 s contact time constant let the
    robot run 0.4 m deep in the floor (exit 0); a 1e308 s gait period printed a 309-digit
    half period."""
    config = tmp_path / "absurd.toml"
    config.write_text(table + "\n")
    t = time.perf_counter()
    _one_line_error(_hexleap("sim", "run", str(config), "--duration", "0.3"), message)
    assert time.perf_counter() - t < 20


@pytest.mark.parametrize("args, after_s", [
    (["sim", "stride-map", "--duration", "3"], 3.0),  # a fork pool of 2
    (["model", "calibrate", str(RUN_TOML.parent / "calibration.toml"), "--workers", "2",
      "--out", "{tmp}"], 6.0),  # differential evolution on a pool of 2
])
def test_ctrl_c_in_a_command_with_a_pool_ends_quietly(tmp_path, args, after_s,
                                                      as_a_terminal_starts_it):
    """Ctrl-C as a terminal sends it (to the process group): the pool's workers leave it to
    the command, which says it was interrupted, one line, exit 130."""
    import os
    import signal

    proc = subprocess.Popen([sys.executable, "-m", "hexleap",
                             *[a.format(tmp=tmp_path / "out") for a in args]],
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=as_a_terminal_starts_it)
    time.sleep(after_s)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip() == "hexleap: interrupted", err


@pytest.mark.parametrize("args,words", [
    ([str(RUN_TOML)], ["run.toml", "not a leap experiment"]),
    ([str(RUN_TOML), "--rounds", "0"], ["--rounds", "0"]),
    ([str(RUN_TOML), "--start", "-1"], ["--start", "-1"]),
])
def test_plan_bench_refuses_bad_input_before_any_physics(args, words):
    _one_line_error(_hexleap("plan", "bench", *args), *words)
