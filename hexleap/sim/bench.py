"""Closed-loop simulation rate against a bare ``mujoco.mj_step`` loop, in one run.

Both loops use the same compiled model and the same number of physics steps. The closed loop
is :meth:`RobotSim.step` (clock, PD, warning check, ``substeps`` physics steps per call); the
bare loop calls ``mujoco.mj_step(m, d)`` once per physics step from Python with fixed
controls. The ratio closed/bare is the figure of merit (target >= 0.7); the rate of one C call
per control period (``mj_step(m, d, substeps)``) is shown as the ceiling.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim


@dataclass(frozen=True)
class BenchResult:
    physics_steps: int
    closed_loop_steps_per_s: float
    bare_steps_per_s: float
    c_loop_steps_per_s: float
    machine: str = field(default_factory=lambda: machine_description())
    """The CPU and core count the figures come from."""

    @property
    def ratio(self) -> float:
        return self.closed_loop_steps_per_s / self.bare_steps_per_s

    def report(self) -> str:
        return (f"machine:                       {self.machine}\n"
                f"physics steps per loop:        {self.physics_steps}\n"
                f"closed loop (500 Hz control):  {self.closed_loop_steps_per_s:10.0f} steps/s\n"
                f"bare mj_step loop (Python):    {self.bare_steps_per_s:10.0f} steps/s\n"
                f"mj_step(m, d, nstep) replay:   {self.c_loop_steps_per_s:10.0f} steps/s\n"
                f"ratio closed / bare:           {self.ratio:10.3f}   (target >= 0.7)\n"
                f"ratio closed / C ceiling:      "
                f"{self.closed_loop_steps_per_s / self.c_loop_steps_per_s:10.3f}")


def machine_description() -> str:
    """CPU model and core count, e.g. 'Intel(R) Xeon(R) CPU @ 2.00GHz, 2 cores' (Linux reads
    /proc/cpuinfo; elsewhere platform.processor())."""
    name = ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    name = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    name = name or platform.processor() or platform.machine() or "unknown CPU"
    return f"{name}, {os.cpu_count() or '?'} cores"


def bench(config: ExperimentConfig, seconds: float = 2.0) -> BenchResult:
    sim = RobotSim(config)
    n_control = int(round(seconds / sim.control_dt))
    n_phys = n_control * sim.substeps
    for _ in range(50):  # warm up (caches, first contacts)
        sim.step()
    sim.reset()
    m, d = sim.model, sim.data
    t = time.perf_counter()
    for _ in range(n_control):
        sim.step()
    closed = n_phys / (time.perf_counter() - t)
    # record the voltages (outside the timing) for the replays
    sim.reset()
    volts = np.zeros((n_control, m.nu))
    for i in range(n_control):
        sim.step()
        volts[i] = d.ctrl

    sim.reset()
    step, sub = mujoco.mj_step, sim.substeps
    t = time.perf_counter()
    for i in range(n_control):
        d.ctrl[:] = volts[i]
        for _ in range(sub):
            step(m, d)
    bare = n_phys / (time.perf_counter() - t)

    sim.reset()
    t = time.perf_counter()
    for i in range(n_control):
        d.ctrl[:] = volts[i]
        step(m, d, sub)
    c_loop = n_phys / (time.perf_counter() - t)
    return BenchResult(n_phys, closed, bare, c_loop)
