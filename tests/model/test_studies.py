"""The Sec. III study command: every shipped config runs and writes a CSV and a PNG."""

import csv
from pathlib import Path

import pytest

from hexleap.cli import main

CONFIGS = sorted(Path(__file__).resolve().parents[2].glob("experiments/fig*.toml"))


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_shipped_study_writes_csv_and_png(tmp_path, config):
    assert main(["model", "study", str(config), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / f"{config.stem}.csv")))
    assert rows
    png = tmp_path / f"{config.stem}.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fig4_has_at_least_the_nominal_case_clean(tmp_path):
    cfg = [c for c in CONFIGS if c.stem.startswith("fig4")][0]
    main(["model", "study", str(cfg), "--out", str(tmp_path)])
    rows = {float(r["pitch_deg"]): r for r in csv.DictReader(open(tmp_path / f"{cfg.stem}.csv"))}
    assert rows[-10.0]["ok"] == "True"


def test_bad_study_config_is_a_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nkind = "leap_sweep"\n[study.vary]\nwind = [1, 2]\n')
    assert main(["model", "study", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "wind" in err and len(err.strip().splitlines()) == 1


def test_a_failing_case_is_recorded_and_the_others_still_run(tmp_path):
    cfg = tmp_path / "mixed.toml"
    refit = Path(__file__).resolve().parents[2] / "experiments" / "params" / "refit_physical.toml"
    cfg.write_text(f'params = "{refit}"\n[study]\nkind = "leap_sweep"\nstep = 2\n'
                   '[study.base]\npitch_deg = -10.0\n[study.vary]\nz0 = [0.095, 0.5]\n')
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "mixed.csv")))
    assert rows[0]["ok"] == "True"
    assert rows[1]["ok"] == "False" and "apex" in rows[1]["reason"]  # the first flight never reaches 0.5 m


@pytest.mark.parametrize("text,needle", [
    ('[study]\nkind = "leap_sweep"\nstep = "two"\n[study.base]\nz0 = 0.1\n'
     '[study.vary]\npitch_deg = [-7.0]\n', "step"),
    ('[study]\nkind = "leap_sweep"\n[study.base]\nz0 = 0.1\n[study.vary]\npitch_deg = -7.0\n',
     "non-empty list"),
    ('[study]\nkind = "leap_sweep"\n[study.base]\nz0 = "x"\n[study.vary]\npitch_deg = [0.0]\n',
     "z0"),
    ('[study]\nkind = "leg_forces"\ndeflections_deg = "a"\n', "deflections_deg"),
    ('[study]\nkind = "leg_forces"\nleg_angle_deg_range = [0, -10, 1]\n', "must rise"),
    ('study = 3\n', "[study] must be a table"),
    ('[study]\nkind = "leg_forces"\ntorque = inf\n', "[study] torque = inf must be a finite"),
    ('[study]\nkind = "leg_forces"\n[params]\nfile = "p.toml"\n',
     '[params] table is the old form; name the parameter file with a top-level '
     'params = "p.toml"'),
    ('params = 3\n[study]\nkind = "leg_forces"\n', "params = 3 must be a path"),
])
def test_wrongly_typed_study_config_is_a_one_line_error(tmp_path, capsys, text, needle):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    assert main(["model", "study", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_output_directory_that_is_a_file_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("")
    assert main(["model", "study", str(CONFIGS[0]), "--out", str(f)]) == 2
    assert "is an existing file" in capsys.readouterr().err
