"""Closed-loop simulation rate against a bare ``mujoco.mj_step`` loop, in one run.

Both loops use the same compiled model and the same number of physics steps. The closed loop
is :meth:`RobotSim.step` (clock, PD, warning check, ``substeps`` physics steps per call); the
bare loop calls ``mujoco.mj_step(m, d)`` once per physics step from Python with fixed
controls. The ratio closed/bare is the figure of merit (target >= 0.7); the rate of one C call
per control period (``mj_step(m, d, substeps)``) is shown as the ceiling.

The three loops run one after another, ``rounds`` times; rates and the ratio are the medians
over the rounds, and the spread of the ratio is printed, so a machine shared with other jobs
shows up as a wide spread instead of a wrong figure. The report names the CPU and core count.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings
from hexleap.sim.leap_trial import LeapTrial
from hexleap.sim.simulation import RobotSim


@dataclass(frozen=True)
class BenchResult:
    physics_steps: int
    closed_loop_steps_per_s: float
    bare_steps_per_s: float
    c_loop_steps_per_s: float
    machine: str = field(default_factory=lambda: machine_description())
    """The CPU and core count the figures come from."""
    ratio_range: tuple[float, float] | None = None
    """Smallest and largest closed/bare ratio over the rounds."""
    rounds: int = 1
    median_ratio: float | None = None

    @property
    def ratio(self) -> float:
        """Median over the rounds of closed / bare."""
        if self.median_ratio is not None:
            return self.median_ratio
        return self.closed_loop_steps_per_s / self.bare_steps_per_s

    def report(self) -> str:
        spread = ("" if self.ratio_range is None else
                  f", range {self.ratio_range[0]:.3f}-{self.ratio_range[1]:.3f}")
        return (f"machine:                       {self.machine}\n"
                f"physics steps per loop:        {self.physics_steps}\n"
                f"closed loop (500 Hz control):  {self.closed_loop_steps_per_s:10.0f} steps/s\n"
                f"bare mj_step loop (Python):    {self.bare_steps_per_s:10.0f} steps/s\n"
                f"mj_step(m, d, nstep) replay:   {self.c_loop_steps_per_s:10.0f} steps/s\n"
                f"ratio closed / bare:           {self.ratio:10.3f}   (target >= 0.7; "
                f"median of {self.rounds} rounds{spread})\n"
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


def bench(config: ExperimentConfig, seconds: float = 2.0, rounds: int = 3) -> BenchResult:
    sim = RobotSim(config)
    n_control = int(round(seconds / sim.control_dt))
    n_phys = n_control * sim.substeps
    m, d = sim.model, sim.data
    for _ in range(50):  # warm up (caches, first contacts)
        sim.step()
    # record the voltages (outside the timing) for the replays
    sim.reset()
    volts = np.zeros((n_control, m.nu))
    for i in range(n_control):
        sim.step()
        volts[i] = d.ctrl
    step, sub = mujoco.mj_step, sim.substeps
    closed, bare, c_loop = [], [], []
    for _ in range(rounds):
        sim.reset()
        t = time.perf_counter()
        for _ in range(n_control):
            sim.step()
        closed.append(n_phys / (time.perf_counter() - t))

        sim.reset()
        t = time.perf_counter()
        for i in range(n_control):
            d.ctrl[:] = volts[i]
            for _ in range(sub):
                step(m, d)
        bare.append(n_phys / (time.perf_counter() - t))

        sim.reset()
        t = time.perf_counter()
        for i in range(n_control):
            d.ctrl[:] = volts[i]
            step(m, d, sub)
        c_loop.append(n_phys / (time.perf_counter() - t))
    return result_of_rounds(n_phys, closed, bare, c_loop)


def result_of_rounds(n_phys: int, closed, bare, c_loop) -> BenchResult:
    """The medians (and the ratio's range) of per-round rates [steps/s], each round's three
    loops run one after another."""
    ratios = np.array(closed) / np.array(bare)
    return BenchResult(n_phys, float(np.median(closed)), float(np.median(bare)),
                       float(np.median(c_loop)), ratio_range=(float(ratios.min()),
                                                              float(ratios.max())),
                       rounds=len(closed), median_ratio=float(np.median(ratios)))


def bench_leap(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
               rounds: int = 3):
    """The leap trial's closed loop (rangefinder, state machine, contact bookkeeping, every
    tick) against a bare ``mujoco.mj_step`` loop replaying its voltages on the same model:
    the :class:`hexleap.sim.bench.BenchResult` of ``hexleap sim bench`` (medians over
    ``rounds``, each round's loops one after another) and the median whole-trial wall time
    [s]."""
    trial = LeapTrial(config, leap, base)
    sim = trial.sim
    m, d = sim.model, sim.data
    n = int(round(config.run.duration / sim.control_dt))
    snap = trial.snapshot()
    # the voltages the trial uses, recorded tick by tick outside the timing (a warm-up too)
    volts = []
    for _ in range(n):
        if not trial.advance(1):
            break
        volts.append(d.ctrl.copy())
    n_done = len(volts)
    n_phys = n_done * sim.substeps
    step, sub = mujoco.mj_step, sim.substeps
    closed, bare, c_loop, walls = [], [], [], []
    for _ in range(rounds):
        trial.restore(snap)
        t = time.perf_counter()
        trial.advance(n_done)
        walls.append(time.perf_counter() - t)
        closed.append(n_phys / walls[-1])
        trial.restore(snap)
        t = time.perf_counter()
        for v in volts:
            d.ctrl[:] = v
            for _ in range(sub):
                step(m, d)
        bare.append(n_phys / (time.perf_counter() - t))
        trial.restore(snap)
        t = time.perf_counter()
        for v in volts:
            d.ctrl[:] = v
            step(m, d, sub)
        c_loop.append(n_phys / (time.perf_counter() - t))
    return result_of_rounds(n_phys, closed, bare, c_loop), float(np.median(walls))
