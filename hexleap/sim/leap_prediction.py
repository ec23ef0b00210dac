"""The model's prediction of a robot's leap from its trigger: the paper's method, one trial at a
time.

At the control tick whose controller step starts the leap, a trial keeps what a model needs to
run the leap from there (:class:`Approach`: the robot's full MuJoCo state, the trigger's time
and lead tripod, the running clock's hip references, the obstacle's place).
:func:`predict_from_trigger` runs the sagittal model (:mod:`hexleap.model.sagittal`, identified
on other trials) from that state under the same control the robot runs (the lead tripod's
sequence through the PD-to-voltage law, :func:`hexleap.planning.margin_design.predict_leap`),
against the trial's own hurdle as a ghost (measured, not touched, and not enlarged: no design
allowance), and returns its take-offs on the trial's clock beside what it expects of the
crossing. ``hexleap sim run`` puts it in the record as ``model_takeoff`` beside the robot's
``robot_takeoff``: how well the model predicts this very leap, not a design's leap.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.sagittal import (
    SagittalModel,
    SagittalState,
    build_model,
    state_from_mujoco,
)
from hexleap.params import default_params
from hexleap.planning.leap_sequence import LeapSequence
from hexleap.planning.margin_design import AS_BUILT, DesignApproach, predict_leap
from hexleap.planning.robot_leap import state_to_dict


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
    floor_friction: float | None = None
    """The floor's ``[ground] friction`` it ran on (None: not recorded)."""
    t_state: float | None = None
    """When ``qpos`` and ``qvel`` were taken, if not at the trigger: the robot run on into its
    leap (:func:`hexleap.sim.approaches.robot_approaches` ``run_on_s``) [s]."""

    def sagittal_state(self, model: SagittalModel, mj_model: mujoco.MjModel) -> SagittalState:
        """This approach's state in ``model`` (``mj_model``: the robot's scene, any obstacle
        position: only the robot's joints are read)."""
        data = mujoco.MjData(mj_model)
        data.qpos[:], data.qvel[:] = self.qpos, self.qvel
        data.time = self.t_trigger if self.t_state is None else self.t_state
        mujoco.mj_forward(mj_model, data)
        return state_from_mujoco(model, mj_model, data)

    def to_dict(self) -> dict:
        return {"start_distance": self.start_distance, "seed": self.seed,
                "t_trigger": self.t_trigger, "lead": self.lead,
                "clock_angles": list(self.clock_angles), "qpos": list(self.qpos),
                "qvel": list(self.qvel), "obstacle_x": self.obstacle_x, "d_j": self.d_j,
                "floor_friction": self.floor_friction, "t_state": self.t_state}

    @classmethod
    def from_dict(cls, d: dict) -> "Approach":
        return cls(float(d["start_distance"]), int(d["seed"]), float(d["t_trigger"]),
                   str(d["lead"]), tuple(map(float, d["clock_angles"])),
                   tuple(map(float, d["qpos"])), tuple(map(float, d["qvel"])),
                   float(d["obstacle_x"]), float(d["d_j"]), d.get("floor_friction"),
                   d.get("t_state"))


@lru_cache(maxsize=4)
def _model(params, model_config) -> SagittalModel:
    """The sagittal model of a robot (one build per robot and process: a sweep's trials share
    it)."""
    return build_model(params, model_config)


def predict_from_trigger(config, mj_model: mujoco.MjModel, approach: Approach,
                         sequence: LeapSequence) -> dict:
    """The sagittal model's leap of ``sequence`` (the lead tripod's, written as led by A) from
    ``approach``, toward the hurdle of ``config``'s ``[scene]``: ``takeoff`` per step
    (``first``, ``second``: t on the trial clock; COM x, z [m], vx, vz [m/s], pitch and pitch
    rate in degrees, the robot's ``robot_takeoff`` keys), ``clearance`` (signed, of the
    unhindered leap [m]), ``rise``, ``landing_pitch_deg``, ``upright``, ``passed`` and
    ``failed`` (why there is no second flight; "" otherwise)."""
    model = _model(config.params, config.model)
    state = approach.sagittal_state(model, mj_model)
    da = DesignApproach(state, approach.t_trigger, approach.lead,
                        np.asarray(approach.clock_angles), approach.obstacle_x,
                        config.scene.hurdle_height, config.scene.hurdle_depth)
    p, _ = predict_leap(model, da, sequence, config.gait, AS_BUILT)
    steps = {name: dict(to, t=to["t"] + approach.t_trigger)
             for name, to in zip(("first", "second"), p.takeoff)}
    return {"takeoff": steps, "clearance": p.clearance, "rise": p.rise,
            "landing_pitch_deg": p.landing_pitch_deg, "upright": p.upright,
            "passed": p.passed, "failed": p.failed}


def robot_leap_record(trial, source: str) -> dict:
    """One finished hurdle trial (a :class:`~hexleap.sim.leap_trial.LeapTrial` run past its
    landing) as the package's robot leap file (:mod:`hexleap.planning.robot_leap`): its
    trigger state as a sagittal state, the lead tripod's sequence, the experiment's
    ``[gait]``, ``[model]`` and ``[scene]`` and what the robot did. ``source``: the command
    that wrote it."""
    config, leap = trial.config, trial.leap
    if leap.scene != "hurdle":
        raise HexleapError(f"the robot leap file holds a hurdle leap, not a {leap.scene}'s")
    if config.params != default_params():
        raise HexleapError("the robot leap file is the package default robot's: the "
                           "experiment names its own params")
    r = trial.result()
    if trial.trigger is None or r.failed or "second" not in r.robot_takeoff:
        raise HexleapError(f"the trial did not leap: {r.error or 'no second take-off'}")
    app = trial.trigger
    model = _model(config.params, config.model)
    seq = trial.seq_b if app.lead == "B" else trial.seq
    return {
        "about": "The shipped hurdle trial: the robot's state at its leap's trigger and what "
                 "it then did; `hexleap model two-step` predicts it on the sagittal model.",
        "source": source, "trial": {"start_distance": leap.start_distance,
                                    "seed": config.run.seed},
        "gait": asdict(config.gait), "model": asdict(config.model),
        "scene": asdict(config.scene), "sequence": seq.as_saved().to_dict(),
        "trigger": {"t": app.t_trigger, "lead": app.lead,
                    "clock_angles": list(app.clock_angles), "obstacle_x": app.obstacle_x,
                    "d_j": app.d_j, "state": state_to_dict(app.sagittal_state(
                        model, trial.sim.model))},
        "robot": {"takeoff": r.robot_takeoff, "first_step_distance": r.first_step_distance,
                  "second_step_distance": r.second_step_distance,
                  "landing_pitch_deg": r.landing_pitch_deg,
                  "clearance": r.obstacle_clearance, "cleared": r.cleared,
                  "heading_change_deg": r.heading_change_deg}}
