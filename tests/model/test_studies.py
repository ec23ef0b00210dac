"""The Sec. III study command: every shipped config runs and writes a CSV and a PNG."""

import csv
from pathlib import Path

import pytest

from hexleap.cli import main

CONFIGS = sorted(Path(__file__).resolve().parents[2].glob("experiments/studies/fig*.toml"))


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


# --- the study tables are config_tables settings ------------------------------------------

def _toml_study(config):
    """The config's [study] table as it is read (its base, if any, merged in)."""
    from hexleap.files import read_config
    return read_config(config)["study"]


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_every_shipped_study_config_loads_with_every_key_taken(config):
    from hexleap.model.studies import STUDY_KINDS, LeapSweep, load_study
    study = load_study(config)
    table = _toml_study(config)
    s = study.settings
    assert type(s) is STUDY_KINDS[table["kind"]] and study.name == config.stem
    # every key the file gives reaches the settings (nothing is silently ignored)
    for key, value in table.items():
        if key not in ("base", "vary"):
            got = getattr(s, key)
            assert (list(got) if isinstance(got, tuple) else got) == value, key
    if isinstance(s, LeapSweep):
        for key, value in table.get("base", {}).items():
            assert getattr(s.base, key) == value, key
        (key, values), = table["vary"].items()
        assert s.vary.key == key and list(s.vary.values) == values
        assert all(isinstance(v, float) for v in s.vary.values)


def _sweep(study="", base="z0 = 0.1", vary="pitch_deg = [0.0]"):
    return f'[study]\nkind = "leap_sweep"\n{study}\n[study.base]\n{base}\n[study.vary]\n{vary}\n'


def _forces(study=""):
    return f'[study]\nkind = "leg_forces"\n{study}\n'


