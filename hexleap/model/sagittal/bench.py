"""Speed of the sagittal model beside a bare MuJoCo loop on the robot's scene, in one run.

The model runs a whole leap: the robot standing on its legs, the package's default leap
sequence (:class:`~hexleap.planning.leap_sequence.SequenceKnots`, the default gait) from the
trigger at t = 0, through the robot's leap control, for :data:`LEAP_S` of simulated time (the
trigger to the landing and 0.3 s after). The bare loop calls ``mujoco.mj_step(m, d)`` once per
physics step from Python on the robot's own scene (the same timestep, the same simulated
time; the robot standing at zero volts). Both alternate for ``rounds`` rounds; the medians are
printed with their ratio and the machine.

    python -m hexleap.model.sagittal.bench [--rounds 5]     # or bench() from Python
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from hexleap.control.buehler_clock import BuehlerClock, GaitParams
from hexleap.control.leap_controller import LeapReference, sequence_from_knots
from hexleap.model.sagittal.control import leap_control
from hexleap.model.sagittal.simulate import Stop, simulate
from hexleap.model.sagittal.state import SagittalState
from hexleap.model.sagittal.structure import SagittalModel, build_model
from hexleap.params import RobotParams, default_params
from hexleap.planning.leap_sequence import SequenceKnots
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene, standing_height
from hexleap.robot.config import ModelConfig
from hexleap.sim.bench import machine_description

LEAP_S = 0.8
"""Simulated time of one leap [s]: trigger to landing plus 0.3 s."""


@dataclass(frozen=True)
class SagittalBench:
    steps: int
    model_us_per_step: float
    model_s_per_leap: float
    mujoco_us_per_step: float
    rounds: int
    machine: str

    @property
    def ratio(self) -> float:
        """MuJoCo's time per step over the model's (> 1: the model is faster)."""
        return self.mujoco_us_per_step / self.model_us_per_step

    def report(self) -> str:
        mj_leap = self.mujoco_us_per_step * self.steps * 1e-6
        return (f"machine:                        {self.machine}\n"
                f"simulated leap:                 {LEAP_S:.2f} s = {self.steps} physics steps\n"
                f"sagittal model:                 {self.model_us_per_step:8.1f} us/step  "
                f"{self.model_s_per_leap:7.4f} s/leap\n"
                f"bare mj_step loop (robot scene):{self.mujoco_us_per_step:8.1f} us/step  "
                f"{mj_leap:7.4f} s/leap\n"
                f"ratio mj_step / model:          {self.ratio:8.2f}   (median of "
                f"{self.rounds} rounds)")


def standing_leap(params: RobotParams, model: SagittalModel, gait: GaitParams):
    """The bench's leap: standing start, the default knots' sequence led by A at t = 0."""
    seq = sequence_from_knots(SequenceKnots(), gait, params.electronics.control_rate)
    q_now, _ = BuehlerClock(gait).reference(0.0)
    ref = LeapReference.start(seq, seq, "A", 0.0, q_now, gait)
    hips = seq.unwrapped_to(q_now)[0]
    state = SagittalState.at_rest(model, z=standing_height(params) + 0.001, hip=0.0)
    state = SagittalState(state.x, state.z, 0.0, hips, state.rim)
    control = leap_control(ref, gait, 0.0, LEAP_S, 1.0 / params.electronics.control_rate)
    return state, control


def run_benchmark(rounds: int = 5, params: RobotParams | None = None,
                  config: ModelConfig | None = None) -> SagittalBench:
    params = params or default_params()
    config = config or ModelConfig()
    gait = GaitParams()
    model = build_model(params, config)
    state, control = standing_leap(params, model, gait)
    stop = Stop(LEAP_S)
    simulate(model, state, 0.0, control, stop)  # compile / load the kernels
    m = compile_scene(params, config)
    d = mujoco.MjData(m)
    steps = int(round(LEAP_S / config.timestep))
    model_t, mj_t = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        run = simulate(model, state, 0.0, control, stop)
        model_t.append((time.perf_counter() - t0) / run.steps)
        mujoco.mj_resetDataKeyframe(m, d, m.key(C.HOME_KEY).id)
        step = mujoco.mj_step
        t0 = time.perf_counter()
        for _ in range(steps):
            step(m, d)
        mj_t.append((time.perf_counter() - t0) / steps)
    per_step = float(np.median(model_t))
    return SagittalBench(steps, per_step * 1e6, per_step * steps, float(np.median(mj_t)) * 1e6,
                         rounds, machine_description())


def bench(rounds: int = 5) -> SagittalBench:
    """Run :func:`run_benchmark` and print its report (us/step and s/leap of both loops and
    their ratio)."""
    result = run_benchmark(rounds)
    print(result.report())
    return result


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    bench(a.rounds)


if __name__ == "__main__":
    main()
