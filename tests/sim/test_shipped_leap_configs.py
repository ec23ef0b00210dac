"""Every shipped leap experiment loads: a sweep's lists of any length, the rest as typed."""

from pathlib import Path

import pytest

from hexleap.files import read_config
from hexleap.sim.leap_config import load_leap_config

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
LEAP_CONFIGS = sorted(p for p in EXPERIMENTS.glob("*.toml")
                      if {"leap"} == set(read_config(p)) - {"params", "model", "gait", "run"})


def test_there_are_leap_configs():
    assert {"hurdle.toml", "ditch.toml", "hurdle_sweep.toml"} <= {p.name for p in LEAP_CONFIGS}


@pytest.mark.parametrize("path", LEAP_CONFIGS, ids=lambda p: p.name)
def test_shipped_leap_config_loads(path):
    _, leap, _ = load_leap_config(path)
    assert leap.sweep_seeds is None or len(leap.sweep_seeds) == len(leap.sweep_starts)
    assert all(isinstance(s, int) for s in leap.sweep_seeds or ())


def test_the_hurdle_configs_run_one_robot_and_one_leap():
    """The sweeps and Fig. 10 measure the shipped hurdle trial's leap from other approaches:
    every [leap] key but the start and the sweep lists is hurdle.toml's."""
    from dataclasses import asdict
    _, shipped, _ = load_leap_config(EXPERIMENTS / "hurdle.toml")
    skip = {"start_distance", "sweep_starts", "sweep_seeds"}  # ([run] may differ: the noise)
    others = sorted(EXPERIMENTS.glob("hurdle_sweep*.toml")) + [EXPERIMENTS / "regulation_fig10.toml"]
    assert len(others) >= 10
    for path in others:
        name = path.stem
        _, leap, _ = load_leap_config(path)
        differ = {k for k, v in asdict(leap).items() if k not in skip
                  and v != asdict(shipped)[k]}
        assert not differ, (name, differ)
