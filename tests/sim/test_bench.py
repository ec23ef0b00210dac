"""``hexleap sim bench`` on a leap config: the loops it times are the same trial (rates, not
timings, are checked: timing assertions belong in benchmarks)."""

import re
from pathlib import Path

from hexleap.cli import main

HURDLE = Path(__file__).resolve().parents[2] / "experiments" / "hurdle.toml"


def test_leap_bench_runs_the_rounds_it_is_asked_for(tmp_path, capsys):
    cfg = tmp_path / "short.toml"
    cfg.write_text(f'base = "{HURDLE.as_posix()}"\n[run]\nduration = 0.3\n')
    assert main(["sim", "bench", str(cfg), "--rounds", "2"]) == 0
    out = capsys.readouterr().out
    assert "median of 2 rounds" in out
    # 0.3 s at 500 Hz control: 150 ticks, each a whole number of physics steps
    steps = int(re.search(r"physics steps per loop:\s+(\d+)", out)[1])
    assert steps > 0 and steps % 150 == 0
    lo, hi = map(float, re.search(r"range ([0-9.]+)-([0-9.]+)", out).groups())
    assert 0 < lo <= hi


def test_seconds_is_refused_for_a_leap_config(capsys):
    """A leap config is benchmarked over its whole trial; a --seconds it would ignore is a
    one-line error, not a silent other measurement."""
    assert main(["sim", "bench", str(HURDLE), "--seconds", "1"]) == 2
    err = capsys.readouterr().err
    assert "--seconds 1" in err and len(err.strip().splitlines()) == 1
