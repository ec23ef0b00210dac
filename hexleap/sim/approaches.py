"""The robot's approaches to the obstacle, stopped at their leap's trigger: the states a leap
design starts from.

An approach is one autonomous trial (:class:`~hexleap.sim.leap_trial.LeapTrial`: run from
rest, see the obstacle, regulate the stride) run up to the control tick at which its leap
would start, and kept as what a model needs to run the leap from there: the robot's full
MuJoCo state then (``qpos``, ``qvel``), the trigger's time and lead tripod, the running
clock's hip references at the trigger (the controller unwraps the leap's sequence to them),
and where the obstacle is. :func:`robot_approaches` runs them; :meth:`Approach.sagittal_state`
maps one to the sagittal model.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import mujoco

from hexleap.errors import HexleapError
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings
from hexleap.sim.leap_prediction import Approach
from hexleap.sim.leap_trial import LeapTrial


def robot_approach(config: ExperimentConfig, leap: LeapSettings, base: Path,
                   start_distance: float, seed: int, model: mujoco.MjModel | None = None
                   ) -> tuple[Approach, LeapTrial]:
    """One approach (the state the trial kept at its trigger, :attr:`LeapTrial.trigger`) and
    its trial, back at the start of the trigger tick, ready to leap on."""
    c = replace(config, run=replace(config.run, seed=int(seed)))
    trial = LeapTrial(c, replace(leap, start_distance=float(start_distance)), base, model=model)
    n = int(round(c.run.duration / trial.sim.control_dt))
    for _ in range(n):
        snap = trial.snapshot()
        if not trial.advance(1):
            raise HexleapError(f"approach from {start_distance} m (seed {seed}): "
                               f"{trial.error}")
        if trial.trigger is not None:
            break
    else:
        raise HexleapError(f"approach from {start_distance} m (seed {seed}): the leap never "
                           f"started in {c.run.duration} s")
    approach = trial.trigger  # the state the trigger tick's controller step saw
    trial.restore(snap)
    return approach, trial


def robot_approaches(config: ExperimentConfig, leap: LeapSettings, base: Path,
                     start_distances, seeds, progress=None,
                     run_on_s: float | None = None) -> list[Approach]:
    """One :class:`Approach` per (start distance, seed), on one compiled scene. ``run_on_s``:
    each kept not at its trigger but run on into its leap (the config's sequences) to the
    control tick after the first one at or past ``run_on_s`` from the trigger (a release
    knot's: the tick its voltage step has acted for), its state then (``t_state``)."""
    if len(start_distances) != len(seeds) or not len(seeds):
        raise HexleapError(f"approaches: {len(start_distances)} start distances for "
                           f"{len(seeds)} seeds; give one seed per start distance")
    out, model = [], None
    for d0, seed in zip(start_distances, seeds):
        app, trial = robot_approach(config, leap, base, float(d0), int(seed), model)
        model = trial.sim.model
        if run_on_s is not None:
            app = _run_on(app, trial, run_on_s)
        out.append(app)
        if progress is not None:
            progress(app)
    return out


def _run_on(app: Approach, trial: LeapTrial, run_on_s: float) -> Approach:
    """``app`` with the state of its ``trial`` (back at the trigger tick) run on into the
    leap by ``run_on_s`` and one tick."""
    dt = trial.sim.control_dt
    ticks = math.ceil(run_on_s / dt - 1e-9) + 1
    if not trial.advance(ticks):
        raise HexleapError(f"approach from {app.start_distance} m (seed {app.seed}): "
                           f"{trial.error}")
    d = trial.sim.data
    return replace(app, qpos=tuple(map(float, d.qpos)), qvel=tuple(map(float, d.qvel)),
                   t_state=float(d.time))
