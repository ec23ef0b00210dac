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

from dataclasses import dataclass, replace
from pathlib import Path

import mujoco

from hexleap.control.leap_controller import FIRST_STEP
from hexleap.errors import HexleapError
from hexleap.model.sagittal import SagittalModel, SagittalState, state_from_mujoco
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings
from hexleap.sim.leap_trial import LeapTrial


@dataclass(frozen=True)
class Approach:
    """The robot at its leap's trigger (SI units; the trial's own clock)."""

    start_distance: float
    seed: int
    t_trigger: float
    lead: str
    """The tripod whose touch-down triggers the leap (its sequence runs: A's, or B's
    mirrored)."""
    clock_angles: tuple[float, ...]
    """The running clock's six hip references at the trigger [rad], leg order."""
    qpos: tuple[float, ...]
    qvel: tuple[float, ...]
    obstacle_x: float
    """The obstacle's near face [m]."""
    d_j: float
    """The front of the robot to the obstacle at the trigger [m]."""

    def sagittal_state(self, model: SagittalModel, mj_model: mujoco.MjModel) -> SagittalState:
        """This approach's state in ``model`` (``mj_model``: the robot's scene, any obstacle
        position: only the robot's joints are read)."""
        data = mujoco.MjData(mj_model)
        data.qpos[:], data.qvel[:] = self.qpos, self.qvel
        data.time = self.t_trigger
        mujoco.mj_forward(mj_model, data)
        return state_from_mujoco(model, mj_model, data)

    def to_dict(self) -> dict:
        return {"start_distance": self.start_distance, "seed": self.seed,
                "t_trigger": self.t_trigger, "lead": self.lead,
                "clock_angles": list(self.clock_angles), "qpos": list(self.qpos),
                "qvel": list(self.qvel), "obstacle_x": self.obstacle_x, "d_j": self.d_j}

    @classmethod
    def from_dict(cls, d: dict) -> "Approach":
        return cls(float(d["start_distance"]), int(d["seed"]), float(d["t_trigger"]),
                   str(d["lead"]), tuple(map(float, d["clock_angles"])),
                   tuple(map(float, d["qpos"])), tuple(map(float, d["qvel"])),
                   float(d["obstacle_x"]), float(d["d_j"]))


def robot_approach(config: ExperimentConfig, leap: LeapSettings, base: Path,
                   start_distance: float, seed: int, model: mujoco.MjModel | None = None
                   ) -> tuple[Approach, LeapTrial]:
    """One approach (and its trial, stopped at the trigger tick, ready to leap on): the trial
    runs tick by tick, and the tick whose controller step would start the leap is run again
    from its snapshot so the state kept is the one the controller saw."""
    c = replace(config, run=replace(config.run, seed=int(seed)))
    trial = LeapTrial(c, replace(leap, start_distance=float(start_distance)), base, model=model)
    n = int(round(c.run.duration / trial.sim.control_dt))
    for _ in range(n):
        snap = trial.snapshot()
        if not trial.advance(1):
            raise HexleapError(f"approach from {start_distance} m (seed {seed}): "
                               f"{trial.error}")
        if trial.ctl.state == FIRST_STEP:
            break
    else:
        raise HexleapError(f"approach from {start_distance} m (seed {seed}): the leap never "
                           f"started in {c.run.duration} s")
    trig = [tr for tr in trial.ctl.transitions if tr["state"] == FIRST_STEP][0]
    trial.restore(snap)
    d = trial.sim.data
    angles, _ = trial.ctl.clock.reference(d.time)
    front = float(d.qpos[trial.sim.index.root_qpos]) + c.params.body.length / 2
    return Approach(float(start_distance), int(seed), float(d.time), trig["lead_tripod"],
                    tuple(map(float, angles)), tuple(map(float, d.qpos)),
                    tuple(map(float, d.qvel)), float(trial.obstacle_x),
                    float(trial.obstacle_x - front)), trial


def robot_approaches(config: ExperimentConfig, leap: LeapSettings, base: Path,
                     start_distances, seeds, progress=None) -> list[Approach]:
    """One :class:`Approach` per (start distance, seed), on one compiled scene."""
    if len(start_distances) != len(seeds) or not len(seeds):
        raise HexleapError(f"approaches: {len(start_distances)} start distances for "
                           f"{len(seeds)} seeds; give one seed per start distance")
    out, model = [], None
    for d0, seed in zip(start_distances, seeds):
        app, trial = robot_approach(config, leap, base, float(d0), int(seed), model)
        model = trial.sim.model
        out.append(app)
        if progress is not None:
            progress(app)
    return out

