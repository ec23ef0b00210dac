"""The lab report: its numbers against closed forms (binomial intervals, a projectile, known
spreads and model offsets), the files it writes, and how it degrades when arrays are missing."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.lab import analysis as A
from hexleap.lab.batch import execute, manifest
from hexleap.lab.batch_config import load_batch_config
from hexleap.report.lab_report import write_report
from hexleap.report.trial_view import Trial
from hexleap.lab.store import ResultStore

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO.parent / "shared" / "paper" / "reported-numbers.toml"


# -- closed forms ----------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 5, 20])
def test_clopper_pearson_edges_have_closed_forms_and_every_interval_holds_the_rate(n):
    a = 1 - A.CONFIDENCE
    none, every = A.success_interval(0, n), A.success_interval(n, n)
    assert none.low == 0 and none.high == pytest.approx(1 - (a / 2) ** (1 / n))
    assert every.high == 1 and every.low == pytest.approx((a / 2) ** (1 / n))
    for k in range(n + 1):
        ci = A.success_interval(k, n)
        assert ci.low <= k / n <= ci.high and ci.wilson_low <= k / n <= ci.wilson_high
        mirror = A.success_interval(n - k, n)  # failures and successes swap
        assert ci.low == pytest.approx(1 - mirror.high) and ci.wilson_low == pytest.approx(
            1 - mirror.wilson_high)


def test_the_papers_four_of_five_is_a_wide_interval():
    ci = A.success_interval(4, 5)
    z = 1.959963984540054
    p, n = 0.8, 5
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert ci.wilson_low == pytest.approx(centre - half)
    assert ci.wilson_high == pytest.approx(centre + half)
    assert ci.low < 0.5 < ci.high  # five trials cannot tell 80 % from a coin


def test_a_projectile_fits_with_r_one_and_the_true_gravity_and_noise_lowers_r():
    t = np.arange(0, 0.3, 1 / 250)
    z = 0.15 + 1.2 * t - 0.5 * A.G * t ** 2
    exact = A.projectile_fit(t, z, 0.0, 0.25)
    assert exact.r == pytest.approx(1.0, abs=1e-12) and exact.gravity == pytest.approx(A.G)
    noisy = A.projectile_fit(t, z + np.random.default_rng(0).normal(0, 0.005, t.shape), 0, 0.25)
    assert 0.9 < noisy.r < 0.999
    assert A.projectile_fit(t, z, 0.0, 0.02) is None  # shorter than MIN_FLIGHT_S


def test_repeatability_of_two_paths_a_known_offset_apart():
    x = np.linspace(0, 1, 500)
    z = 0.15 + 0.01 * np.sin(8 * x)
    d = 0.002
    prof = A.binned_profile([(x, z + d), (x, z - d)])
    rep = A.repeatability(prof)
    assert rep.std_m == pytest.approx(math.sqrt(2) * d, rel=1e-9)  # sample std of +-d
    assert rep.height_m == pytest.approx(0.15 + 0.01 * (1 - math.cos(8)) / 8, abs=1e-4)
    assert A.repeatability(A.binned_profile([(x, z), (x, z)])).std_m == pytest.approx(0)


def test_smooth_derivative_is_exact_on_a_cubic():
    t = np.arange(0, 1, 1 / 250)
    y = 2 * t ** 3 - t + 0.3
    assert np.allclose(A.smooth_derivative(t, y), 6 * t ** 2 - 1, atol=1e-9)


# -- the report of a synthetic batch ---------------------------------------------------------------

SYNTHETIC = """
[batch]
trials = 5
seed = 11
[trial]
kind = "synthetic"
duration = 3.0
[set]
"synthetic.not_cleared" = [3]
"synthetic.marker_noise" = {noise}
"synthetic.vz_std" = 0.02
"synthetic.d_j_std" = 0.01
[vary]
"trial.start_distance" = {{ linspace = [1.3, 1.48, 5] }}
"synthetic.speed" = {{ uniform = [0.95, 1.05] }}
"""


def _results(tmp_path: Path, noise: float = 0.0005, strip: tuple[str, ...] = ()) -> Path:
    """A results directory written the way the batch writes it, without a cluster."""
    path = tmp_path / "syn.toml"
    path.write_text(SYNTHETIC.format(noise=noise))
    config = load_batch_config(path)
    store = ResultStore(tmp_path / "results")
    store.open(manifest(config))
    for i in range(config.trials):
        outcome = execute(config.spec(i))
        for prefix in strip:
            outcome.arrays = {k: v for k, v in outcome.arrays.items()
                              if not k.startswith(prefix)}
        store.save(i, outcome)
    store.write_table()
    return store.root


def test_report_of_a_synthetic_batch_recovers_what_was_put_in(tmp_path):
    results = _results(tmp_path)
    html, md = write_report(results, tmp_path / "report")  # the paper's numbers as shipped
    text = md.read_text()
    assert html.is_file() and "<table>" in html.read_text()
    for png in ("fig10_distance.png", "fig11_com.png", "fig12_model.png", "parameters.png"):
        assert (tmp_path / "report" / png).stat().st_size > 10_000
        assert f"({png})" in text and f'src="{png}"' in html.read_text()
    ci = A.success_interval(4, 5)
    assert "4 of 5" in text and f"{100 * ci.low:.0f}–{100 * ci.high:.0f} %" in text
    # the projectile: R of the flight, gravity from the fit
    r = float(re.search(r"R \(measured height vs fitted parabola\) \| ([0-9.]+)", text)[1])
    g = float(re.search(r"gravity implied by the fit \[m/s²\] \| ([0-9.]+)", text)[1])
    assert 0.999 < r <= 1.0 and g == pytest.approx(A.G, rel=0.03)
    # the model offsets at take-off: +0.1 m/s, +3 deg, +0.01 m (synthetic.SyntheticSettings)
    trials = [Trial(i, o.row, o.arrays) for i in range(5)
              for o in [ResultStore(results).load(i)]]
    diffs = [t.takeoff_differences() for t in trials]
    # pitch starts turning at take-off: linear interpolation between 4 ms marker samples
    # across that kink is off by at most pitch rate x 4 ms
    kink = math.degrees(0.5 * 0.004)
    assert np.allclose([d["pitch"] for d in diffs], 3.0, atol=kink)
    assert np.allclose([d["z"] for d in diffs], 0.01, atol=0.0015)  # marker noise 0.5 mm
    assert np.allclose([d["vx"] for d in diffs], 0.1, atol=0.05)
    # the spread of d_j is the rows' sample standard deviation
    d_j = np.array([t.row["d_j"] for t in trials])
    assert f"| d_j std [m] | {d_j.std(ddof=1):.4f} (n = 5) |" in text
    # the paper's numbers ship with the package (hexleap/data/reported_numbers.toml): every
    # report has its paper column, a lone clone's too
    assert "0.9982" in text and "80 % of 5" in text and "Paper numbers missing" not in text
    # Fig. 12's forces: the synthetic plate weighs the whole push, so it carries all of the
    # vertical impulse the robot's momentum change needs, and the report says so
    share = re.search(r"vertical impulse on the force plate \[N s\].*?\(([0-9]+) ± ", text)
    assert share and int(share[1]) == 100
    assert "**Force plate:**" not in text


def test_report_without_instruments_says_what_is_not_measured(tmp_path, capsys):
    results = _results(tmp_path, strip=("markers_", "model_", "plate_", "range_"))
    assert main(["report", str(results), "--out", str(tmp_path / "r"), "--no-filmstrip"]) == 0
    text = (tmp_path / "r" / "report.md").read_text()
    assert "no model prediction" in text and "simulator's true state" in text
    assert "filmstrip was not rendered" in text
    assert (tmp_path / "r" / "fig11_com.png").is_file()  # from the simulator state
    assert not (tmp_path / "r" / "fig12_model.png").exists()


def test_report_bad_input_is_a_one_line_error(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty")]) == 2
    assert "no batch.json" in capsys.readouterr().err
    (tmp_path / "a_file").write_text("x")  # exists, but is no directory
    assert main(["report", str(tmp_path / "a_file")]) == 2
    assert "a_file is a file, not a batch results directory" in capsys.readouterr().err


def _running_results(tmp_path, duration: float) -> Path:
    """A results directory of one plain running trial (kind "run")."""
    path = tmp_path / "run.toml"
    path.write_text(f'base = "{REPO / "experiments" / "run.toml"}"\n[trial]\nkind = "run"'
                    f"\nduration = {duration}\n")
    config = load_batch_config(path)
    store = ResultStore(tmp_path / "results")
    store.open(manifest(config))
    store.save(0, execute(config.spec(0)))
    return store.root


def test_filmstrip_of_a_running_trial_is_rendered_from_its_recorded_qpos(tmp_path):
    _, md = write_report(_running_results(tmp_path, 0.3), tmp_path / "report")
    png = tmp_path / "report" / "fig13_filmstrip.png"
    assert png.stat().st_size > 20_000, md.read_text()
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img[..., :3].std() > 0.05  # a picture, not a blank canvas


def test_a_report_without_a_paper_file_carries_the_shipped_papers_numbers(tmp_path):
    """The paper's numbers ship with the package: a lone clone's report has its paper
    columns (the synthetic batch's success-rate row and the projectile's R)."""
    results = _results(tmp_path)
    _, md = write_report(results, tmp_path / "report", filmstrip=False)
    text = md.read_text()
    assert "80 % of 5" in text and "0.9982" in text
    assert "Paper numbers missing" not in text


def test_the_shipped_paper_numbers_are_the_transcription_beside_the_repository():
    import tomllib

    from hexleap.report.paper_numbers import PAPER_NUMBERS, load_paper_numbers
    if not PAPER.is_file():
        pytest.skip("no ../shared/paper beside this clone")
    assert load_paper_numbers() == tomllib.loads(PAPER.read_text())
    assert PAPER_NUMBERS.is_file()


@pytest.mark.parametrize("content, says", [
    (b"", "is not the paper's reported numbers"),
    (b"[robot]\nmass = 6.2\n", "no [stride_regulation]"),
    (b"[first_step\n", "not valid TOML"),
    (b"\xff\xfe[robot]", "not UTF-8"),
    (None, "is a directory"),
])
def test_a_bad_paper_numbers_file_is_one_line_before_any_work(tmp_path, capsys, content, says):
    bad = tmp_path / "paper.toml"
    if content is None:
        bad.mkdir()
    else:
        bad.write_bytes(content)
    # a results directory that does not exist: the paper file must be refused first
    assert main(["report", str(tmp_path / "none"), "--paper-numbers", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err and str(bad) in err
    assert main(["lab", "run", "--paper-numbers", str(bad), "--out",
                 str(tmp_path / "never")]) == 2
    assert says in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_without_an_opengl_context_the_filmstrip_is_a_note_not_a_failed_report(tmp_path):
    """A real missing context: GLFW with no display (as on a headless machine without EGL)."""
    import os
    import subprocess
    import sys

    results = _running_results(tmp_path, 0.1)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(MUJOCO_GL="glfw", PYTHONPATH=str(REPO))
    out = subprocess.run([sys.executable, "-m", "hexleap", "report", str(results), "--out",
                          str(tmp_path / "r")], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "r" / "report.md").read_text()
    assert "**Not drawn:** the filmstrip needs an OpenGL context" in text
    assert "MUJOCO_GL=glfw" in text and "MUJOCO_GL=egl" in text
    assert not (tmp_path / "r" / "fig13_filmstrip.png").exists()


def test_projectile_note_separates_touched_flights_from_free_ones():
    # the note reports what the fits say, split by whether the trial touched the obstacle
    from types import SimpleNamespace as NS

    from hexleap.report.repeatability import _truth_note
    free = (NS(row={"touched_obstacle": "[]"}), NS(gravity=9.81))
    hit = (NS(row={"touched_obstacle": '["hurdle"]'}), NS(gravity=9.5))
    note = _truth_note([free, hit, free])
    assert "2 flight(s) where nothing touched" in note and "9.81" in note
    assert "1 where the robot touched it" in note and "9.5" in note
    assert "touched it" not in _truth_note([free])



def test_figures_draw_the_papers_values_beside_ours(tmp_path, monkeypatch):
    """Fig. 10 draws the paper's d_j spread about our mean (its std, from the shipped
    numbers); Fig. 12 its model-robot tolerance at the take-off."""
    import matplotlib.figure

    from hexleap.report import lab_figures as F
    from hexleap.report.paper_numbers import load_paper_numbers
    figs = {}
    real = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, path, *a, **k: (figs.__setitem__(Path(path).name, self),
                                                     real(self, path, *a, **k))[1])
    write_report(_results(tmp_path), tmp_path / "report", filmstrip=False)
    paper = load_paper_numbers()["stride_regulation"]["d_j_std"]
    right = [ax for ax in figs["fig10_distance.png"].axes if "d_j" in ax.get_ylabel()][0]
    mean = [ln for ln in right.get_lines() if ln.get_color() == "k"][0].get_ydata()[0]
    marks = sorted(ln.get_ydata()[0] for ln in right.get_lines()
                   if ln.get_color() == F.PAPER_COLOR)
    assert marks == pytest.approx([mean - paper, mean + paper], abs=1e-12)
    assert any("paper" in t.get_text() for t in right.get_legend().texts)


def test_fig12_draws_the_papers_tolerance_at_the_robots_takeoff(tmp_path):
    from hexleap.report import lab_figures as F
    from hexleap.report.paper_numbers import load_paper_numbers
    from tests.lab.test_fig12_forces import _synthetic_trial
    out = F.fig12_model(_synthetic_trial(), tmp_path / "f.png", load_paper_numbers())
    assert out["drawn"] and out["tolerance"]
    assert not F.fig12_model(_synthetic_trial(), tmp_path / "g.png")["tolerance"]
