"""Speed of the three-leg model: leaps per second, and a pitch x height design sweep.

Prints, from one run: the compiled leap against the same leap by ``scipy.integrate.solve_ivp``
at tight tolerance (the reference path of the tests), as a ratio, and the wall time of a
grid x grid sweep spread over all cores.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from hexleap.model.leap import simulate_leap, touchdown_state
from hexleap.model.two_step import SECOND_PITCH_DEG, SECOND_Z0
from hexleap.params import default_params

NOMINAL = dict(z0=SECOND_Z0, pitch_deg=SECOND_PITCH_DEG)
"""The paper's nominal second step (Sec. III)."""


def _sweep_chunk(cases):
    p = default_params()
    out = []
    for z0, pitch in cases:
        td = touchdown_state(z0, pitch, p.running.forward_speed, p.running.vertical_speed)
        try:
            r = simulate_leap(p, td, step=2)
            out.append(r.landing_pitch_deg if r.ok else np.nan)
        except ValueError:
            out.append(np.nan)
    return out


def run_benchmark(n: int = 200, grid: int = 50, workers: int = 0) -> dict:
    from hexleap.model.reference import reference_leap

    p = default_params()
    td = touchdown_state(NOMINAL["z0"], NOMINAL["pitch_deg"], p.running.forward_speed,
                         p.running.vertical_speed)
    simulate_leap(p, td, step=2)  # compile
    t0 = time.perf_counter()
    for _ in range(n):
        simulate_leap(p, td, step=2)
    fast = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    reps = max(1, min(3, n // 50))
    for _ in range(reps):
        reference_leap(p, td, step=2)
    ref = (time.perf_counter() - t0) / reps
    print(f"second-step leap (z0 {NOMINAL['z0']} m, pitch {NOMINAL['pitch_deg']} deg):")
    print(f"  compiled RK4 + exact events : {fast * 1e3:8.3f} ms/leap  "
          f"({1 / fast:8.0f} leaps/s on one core)")
    print(f"  solve_ivp reference (1e-11) : {ref * 1e3:8.3f} ms/leap")
    print(f"  speed-up                    : {ref / fast:8.1f} x")
    workers = workers or os.cpu_count() or 1
    z = np.linspace(0.085, 0.105, grid)
    pitch = np.linspace(-14.0, -4.0, grid)
    cases = [(zz, pp) for zz in z for pp in pitch]
    chunks = [cases[i::workers] for i in range(workers)]
    t0 = time.perf_counter()
    if workers == 1:
        results = [_sweep_chunk(c) for c in chunks]
    else:
        with ProcessPoolExecutor(workers) as ex:
            results = list(ex.map(_sweep_chunk, chunks))
    sweep = time.perf_counter() - t0
    clean = sum(int(np.isfinite(v)) for r in results for v in r)
    print(f"{grid} x {grid} sweep (pitch x height) on {workers} process(es): {sweep:.2f} s "
          f"wall, incl. start-up; {clean} of {len(cases)} leaps clean")
    return {"fast_s": fast, "reference_s": ref, "sweep_s": sweep}
