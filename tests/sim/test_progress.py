"""Long single commands show their progress on stderr, never on stdout: a bar of simulated
seconds filled by the simulation loop itself (at most a redraw every few tenths of a second),
at once on a terminal, off one only after a few seconds; a forked pool worker never draws
the parent's bar."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hexleap import progress
from hexleap.cli import main

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
RUN_TOML = str(EXPERIMENTS / "run.toml")


@pytest.fixture
def terminal(monkeypatch):
    """stderr counts as a terminal (pytest's capture is not one)."""
    monkeypatch.setattr(progress, "_is_terminal", lambda stream: True)


def test_sim_run_json_keeps_stdout_clean_and_draws_the_bar_on_stderr(terminal, capsys):
    assert main(["sim", "run", RUN_TOML, "--duration", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["duration"] == pytest.approx(1.0)  # stdout: one JSON object
    assert "sim run:" in err and "s simulated" in err
    # redraws are rate-limited (REFRESH_S on a terminal), not one per control tick
    assert err.count("\r") < 50


def test_a_leap_run_fills_its_bar_with_simulated_time(terminal, capsys):
    assert main(["sim", "run", str(EXPERIMENTS / "hurdle.toml"), "--duration", "0.5",
                 "--json"]) == 1  # too short to leap: failed, but the bar ran
    err = capsys.readouterr().err
    assert "sim run (leap):" in err and "/0.5 s simulated" in err


def test_the_simulation_loop_fills_the_bar_with_its_simulated_seconds(terminal):
    from hexleap.sim.config import load_config
    from hexleap.sim.simulation import run_trial

    with progress.simulated(0.6, "test") as bar:
        run_trial(load_config(RUN_TOML), 0.6)
        assert 0.6 - progress.CHUNK_S <= bar.n <= 0.6  # filled in chunks, never past
        progress.meter.add(progress.CHUNK_S)
        assert bar.n == pytest.approx(0.6)
    assert progress.meter is None
    run_trial(load_config(RUN_TOML), 0.05)  # no bar: nothing to fill, nothing drawn


def test_off_a_terminal_a_short_command_draws_no_bar():
    out = subprocess.run([sys.executable, "-m", "hexleap", "sim", "run", RUN_TOML,
                          "--duration", "0.2", "--json"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stderr == "", out.stderr
    json.loads(out.stdout)


def test_off_a_terminal_a_long_command_draws_its_bar_after_a_delay(monkeypatch, capsys):
    monkeypatch.setattr(progress, "SHOW_AFTER_S", 0.0)  # "long" at once
    assert main(["sim", "run", RUN_TOML, "--duration", "0.5", "--json"]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    assert "s simulated" in err


def test_a_forked_child_never_draws_the_parents_bar(terminal):
    with progress.simulated(1.0, "parent"):
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: a pool worker's view
            os.write(write, b"none" if progress.meter is None else b"bar")
            os._exit(0)
        os.waitpid(pid, 0)
        assert os.read(read, 8) == b"none"
        assert progress.meter is not None


def test_stride_map_reports_each_angle_as_it_is_done():
    from hexleap.sim.config import load_config
    from hexleap.sim.stride_map import measure_stride_map

    done = []
    meas = measure_stride_map(load_config(RUN_TOML), angles_deg=(55.0, 60.0, 65.0),
                              duration=2.5, processes=2, on_angle=lambda: done.append(1))
    assert len(done) == 3 and len(meas.strides) == 3


def test_the_calibration_progress_callback_never_stops_the_search():
    """scipy stops differential evolution when its callback returns a true value, and
    tqdm's update() returns True when it redrew."""
    from hexleap.model.calibration.fit import _each_generation

    calls = []
    callback = _each_generation(lambda: calls.append(1) or True)
    assert callback(intermediate_result=None) is None and calls == [1]


def test_off_a_terminal_every_redraw_and_message_is_a_line_of_its_own(monkeypatch, capsys):
    """A log holding both streams (``cmd > log 2>&1``): the bar's redraws and the command's
    messages each on their own line, none run into another, no carriage returns."""
    monkeypatch.setattr(progress, "SHOW_AFTER_S", 0.0)
    monkeypatch.setattr(progress, "LOG_REFRESH_S", 0.0)
    monkeypatch.setattr(sys, "stdout", sys.stderr)  # one log for both
    with progress.bar(None, " step", "design") as b:
        for k in range(3):
            b.write(f"message {k}", file=sys.stdout)
            b.update(1)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert "\r" not in err and [ln for ln in lines if ln.startswith("message")] == [
        "message 0", "message 1", "message 2"]
    bars = [ln for ln in lines if not ln.startswith("message")]
    assert bars and all(ln.startswith("design: ") and ln.count("design:") == 1 for ln in bars)
