"""The design's cost on the model against the robot: ``hexleap plan bench CONFIG``.

A leap design judges thousands of candidate sequences, each from every approach; this measures
what one judgement costs on each side, side by side in one run. The robot (MuJoCo) runs one
approach to its leap's trigger (:func:`hexleap.sim.approaches.robot_approach`); from that one
state, rounds alternate

* the **model**: the sagittal model's predicted leap (:func:`hexleap.planning.margin_design.
  predict_leap`, what the design evaluates), and
* the **robot**: the MuJoCo trial restored to the trigger's snapshot and run on, leap
  controller and all, over the same span of the leap as the model's prediction.

The report gives both medians, their ratio, and what the design written beside CONFIG
(``[leap] model_design``: its evaluations per lead tripod) costs at each.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.sagittal import build_model
from hexleap.planning.margin_design import DesignApproach, DesignSettings, predict_leap
from hexleap.sim.approaches import robot_approach
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings, leap_sequence


@dataclass(frozen=True)
class DesignBench:
    """One model leap against one robot rollout of the same leap (medians; SI units)."""

    lead: str
    leap_span_s: float
    """Simulated time of the leap both run (trigger to the model's stop) [s]."""
    model_s: float
    """Wall time of one predicted leap [s]."""
    robot_s: float
    """Wall time of the robot's rollout over the same span [s]."""
    rounds: int
    design_evaluations: int | None
    """Predicted leaps the shipped design evaluated (both leads), where it says."""

    @property
    def ratio(self) -> float:
        return self.robot_s / self.model_s

    def report(self) -> str:
        lines = [f"one leap from the robot's trigger state (tripod {self.lead} leads, "
                 f"{self.leap_span_s:.3f} s of leap), medians of {self.rounds} rounds:",
                 f"  model (sagittal, predicted leap): {self.model_s * 1e3:8.1f} ms",
                 f"  robot (MuJoCo rollout, same span): {self.robot_s * 1e3:7.1f} ms",
                 f"  robot / model: {self.ratio:.2f}"]
        if self.design_evaluations:
            n = self.design_evaluations
            lines.append(f"the design beside this config evaluated {n} leaps: "
                         f"{n * self.model_s / 60:.0f} min on the model, "
                         f"{n * self.robot_s / 60:.0f} min as robot rollouts (one core)")
        return "\n".join(lines)


def design_evaluations(leap: LeapSettings, base: Path) -> int | None:
    """The predicted leaps the config's design evaluated over all its rounds (its
    ``model_design`` file's ``leap_predictions``), or None where it does not say."""
    if not leap.model_design:
        return None
    try:
        data = json.loads((base / leap.model_design).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    total = data.get("leap_predictions") if isinstance(data, dict) else None
    return int(total) if isinstance(total, int) else None


def bench_design(config: ExperimentConfig, leap: LeapSettings, base: Path,
                 start_distance: float | None = None, seed: int = 3000,
                 rounds: int = 3) -> DesignBench:
    """Time the model's leap against the robot's from one approach (see the module)."""
    if leap.scene != "hurdle":
        raise HexleapError(f"the design bench needs a hurdle leap experiment ([leap] scene = "
                           f"\"hurdle\"), not scene {leap.scene!r}")
    d0 = leap.start_distance if start_distance is None else start_distance
    approach, trial = robot_approach(config, leap, base, d0, seed)
    model = build_model(config.params, config.model)
    settings = DesignSettings()
    seq = leap_sequence(config, leap, base, approach.lead)
    da = DesignApproach(approach.sagittal_state(model, trial.sim.model), approach.t_trigger,
                        approach.lead, np.asarray(approach.clock_angles), approach.obstacle_x)
    _, run = predict_leap(model, da, seq, config.gait, settings)  # compiles, and the span
    span = float(run.trajectory.t[-1] - approach.t_trigger)
    ticks = max(1, int(round(span / trial.sim.control_dt)))
    snap = trial.snapshot()
    model_s, robot_s = [], []
    for _ in range(rounds):
        t = time.perf_counter()
        predict_leap(model, da, seq, config.gait, settings)
        model_s.append(time.perf_counter() - t)
        trial.restore(snap)
        t = time.perf_counter()
        trial.advance(ticks)
        robot_s.append(time.perf_counter() - t)
    return DesignBench(approach.lead, span, float(np.median(model_s)),
                       float(np.median(robot_s)), rounds, design_evaluations(leap, base))
