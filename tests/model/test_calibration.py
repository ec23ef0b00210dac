"""Calibration: recovers known parameters from synthetic targets; configs are validated."""

import json

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.model.calibration.config import OptimiserSettings
from hexleap.model.calibration import (CalibrationConfig, Protocol, Target, calibrate,
                                       load_config, observe)
from pathlib import Path

from hexleap.params import default_params, load_params

ROLLING_REFIT = Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml"

TRUE = {"leg.spring_stiffness": 14.0, "motor.resistance": 0.9}
"""A perturbed refit whose two-step leap is clean and whose observables are all defined."""
OBSERVED = ("second_liftoff_front", "second_liftoff_hind", "first_step_distance",
            "second_step_distance")


def _synthetic_config():
    # the rolling-touch-down refit: near it the nominal two-step leap is clean and both parameters
    # show in the observables (on today's gear-14 refit the motors sit at the current limit,
    # where the resistance hardly shows)
    base = load_params(ROLLING_REFIT)
    truth = base.with_overrides({"leg": {"spring_stiffness": TRUE["leg.spring_stiffness"]},
                                 "motor": {"resistance": TRUE["motor.resistance"]}})
    # the fitting machinery is what is tested, on clean leaps of the default
    prot = Protocol(mode="physical")
    obs = observe(truth, prot)
    assert all(np.isfinite(obs[k]) for k in OBSERVED)
    targets = [Target(k, obs[k], scale=abs(obs[k]) * 0.01) for k in OBSERVED]
    free = {"leg.spring_stiffness": (2.0, 20.0), "motor.resistance": (0.5, 1.5)}
    return CalibrationConfig(base, free, {}, prot, targets,
                             {"polish_nfev": 80})


def test_recovers_known_parameters_from_a_perturbed_start():
    cfg = _synthetic_config()
    res = calibrate(cfg, x0=[11.0, 1.15], global_search=False)
    assert res.x[0] == pytest.approx(TRUE["leg.spring_stiffness"], rel=0.02)
    assert res.x[1] == pytest.approx(TRUE["motor.resistance"], rel=0.02)
    assert res.cost < 1e-3
    assert res.on_bound() == []


def test_tied_parameter_follows_its_source():
    cfg = _synthetic_config()
    cfg.tied["motor.torque_constant"] = "motor.back_emf_constant"
    cfg.free = {"motor.back_emf_constant": (0.01, 0.05)}
    p = cfg.params_for([0.031])
    assert p.motor.torque_constant == p.motor.back_emf_constant == 0.031


@pytest.mark.parametrize("text,needle", [
    ('[free]\n"leg.spring_stiffness" = [5.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.1}\n', "lo < hi"),
    ('[free]\n"leg.stiff" = [1.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.1}\n', "leg.stiff"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[targets]\n'
     'flying_high = {value = 0.4, scale = 0.1}\n', "flying_high"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.0}\n',
     r"\[targets\] first_step_distance scale = 0.0 must be > 0"),
    ('[free]\n"leg.spring_stiffness" = ["a", "b"]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.1}\n',
     r"\[free\] leg.spring_stiffness\[0\] = 'a' must be a number"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = "x", scale = 0.1}\n',
     r"\[targets\] first_step_distance value = 'x' must be a number"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.1, kind = "roughly"}\n',
     r"kind = 'roughly'; known: equal, at_least, at_most"),
    ('[params]\nfile = "p.toml"\n[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[targets]\n'
     'first_step_distance = {value = 0.4, scale = 0.1}\n',
     r'\[params\] table is the old form; .* params = "p.toml"'),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[protocol]\nsecond_z0 = "high"\n'
     '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.1}\n',
     r"\[protocol\] second_z0 = 'high' must be a number"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[protocol]\nheight_sweep = 0.1\n'
     '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.1}\n',
     r"\[protocol\] height_sweep = 0.1 must be a list of 2 numbers"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[protocol]\nmode = "fast"\n'
     '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.1}\n',
     r"\[protocol\] mode = 'fast'; known: paper, physical"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[optimiser]\nworkers = 0\n'
     '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.1}\n',
     r"\[optimiser\] workers = 0 must be in \[1, 64\]"),
    ('[free]\n"leg.spring_stiffness" = [1.0, 2.0]\n[optimiser]\nmaxiters = 3\n'
     '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.1}\n',
     r"unknown key \[optimiser\] 'maxiters'"),
])
def test_bad_calibration_config_names_the_problem(tmp_path, text, needle):
    f = tmp_path / "cal.toml"
    f.write_text(text)
    with pytest.raises(HexleapError, match=needle):
        load_config(f)


