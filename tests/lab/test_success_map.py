"""Success maps (``hexleap lab map``): cells count their trials on the batch's Dask path, a map
resumes like a batch, every bad axis or count is a one-line error before any trial, the figure
is written; a leap experiment's and a leap batch's maps are built without running them."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.lab.analysis import success_interval
from hexleap.lab.store import ResultStore, trial_path
from hexleap.lab.success_map import (CSV_NAME, PNG_NAME, map_cells, map_config, parse_axis,
                                     run_map)

REPO = Path(__file__).resolve().parents[2]
EXPERIMENTS = REPO / "experiments"

NOT_CLEARED = [0, 1, 4, 9, 10, 11]
RAISE_IN = [7]
SYNTHETIC = f"""
[batch]
seed = 11
[trial]
kind = "synthetic"
duration = 2.0
start_distance = 1.2
[set]
"synthetic.not_cleared" = {NOT_CLEARED}
"synthetic.raise_in" = {RAISE_IN}
[vary]
"synthetic.vz" = {{ uniform = [1.0, 1.4] }}
"""
"""Trials 0, 1, 4, 9, 10, 11 hit the obstacle, trial 7 raises; ``synthetic.vz`` is drawn, so
an axis on it replaces the draw."""

X = "synthetic.vz=1.1:1.3:3"
Y = "trial.start_distance=1.1:1.3:2"
K = 2


def _config(tmp_path: Path) -> Path:
    path = tmp_path / "syn.toml"
    path.write_text(SYNTHETIC)
    return path


def _map_args(config: Path, out: Path, x: str = X, y: str = Y, k: str = str(K)) -> list[str]:
    return ["lab", "map", str(config), "--x", x, "--y", y, "--trials-per-cell", k,
            "--out", str(out), "--workers", "1", "--no-progress"]


def _expected(ix: int, iy: int, nx: int = 3, k: int = K) -> tuple[int, int]:
    """(trials, cleared) of cell (ix, iy): trial i is in cell ((i // k) % nx, i // (k nx))."""
    first = (iy * nx + ix) * k
    trials = range(first, first + k)
    return k, sum(i not in NOT_CLEARED and i not in RAISE_IN for i in trials)


def test_cells_count_their_trials_and_a_second_run_runs_none(tmp_path, capsys):
    config, out = _config(tmp_path), tmp_path / "map"
    assert main(_map_args(config, out)) == 0
    text = capsys.readouterr().out
    assert "(12 run now, 0 already there)" in text and "1 failed" in text, text
    with open(out / CSV_NAME, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 * 2
    assert list(rows[0])[:4] == ["synthetic.vz", "trial.start_distance", "trials", "cleared"]
    xs, ys = [1.1, 1.2, 1.3], [1.1, 1.3]
    for n, row in enumerate(rows):  # y-major: every x of the first y, then the next
        ix, iy = n % 3, n // 3
        assert math.isclose(float(row["synthetic.vz"]), xs[ix])
        assert math.isclose(float(row["trial.start_distance"]), ys[iy])
        trials, cleared = int(row["trials"]), int(row["cleared"])
        assert (trials, cleared) == _expected(ix, iy), (n, row)
        assert 0 <= cleared <= trials == K
        low, high = float(row["ci_low"]), float(row["ci_high"])
        assert low <= cleared / trials <= high
        ci = success_interval(cleared, trials)  # Clopper-Pearson, to the CSV's 4 places
        assert (low, high) == (round(ci.low, 4), round(ci.high, 4))
        assert (int(row["failed"]) == 1) == (iy == 1 and ix == 0)  # trial 7: cell (0, 1)
    assert "trial 7: RuntimeError" in rows[3]["failures"]
    # 0 of 2 and 2 of 2: the closed forms of the exact interval
    zero = next(r for r in rows if r["cleared"] == "0")
    assert math.isclose(float(zero["ci_high"]), 1 - 0.025 ** 0.5, abs_tol=1e-4)
    full = next(r for r in rows if r["cleared"] == "2")
    assert math.isclose(float(full["ci_low"]), 0.025 ** 0.5, abs_tol=1e-4)

    # each trial ran with its cell's values, whatever the config drew
    table = ResultStore(out).read_table().to_pylist()
    assert sorted(r["trial"] for r in table) == list(range(12))
    for r in table:
        i = r["trial"]
        ix, iy = (i // K) % 3, i // (K * 3)
        assert math.isclose(r["synthetic.vz"], xs[ix]) and math.isclose(r["start_distance"],
                                                                         ys[iy])

    png = out / PNG_NAME
    assert png.is_file() and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # the same map again: nothing runs, nothing is rewritten, the same cells
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "trials").iterdir()}
    before = (out / CSV_NAME).read_text()
    assert main(_map_args(config, out)) == 0
    assert "(0 run now, 12 already there)" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in (out / "trials").iterdir()} == stamps
    assert (out / CSV_NAME).read_text() == before

    # another map (other trials per cell, other axes) into the same directory is refused
    for args in (_map_args(config, out, k="3"), _map_args(config, out, x="synthetic.vz=1:1.3:3")):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert "holds another map or batch" in err and err.count("\n") == 1, err
    assert {p.name: p.stat().st_mtime_ns for p in (out / "trials").iterdir()} == stamps

    # trials lost (a killed map): only those run again, the cells as before
    for i in (2, 8):
        trial_path(out, i).unlink()
    smap = map_config(config, parse_axis("--x", X), parse_axis("--y", Y), K)
    ran = []
    result = run_map(smap, out, workers=1, progress=False, on_result=lambda i, _: ran.append(i))
    assert sorted(ran) == [2, 8] and result.batch.ran == 2
    assert (out / CSV_NAME).read_text() == before


def test_cells_from_rows_count_failed_and_missing_trials(tmp_path):
    smap = map_config(_config(tmp_path), parse_axis("--x", "synthetic.vz=1:2:2"),
                      parse_axis("--y", "synthetic.speed=1:2:3"), 3)
    assert smap.trials == 18 and smap.cell(0) == (0, 0) and smap.cell(3) == (1, 0)
    assert smap.cell(6) == (0, 1) and smap.cell(17) == (1, 2)
    rows = [{"trial": 0, "failed": False, "cleared": True},
            {"trial": 1, "failed": True, "reason": "diverged", "cleared": None},
            {"trial": 2, "failed": False, "cleared": False},
            {"trial": 17, "failed": False, "cleared": True}]
    cells = map_cells(smap, rows)
    assert [(c.ix, c.iy) for c in cells] == [(ix, iy) for iy in range(3) for ix in range(2)]
    first, last = cells[0], cells[-1]
    assert (first.trials, first.cleared, first.failed) == (3, 1, 1)
    assert first.failures == ("trial 1: diverged",)
    assert (last.x, last.y, last.trials, last.cleared) == (2.0, 2.0, 1, 1)
    assert cells[1].trials == 0 and math.isnan(cells[1].share)


@pytest.mark.parametrize("x, y, k, message", [
    ("synthetic.vz=1:2", Y, "2", "--x 'synthetic.vz=1:2': '1:2' must be LO:HI:N, three fields"),
    ("synthetic.vz", Y, "2", "--x 'synthetic.vz' must be KEY=LO:HI:N"),
    ("synthetic.vz=1:2:0", Y, "2", "--x 'synthetic.vz=1:2:0': N 0 must be in [1, 100]"),
    ("synthetic.vz=1:2:101", Y, "2", "N 101 must be in [1, 100]"),
    ("synthetic.vz=1:2:2.5", Y, "2", "N '2.5' is not a whole number"),
    ("synthetic.vz=2:1:3", Y, "2", "LO 2 must be below HI 1 (an axis runs upward)"),
    ("synthetic.vz=1:1:3", Y, "2", "LO 1 must be below HI 1 (one value: N = 1)"),
    ("synthetic.vz=a:2:3", Y, "2", "--x 'synthetic.vz=a:2:3': LO 'a' is not a number"),
    ("synthetic.vz=1:inf:3", Y, "2", "HI 'inf' is not a finite number"),
    (X, "trial.start_distance=1.1:x:2", "2", "--y 'trial.start_distance=1.1:x:2': HI 'x'"),
    ("synthetic.vx=1:2:3", Y, "2", "--x synthetic.vx=1:2:3: unknown key [synthetic] 'vx'"),
    ("vz=1:2:3", Y, "2", "--x 'vz=1:2:3': the key 'vz' must be 'trial.KEY'"),
    ("trial.speed=1:2:3", Y, "2", "the trial settings that can change are"),
    ("trial.seed=1:2:3", Y, "2", "trial.seed is not an axis"),
    (X, "params.ground.friction=0.8:1.2:2", "2", "--y params.ground.friction=0.8:1.2:2: "
     "'params.ground.friction': a synthetic trial has no robot"),
    ("synthetic.vz=-1:1:3", Y, "2", "--x synthetic.vz=-1:1:3: [synthetic] vz = -1.0 must be > 0"),
    (Y, "trial.start_distance=1:2:2", "2", "are the same setting: a map needs two"),
    (X, Y, "0", "--trials-per-cell = 0 must be in [1, 10000]"),
    (X, Y, "-3", "--trials-per-cell = -3 must be in [1, 10000]"),
    (X, Y, "10001", "--trials-per-cell = 10001 must be in [1, 10000]"),
    (X, Y, "two", "argument --trials-per-cell: invalid int value: 'two'"),
    ("synthetic.vz=1:2:100", "synthetic.speed=1:2:100", "101",
     "100 x 100 cells x 101 trials = 1010000 trials; at most 1000000"),
])
def test_bad_axes_and_counts_are_one_line_errors_before_any_trial(tmp_path, capsys, x, y, k,
                                                                  message):
    out = tmp_path / "map"
    try:
        code = main(_map_args(_config(tmp_path), out, x=x, y=y, k=k))
    except SystemExit as exc:  # argparse's own errors (a count that is not a number)
        code = exc.code
    assert code == 2
    captured = capsys.readouterr()
    assert message in captured.err and captured.err.count("\n") == 1, captured.err
    assert not out.exists() and "map:" not in captured.out


@pytest.mark.parametrize("text, message", [
    ("[run]\nduration = 1.0\n", "neither a leap experiment"),
    ('[trial]\nkind = "run"\n', "its 'run' trials say nothing of success"),
    (f'base = "{EXPERIMENTS / "hurdle_sweep.toml"}"\n', "sweep_starts makes it a sweep"),
])
def test_configs_without_a_success_count_are_refused(tmp_path, capsys, text, message):
    config = tmp_path / "c.toml"
    config.write_text(text)
    out = tmp_path / "map"
    assert main(_map_args(config, out, x="trial.duration=1:2:2")) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def test_a_leap_experiments_map_is_bare_leap_trials_with_the_cells_values():
    smap = map_config(EXPERIMENTS / "hurdle.toml",
                      parse_axis("--x", "leap.start_distance=2.92:3.08:3"),
                      parse_axis("--y", "params.ground.friction=0.8:1.2:2"), 2)
    config = smap.config
    assert (smap.source, config.kind, smap.success, config.trials) == (
        "leap experiment", "leap", "cleared", 12)
    assert config.instruments == ()
    for i in range(12):
        spec, (ix, iy) = config.spec(i), smap.cell(i)
        assert math.isclose(spec.start_distance, smap.x.values[ix])
        assert math.isclose(spec.params_overrides["ground"]["friction"], smap.y.values[iy])
    assert len({config.spec(i).seed for i in range(12)}) == 12  # each trial its own seed


def test_a_leap_maps_farther_starts_run_long_enough_to_reach_the_hurdle():
    """From 2 m further out the robot needs 2 m more at its approach speed (0.57 m/s running,
    less while it regulates): the trials run that much longer than the experiment's 7 s."""
    from hexleap.lab.success_map import APPROACH_SPEED_SHARE
    from hexleap.sim.leap_config import load_leap_config, nominal_speed

    config, leap, _ = load_leap_config(EXPERIMENTS / "hurdle.toml")
    near = map_config(EXPERIMENTS / "hurdle.toml", parse_axis("--x", "leap.start_distance=2:2.9:2"),
                      parse_axis("--y", "params.ground.friction=0.8:1.2:2"), 1)
    assert near.config.spec(0).duration == config.run.duration
    far = map_config(EXPERIMENTS / "hurdle.toml", parse_axis("--x", "leap.start_distance=2:5:2"),
                     parse_axis("--y", "params.ground.friction=0.8:1.2:2"), 1)
    extra = (5.0 - leap.start_distance) / (APPROACH_SPEED_SHARE * nominal_speed(leap, config.gait))
    assert far.config.spec(0).duration == pytest.approx(config.run.duration + extra, abs=0.01)
    assert extra > (5.0 - leap.start_distance) / 0.6  # slower than running: margin


def test_a_batch_configs_axis_replaces_its_vary_of_the_same_setting():
    # hurdle_trials.toml varies trial.start_distance; leap.start_distance is that setting
    smap = map_config(EXPERIMENTS / "hurdle_trials.toml",
                      parse_axis("--x", "params.ground.friction=0.9:1.1:2"),
                      parse_axis("--y", "leap.start_distance=2.95:3.05:2"), 1)
    assert (smap.source, smap.config.kind) == ("batch config", "hurdle")
    assert [smap.config.spec(i).start_distance for i in range(4)] == [2.95, 2.95, 3.05, 3.05]
    with pytest.raises(HexleapError, match="--y leap.start_distance=30:31:2: "):
        map_config(EXPERIMENTS / "hurdle_trials.toml",
                   parse_axis("--x", "params.ground.friction=0.9:1.1:2"),
                   parse_axis("--y", "leap.start_distance=30:31:2"), 1)


def test_a_map_runs_on_a_running_scheduler_and_a_bad_address_is_refused_first(tmp_path,
                                                                             capsys):
    from distributed import LocalCluster

    config, out = _config(tmp_path), tmp_path / "map"
    args = _map_args(config, out, x="synthetic.vz=1.1:1.3:2", y="trial.start_distance=1:1:1",
                     k="1")
    assert main([*args, "--scheduler", "tcp://127.0.0.1"]) == 2
    err = capsys.readouterr().err
    assert "must be tcp://HOST:PORT" in err and err.count("\n") == 1, err
    assert not out.exists()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      protocol="tcp", dashboard_address=":0") as cluster:
        assert main([*args, "--scheduler", cluster.scheduler_address]) == 0
    assert "(2 run now, 0 already there)" in capsys.readouterr().out
    with open(out / CSV_NAME, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["synthetic.vz"], r["trials"], r["cleared"]) for r in rows] == [
        ("1.1", "1", "0"), ("1.3", "1", "0")]  # trials 0 and 1 are in NOT_CLEARED