@pytest.mark.parametrize("text,needle", [
    # unknown keys, in each table
    (_sweep(study="stpe = 2"), "unknown key [study] 'stpe'; known keys: kind, title, step"),
    (_sweep(base="z0 = 0.1\nwind = 3.0"), "unknown key [study.base] 'wind'"),
    (_sweep(vary="wind = [1.0]"), "[study.vary] 'wind' is not a touch-down key"),
    (_forces("vary = 3"), "unknown key [study] 'vary'; known keys: kind, title, leg_angle"),
    (_forces("kind2 = 1"), "unknown key [study] 'kind2'"),
    # wrong types
    (_sweep(study="step = 2.5"), "[study] step = 2.5 must be an integer"),
    (_sweep(study="title = 3"), "[study] title = 3 must be a string"),
    (_sweep(study="mode = 'fast'"), "[study] mode = 'fast'; known: paper, physical"),
    (_sweep(base="z0 = 0.1\nvx = 'quick'"), "[study.base] vx = 'quick' must be a number"),
    (_sweep(base="z0 = 0.1\nvoltage = true"), "[study.base] voltage = True must be a number"),
    (_sweep(vary="z0 = [0.1, 'x']"), "[study.vary] z0[1] = 'x' must be a number"),
    (_sweep(vary="z0 = 0.1"), "[study.vary] z0 = 0.1 must be a non-empty list"),
    ('[study]\nkind = "leap_sweep"\nbase = 3\n[study.vary]\nz0 = [0.1]\n',
     "[study.base] must be a table of key = value, got 3"),
    (_forces("torque = '3 N m'"), "[study] torque = '3 N m' must be a number"),
    (_forces("legs_per_model_leg = true"), "[study] legs_per_model_leg = True must be an integer"),
    (_forces("leg_angle_deg_range = [0, 10]"), "[study] leg_angle_deg_range = [0, 10] must have 3"),
    ('[study]\nkind = 3\n', "[study] kind = 3; known: 'leap_sweep', 'leg_forces'"),
    # out of bounds
    (_sweep(study="step = 3"), "[study] step = 3 must be in [1, 2]"),
    (_sweep(base="z0 = -0.1"), "[study.base] z0 = -0.1 must be > 0 m"),
    (_sweep(base="z0 = 0.1\npitch_deg = 60.0"),
     "[study.base] pitch_deg = 60.0 must be in (-60, 60) deg"),
    (_sweep(base="z0 = 0.1\nvz = -6.0"), "[study.base] vz = -6.0 must be in [-5, 5] m/s"),
    (_sweep(vary="pitch_rate_deg_s = [0.0, 3000.0]"),
     "[study.vary] pitch_rate_deg_s[1] = 3000.0 must be in [-2000, 2000] deg/s"),
    (_sweep(vary="voltage = [-1.0]"), "[study.vary] voltage[0] = -1.0 must be >= 0 V"),
    (_sweep(vary="voltage = [20.0, 30.0]"), "[study.vary] voltage = 30.0 must be <= 24 V"),
    (_forces("legs_per_model_leg = 3"), "[study] legs_per_model_leg = 3 must be in [1, 2]"),
    (_forces("leg_angle_deg_range = [-200, 0, 1]"),
     "[study] leg_angle_deg_range[0] = -200 must be in [-180, 180] deg"),
    (_forces("leg_angle_deg_range = [-80, 0, 1e-5]"), "gives more than 100000 angles"),
    (_forces("deflections_deg = [5, 500]"),
     "[study] deflections_deg[1] = 500 must be in [-180, 180]"),
    (_forces("deflections_deg = []"), "[study] deflections_deg = [] must be a non-empty list"),
    # what the tables need
    ('[study]\ntitle = "x"\n', "missing key [study] kind"),
    (_sweep(vary="").replace("[study.vary]\n", ""), "missing key [study] vary"),
    (_sweep(vary="z0 = [0.1]\npitch_deg = [0.0]"),
     "[study.vary] must name exactly one key with a list of values; got z0, pitch_deg"),
    (_sweep(base="pitch_deg = 0.0"), "[study.base] needs z0"),
])
def test_bad_study_table_exits_2_with_one_line_naming_file_table_key_and_value(
        tmp_path, capsys, text, needle):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    assert main(["model", "study", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"{bad}: " in err and needle in err, err
    assert not (tmp_path / "out").exists()  # nothing is run or written for a bad config


def test_a_sweep_over_the_touchdown_velocity_is_not_overwritten_by_the_chain():
    """Step 2 chains the first flight only where the config gives no touch-down velocity:
    a sweep over vx is the velocity the cases start with."""
    from hexleap.model.studies import study_settings
    s = study_settings({"kind": "leap_sweep", "step": 2, "base": {"z0": 0.095},
                        "vary": {"vx": [1.0, 1.5]}})
    assert not s.chained
    assert study_settings({"kind": "leap_sweep", "step": 2, "base": {"z0": 0.095},
                           "vary": {"pitch_deg": [-10.0]}}).chained


def test_study_settings_built_in_code_are_checked_as_a_file_is():
    from hexleap.errors import HexleapError
    from hexleap.model.studies import LeapSweep, LegForces, Sweep, TouchdownBase
    with pytest.raises(HexleapError, match=r"\[study.base\] z0 = 0.0 must be > 0 m"):
        TouchdownBase(z0=0.0)
    with pytest.raises(HexleapError, match=r"\[study.vary\] pitch_deg\[0\] = 90"):
        Sweep("pitch_deg", (90,))
    with pytest.raises(HexleapError, match=r"\[study\] step = 0"):
        LeapSweep(step=0, vary=Sweep("z0", (0.1,)))
    with pytest.raises(HexleapError, match="must rise"):
        LegForces(leg_angle_deg_range=(0.0, -10.0, 1.0))
    s = LeapSweep(base=TouchdownBase(z0=0.1), vary=Sweep("pitch_deg", (-7, -8)))
    assert s.vary.values == (-7.0, -8.0) and isinstance(s.vary.values[0], float)


def test_docs_list_every_study_key_as_the_code_documents_it():
    from hexleap.config_tables import describe
    from hexleap.model.studies import LeapSweep, LegForces, TouchdownBase
    doc = (Path(__file__).resolve().parents[2] / "docs" / "three_leg_model.md").read_text()
    for cls, section in ((LeapSweep, "study"), (TouchdownBase, "study.base"),
                         (LegForces, "study")):
        assert describe(cls, section) in doc, f"docs/three_leg_model.md {cls.__name__} is stale"


def test_every_study_number_has_a_unit_or_is_a_count():
    import dataclasses
    from hexleap.model.studies import LeapSweep, LegForces, TouchdownBase
    for cls in (LeapSweep, LegForces, TouchdownBase):
        for f in dataclasses.fields(cls):
            meta = f.metadata["setting"]
            assert meta.doc, (cls.__name__, f.name)
            if "float" in str(f.type):
                assert meta.unit, (cls.__name__, f.name)


# --- the study's numbers come from the batch, its curves from the single path -------------

def _single_case(study, v):
    """Case ``v`` of a leap_sweep study run on the single path, its touch-down built here from
    the config (not by the study's code): a LeapResult, or the HexleapError it raises."""
    import math
    from dataclasses import replace

    from hexleap.errors import HexleapError
    from hexleap.model.leap import simulate_leap
    from hexleap.model.touchdown import touchdown_state
    from hexleap.model.two_step import first_step, second_touchdown_state
    s, p = study.settings, study.params
    b = {**{k: getattr(s.base, k) for k in ("z0", "pitch_deg", "vx", "vz", "pitch_rate_deg_s",
                                            "voltage")}, s.vary.key: v}
    try:
        if s.chained:  # the first flight's velocity and pitch rate where it falls to z0
            first = first_step(p, mode=s.mode)
            td = second_touchdown_state(first, b["z0"], b["pitch_deg"])
            td = replace(td, x=0.0)  # each case's own touch-down is x = 0
            touchdown_state(td.z, b["pitch_deg"], td.vx, td.vz, math.degrees(td.pitch_rate),
                            leg_rate=td.leg_rate)
        else:
            td = touchdown_state(b["z0"], b["pitch_deg"],
                                 p.running.forward_speed if b["vx"] is None else b["vx"],
                                 p.running.vertical_speed if b["vz"] is None else b["vz"],
                                 b["pitch_rate_deg_s"] or 0.0)
        return simulate_leap(p, td, step=s.step, voltage=_voltage(study, v), mode=s.mode)
    except HexleapError as exc:
        return exc


def _voltage(study, v):
    s = study.settings
    return v if s.vary.key == "voltage" else s.base.voltage


def _flat(summary: dict) -> dict:
    from hexleap.model.studies import SUMMARY_COLUMNS
    return {"ok": summary["ok"], "reason": summary["reason"],
            **{f"liftoff_{k}_s": x for k, x in summary["liftoff_s"].items()},
            **{f"takeoff_{k}": x for k, x in summary["takeoff"].items()},
            **{k: summary[k] for k in SUMMARY_COLUMNS}}


# fig4 physical: six clean chained leaps; fig3 a shell that hits the ground (0.09) next to
# clean leaps; fig4 paper chains the paper mode.
STUDY_STEMS = ["fig3_first_step_height", "fig4_second_step_pitch",
               "fig4_second_step_pitch_paper"]


@pytest.mark.parametrize("stem", STUDY_STEMS)
def test_study_numbers_are_the_single_paths_summaries(tmp_path, stem):
    """The CSV rows come from one batch call; each equals the single leap of the same case
    (the same compiled kernel), the chained touch-downs included -- to round-off in memory,
    to the CSV's 6 digits on file. A touch-down 0.1 mm off moves the numbers far more."""
    import math
    from dataclasses import replace

    from hexleap.model.leap import simulate_leap
    from hexleap.model.studies import load_study, run_study, sweep_rows
    config = CONFIGS[0].parent / f"{stem}.toml"
    study = load_study(config)
    s, key = study.settings, study.settings.vary.key
    run = sweep_rows(study.params, s)
    run_study(config, tmp_path)
    on_file = list(csv.DictReader(open(tmp_path / f"{stem}.csv")))
    assert [float(r[key]) for r in on_file] == [r[key] for r in run.rows] == list(s.vary.values)
    clean = 0
    for v, row, filed in zip(s.vary.values, run.rows, on_file):
        single = _single_case(study, v)
        if isinstance(single, Exception):  # recorded with its reason, no numbers
            assert row == {key: v, "ok": False, "reason": str(single)}
            assert filed["ok"] == "False" and filed["reason"] == str(single)
            assert all(filed[k] == "" for k in filed if k not in (key, "ok", "reason"))
            continue
        want = _flat(single.summary())
        assert set(row) == set(want) | {key, "mode"} and row["mode"] == s.mode
        for k, x in want.items():
            if isinstance(x, float) and math.isnan(x):
                assert math.isnan(row[k]) and filed[k] == "nan", k
            elif isinstance(x, float):
                assert row[k] == pytest.approx(x, rel=1e-12, abs=1e-15), k
                assert float(filed[k]) == pytest.approx(x, rel=5e-6, abs=1e-12), k
            else:
                assert row[k] == x and filed[k] == str(x), k
        if single.ok:
            clean += 1
            # a clean leap: the last lift-off is the take-off, the flight rises above the
            # touch-down height and lands there a step_distance on
            assert max(single.liftoff_s.values()) == single.takeoff["t"]
            assert single.takeoff["t"] == pytest.approx(row["takeoff_t"], rel=1e-12)
            assert row["apex_z"] > single.touchdown.z
            assert row["step_distance"] == pytest.approx(row["takeoff_x"]
                                                         + row["flight_distance"], rel=1e-12)
            # the comparison has teeth: a touch-down 10 um higher is not within the file's
            # tolerance (nor a clean leap at all, on fig4's narrow ledge)
            off = simulate_leap(study.params, replace(single.touchdown,
                                                      z=single.touchdown.z + 1e-5),
                                step=s.step, voltage=_voltage(study, v), mode=s.mode)
            assert (off.step_distance != pytest.approx(row["step_distance"], rel=5e-6)
                    or off.landing_pitch_deg != pytest.approx(row["landing_pitch_deg"],
                                                              rel=5e-6))
    assert clean >= 2


def test_study_failures_are_rows_with_their_reason_and_the_others_keep_theirs(tmp_path):
    """fig4 (physical) widened beyond its range: the failing cases each say why (a shell
    that hits the ground keeps its take-off numbers; a touch-down out of reach has none),
    the clean ones keep every number, and the figure still draws."""
    src = CONFIGS[0].parent / "fig4_second_step_pitch.toml"
    cfg = tmp_path / "fig4_wide.toml"
    cfg.write_text(f'base = "{src.as_posix()}"\n[study.vary]\n'
                   "pitch_deg = [-9.0, -10.0, -14.0, -16.0]\n")
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 0
    rows = {float(r["pitch_deg"]): r for r in csv.DictReader(open(tmp_path / f"{cfg.stem}.csv"))}
    assert set(rows) == {-9.0, -10.0, -14.0, -16.0}
    assert "hits the ground" in rows[-14.0]["reason"] and rows[-14.0]["takeoff_vz"]
    assert "out of reach" in rows[-16.0]["reason"] and rows[-16.0]["mode"] == ""
    for a in (-14.0, -16.0):
        assert rows[a]["ok"] == "False"
    for a in (-9.0, -10.0):
        r = rows[a]
        assert r["ok"] == "True" and r["reason"] == ""
        assert all(r[k] not in ("", "nan") for k in r if k not in ("reason",))
    assert (tmp_path / f"{cfg.stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.filterwarnings("ignore:No artists with labels")  # no curve to draw
def test_a_batch_that_raises_is_recorded_on_every_case_not_fatal(tmp_path, monkeypatch):
    from hexleap.model import studies

    def broken(specs):
        raise RuntimeError("kernel fault")
    monkeypatch.setattr(studies, "simulate_batch", broken)
    cfg = CONFIGS[0].parent / "fig3_first_step_height.toml"
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / f"{cfg.stem}.csv")))
    assert len(rows) == 4
    assert all(r["ok"] == "False" and r["reason"] == "RuntimeError: kernel fault" for r in rows)