def test_calibrate_command_writes_report_and_parameter_file(tmp_path, capsys):
    cfg = tmp_path / "cal.toml"
    cfg.write_text('[free]\n"leg.spring_stiffness" = [3.0, 12.0]\n'
                   '[targets]\nsecond_liftoff_front = {value = 0.03, scale = 0.005}\n'
                   'second_step_distance = {value = 0.3, scale = 0.05}\n'
                   '[optimiser]\nmaxiter = 2\npopsize = 4\nworkers = 1\npolish_nfev = 10\n')
    assert main(["model", "calibrate", str(cfg), "--out", str(tmp_path / "out")]) == 0
    report = (tmp_path / "out" / "calibration.md").read_text()
    assert "second_liftoff_front" in report and "leg.spring_stiffness" in report
    assert (tmp_path / "out" / "calibration.png").read_bytes()[:4] == b"\x89PNG"
    # the fitted file is a complete, loadable parameter set
    assert main(["model", "leap", "--params", str(tmp_path / "out" / "calibrated_params.toml"),
                 "--step", "2", "--z0", "0.095", "--pitch-deg", "-10", "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()[-1]
    assert "liftoff_s" in json.loads(out)


def test_a_config_with_a_base_changes_only_the_keys_it_gives(tmp_path):
    """A what-if is its base plus a diff (the one base mechanism of every config): tables
    merge key by key, the what-if's own values win."""
    (tmp_path / "base.toml").write_text(
        '[free]\n"leg.spring_stiffness" = [3.0, 12.0]\n"motor.resistance" = [1.0, 3.0]\n'
        '[targets]\nsecond_liftoff_front = {value = 0.03, scale = 0.005}\n'
        'first_step_distance = {value = 0.4, scale = 0.05}\n[optimiser]\nmaxiter = 5\n')
    (tmp_path / "what_if.toml").write_text(
        'base = "base.toml"\n[targets]\nsecond_step_distance = {value = 0.7, scale = 0.05}\n'
        'first_step_distance = {value = 0.5, scale = 0.05}\n[optimiser]\nseed = 4\n')
    cfg = load_config(tmp_path / "what_if.toml")
    assert list(cfg.free) == ["leg.spring_stiffness", "motor.resistance"]
    assert {t.name: t.value for t in cfg.targets} == {
        "second_liftoff_front": 0.03, "first_step_distance": 0.5, "second_step_distance": 0.7}
    assert (cfg.optimiser.maxiter, cfg.optimiser.seed) == (5, 4)


def test_the_parameter_file_is_relative_to_the_config_that_names_it(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "p.toml").write_text("[body]\nhip_spacing = 0.18\n")
    (sub / "base.toml").write_text(
        'params = "p.toml"\n[free]\n"leg.spring_stiffness" = [3.0, 12.0]\n'
        '[targets]\nfirst_step_distance = {value = 0.4, scale = 0.05}\n')
    (tmp_path / "what_if.toml").write_text('base = "sub/base.toml"\n')
    assert load_config(tmp_path / "what_if.toml").base.body.hip_spacing == 0.18
    assert load_config(sub / "base.toml").base.body.hip_spacing == 0.18


def test_the_running_touchdown_height_is_fitted_like_any_parameter():
    """The first touch-down height is a design choice of the leap: recover it."""
    base = default_params()
    truth = observe(base.with_overrides({"running": {"touchdown_height": 0.112}}))
    targets = [Target("first_step_distance", truth["first_step_distance"], scale=0.001),
               Target("first_apex_rise", truth["first_apex_rise"], scale=0.001)]
    cfg = CalibrationConfig(base, {"running.touchdown_height": (0.105, 0.12)}, {}, Protocol(),
                            targets, {"polish_nfev": 50})
    res = calibrate(cfg, x0=[0.116], global_search=False)
    assert res.x[0] == pytest.approx(0.112, abs=5e-4)


def test_optimiser_counts_must_be_positive(tmp_path):
    cfg = _synthetic_config()
    with pytest.raises(HexleapError, match="workers"):
        calibrate(cfg, workers=-2, maxiter=1)


@pytest.mark.parametrize("flag, value, message", [
    ("--workers", "100000", "workers = 100000 must be in [1, 64]"),  # was 100000 processes
    ("--maxiter", "1000000000", "maxiter = 1000000000 must be in [1, 1000]"),
])
def test_optimiser_counts_are_bounded_before_the_fit(tmp_path, capsys, flag, value, message):
    config = Path(__file__).resolve().parents[2] / "experiments" / "calibration.toml"
    assert main(["model", "calibrate", str(config), "--out", str(tmp_path / "c"), flag,
                 value]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_optimiser_table_counts_are_bounded():
    with pytest.raises(HexleapError, match=r"\[optimiser\] maxiter = 1000000000000 must be"):
        OptimiserSettings(maxiter=10 ** 12)


@pytest.mark.parametrize("path", sorted(
    (Path(__file__).resolve().parents[2] / "experiments").glob("calibration*.toml")),
    ids=lambda p: p.stem)
def test_every_shipped_calibration_config_loads(path):
    cfg = load_config(path)
    assert cfg.free and cfg.targets
