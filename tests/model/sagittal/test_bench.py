"""The benchmark runs both loops over the same simulated leap and reports them side by side
(no timing assertion: the machine is shared)."""

import pytest

from hexleap.model.sagittal.bench import LEAP_S, run_benchmark


def test_the_benchmark_reports_the_model_beside_a_bare_mujoco_loop():
    b = run_benchmark(rounds=1)
    assert b.steps == round(LEAP_S / 0.00025)
    assert b.model_us_per_step > 0 and b.mujoco_us_per_step > 0
    assert b.model_s_per_leap == pytest.approx(b.model_us_per_step * 1e-6 * b.steps)
    text = b.report()
    assert "us/step" in text and "s/leap" in text and "ratio" in text and "cores" in text
