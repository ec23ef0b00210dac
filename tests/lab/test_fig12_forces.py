"""Fig. 12's ground reaction forces: the model's design forces put on a trial's clock keep
their impulse, and the figure draws the model's force beside the force plate's from the
second touch-down (or says the plate saw nothing), on a synthetic trial with known forces."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from hexleap.lab import analysis as A
from hexleap.lab import synthetic
from hexleap.lab.batch_config import batch_config_from_dict
from hexleap.lab.leap_kind import model_arrays
from hexleap.report.trial_view import Trial
from hexleap.params import default_params
from hexleap.planning.leap_design import GRF_TIME_DIGITS
from hexleap.report import lab_figures as F

REPO = Path(__file__).resolve().parents[2]
DESIGN = REPO / "experiments" / "sequences" / "hurdle_model_design.json"


def test_model_forces_on_the_trial_clock_keep_each_steps_impulse():
    design = json.loads(DESIGN.read_text())
    m, g = default_params().body.mass, A.G
    anchors = [(10.0, 2.0), (10.3, 2.2)]  # the robot's touch-downs of the two steps (t, x)
    a = model_arrays(design, anchors)
    t, fz = a["model_grf_time_s"], a["model_grf_vertical"]
    assert len(t) == len(fz) == len(a["model_grf_fore_aft"])
    gap = np.flatnonzero(np.isnan(t))
    assert len(gap) == 1  # one NaN row between the two steps
    first, second = slice(0, gap[0]), slice(gap[0] + 1, None)
    assert t[first][0] == 10.0 and t[first].max() < 10.3  # cut where the second starts
    assert t[second][0] == pytest.approx(10.3)
    for (t0, _), part, name in ((anchors[0], first, "first"), (anchors[1], second, "second")):
        step = design[name]
        td, to = step["touchdown"], step["takeoff"]
        want = m * (to["vz"] - td["vz"]) + m * g * to["t"]
        jump = step["grf"]["touchdown_impulse"]["vertical"]  # the touch-down impact's
        eps = 10.0 ** -GRF_TIME_DIGITS   # the design file's times are rounded to this
        assert A.impulse(t[part], fz[part], t0, t0 + to["t"] + eps) + jump == pytest.approx(
            want, rel=2e-3)
        # after its take-off the model's robot is in flight: no ground force
        after = t[part] > t0 + to["t"] + eps
        assert after.any() and np.all(fz[part][after] == 0.0)


def _synthetic_trial(**settings) -> Trial:
    """One synthetic trial (no physics): a push of known force from P_C, then a projectile."""
    table = {"batch": {"trials": 1, "seed": 5},
             "trial": {"kind": "synthetic", "duration": 2.0, "start_distance": 1.0},
             "set": {f"synthetic.{k}": v for k, v in settings.items()}}
    out = synthetic.run(batch_config_from_dict(table, REPO / "synthetic.toml").spec(0))
    return Trial(0, out.row, out.arrays)


def _lines(ax) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {line.get_label().split(":")[0]: (np.asarray(line.get_xdata(), float),
                                             np.asarray(line.get_ydata(), float))
            for line in ax.get_lines() if not line.get_label().startswith("_")}


def test_fig12_draws_the_models_force_beside_the_plates_from_the_second_touchdown(tmp_path):
    s = synthetic.SyntheticSettings()
    trial = _synthetic_trial(model_grf_scale=1.5)
    fig, (ax_z, ax_x) = plt.subplots(1, 2)
    r = F._fig12_forces(trial, ax_z, ax_x)
    lines = _lines(ax_z)
    assert r["drawn"] and r["plate_sees"] and {"robot", "model"} <= set(lines)
    # both from the second touch-down P_C: the synthetic push starts there, robot and model
    a_push = s.vz / s.push
    push_force = s.mass * (A.G + a_push)
    for who, force in (("robot", push_force), ("model", 1.5 * push_force)):
        t_ms, f = lines[who]
        pushing = f > 0.5 * s.mass * A.G + s.mass * A.G  # above the running weight
        assert t_ms[pushing].min() == pytest.approx(0.0, abs=2.5)  # one 500 Hz sample
        assert t_ms[pushing].max() == pytest.approx(1e3 * s.push, abs=2.5)
        assert np.median(f[pushing]) == pytest.approx(force, rel=1e-9)
    # the synthetic plate carries the whole push: it weighs the momentum change m dvz + m g T
    assert r["plate_share"] == pytest.approx(1.0, abs=0.02)
    assert r["model_impulse"] == pytest.approx(1.5 * push_force * s.push, rel=0.05)
    plt.close(fig)
    # the whole figure renders with the force panels in it
    out = F.fig12_model(trial, tmp_path / "fig12.png")
    assert out["drawn"] and out["grf"]["model"] and (tmp_path / "fig12.png").stat().st_size > 1e4


def test_a_plate_that_saw_no_leg_is_said_in_the_figure_not_drawn_empty():
    trial = _synthetic_trial()
    trial.arrays["plate_force"] = np.zeros_like(trial.arrays["plate_force"])
    fig, (ax_z, ax_x) = plt.subplots(1, 2)
    r = F._fig12_forces(trial, ax_z, ax_x)
    assert r["drawn"] and not r["plate_sees"]
    assert set(_lines(ax_z)) == {"model"}  # no flat robot line
    words = " ".join(t.get_text() for t in ax_z.texts)
    assert "saw no contact" in words and "only the model" in words
    plt.close(fig)