def test_a_diverged_case_is_named_but_does_not_set_the_plot_scale(tmp_path, monkeypatch):
    """Fig. 4 on the rolling-touch-down refit, its legs turning as rolling needs at the second
    touch-down (the
    paper's implied touch-down; the chain's held legs meet the ground with an impact
    instead), holds a stance that diverges (speeds beyond DIVERGED_SPEED): the legend names
    it, and no velocity axis reaches that far (drawn, it would flatten the clean cases'
    curves to a line)."""
    from dataclasses import replace

    import matplotlib.figure

    from hexleap.model import studies
    from hexleap.model.stance_integrator import DIVERGED_SPEED

    chained = studies._chained
    monkeypatch.setattr(studies, "_chained",
                        lambda *a: replace(chained(*a), leg_rate=None))
    src = [c for c in CONFIGS if c.stem == "fig4_second_step_pitch"][0]
    rolling = Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml"
    cfg = tmp_path / src.name
    cfg.write_text(f'base = "{src.as_posix()}"\nparams = "{rolling.as_posix()}"\n')

    figs = []
    real = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, *a, **k: (figs.append(self), real(self, *a, **k))[1])
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / f"{cfg.stem}.csv")))
    diverged = [r for r in rows if "diverged" in r["reason"]]
    assert diverged, "the shipped Fig. 4 no longer has a diverged case: pick another"
    (fig,) = figs
    labels = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().texts]
    assert sum("diverged: not drawn" in t for t in labels) == len(diverged)
    for ax in fig.axes[:2]:  # forward and vertical velocity
        lo, hi = ax.get_ylim()
        assert -DIVERGED_SPEED < lo < hi < DIVERGED_SPEED
