"""Speed of the three-leg model, measured in one run: per-leap time of single
:func:`~hexleap.model.leap.simulate_leap` calls, of the batch path
(:func:`~hexleap.model.leap_batch.simulate_batch`, one compiled call for all leaps) and the share
of the batch's time spent outside the compiled kernel, and the solve_ivp reference path.
The CPU model and core count come from the machine (/proc/cpuinfo)."""

from __future__ import annotations

import os
import time

import numpy as np

from hexleap.model.leap import simulate_leap
from hexleap.model.leap_batch import LAST_TIMING, LeapSpec, simulate_batch
from hexleap.model.reference import reference_leap
from hexleap.model.touchdown import touchdown_state
from hexleap.model.two_step import SECOND_PITCH_DEG, SECOND_Z0
from hexleap.params import default_params


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform
    return platform.processor() or "unknown CPU"


def run_benchmark(n: int = 200, mode: str = "physical") -> dict:

    p = default_params()
    # a spread of second-step touch-downs around the paper's nominal one
    rng = np.random.default_rng(0)
    tds = [touchdown_state(SECOND_Z0 + dz, SECOND_PITCH_DEG + da, p.running.forward_speed,
                           p.running.vertical_speed)
           for dz, da in zip(rng.uniform(-0.005, 0.0, n), rng.uniform(0.0, 2.0, n))]
    simulate_leap(p, tds[0], step=2, mode=mode)  # compile
    simulate_batch([LeapSpec(p, tds[0], 2, None, mode)])
    t0 = time.perf_counter()
    for td in tds:
        simulate_leap(p, td, step=2, mode=mode)
    single = (time.perf_counter() - t0) / n
    specs = [LeapSpec(p, td, 2, None, mode) for td in tds]
    t0 = time.perf_counter()
    simulate_batch(specs)
    batch = (time.perf_counter() - t0) / n
    share = LAST_TIMING.outside_kernel_share
    reps = max(1, min(3, n // 50))
    reference_leap(p, tds[-1], step=2, mode="paper")  # its compiled helpers load here
    t0 = time.perf_counter()
    for td in tds[:reps]:
        # paper mode: the reference path is robust there (physical: tests/model/test_leap.py)
        reference_leap(p, td, step=2, mode="paper")
    ref = (time.perf_counter() - t0) / reps
    return {"cpu": cpu_name(), "cores": os.cpu_count() or 1, "n": n, "mode": mode,
            "single_ms": single * 1e3, "batch_ms": batch * 1e3,
            "outside_kernel_share": share, "reference_ms": ref * 1e3}
