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
    cfg.write_text('[study]\nkind = "leap_sweep"\nstep = 2\n[study.base]\npitch_deg = -10.0\n'
                   '[study.vary]\nz0 = [0.095, 0.5]\n')
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "mixed.csv")))
    assert rows[0]["ok"] == "True"
    assert rows[1]["ok"] == "False" and "out of reach" in rows[1]["reason"]
