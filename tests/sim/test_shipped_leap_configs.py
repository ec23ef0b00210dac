"""Every shipped leap experiment loads: a sweep's lists of any length, the rest as typed."""

from pathlib import Path

import pytest

from hexleap.sim.leap_trial import has_leap_table, load_leap_config

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
LEAP_CONFIGS = sorted(p for p in EXPERIMENTS.glob("*.toml") if has_leap_table(p))


def test_there_are_leap_configs():
    assert {"hurdle.toml", "ditch.toml", "hurdle_sweep.toml"} <= {p.name for p in LEAP_CONFIGS}


@pytest.mark.parametrize("path", LEAP_CONFIGS, ids=lambda p: p.name)
def test_shipped_leap_config_loads(path):
    _, leap, _ = load_leap_config(path)
    assert len(leap.sweep_seeds) in (0, len(leap.sweep_starts))
    assert all(isinstance(s, int) for s in leap.sweep_seeds)
