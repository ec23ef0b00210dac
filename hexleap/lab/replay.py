"""Replay one stored leap trial on the sagittal model and compare the take-offs with the robot's.

For each step of the leap the model (:mod:`hexleap.model.sagittal`) starts at a control tick
from the robot's own stored state (``sim_qpos``, ``sim_qvel`` mapped by
:func:`~hexleap.model.sagittal.state_from_mujoco` on the trial's own scene):

* step 1 (``first``) at the trigger tick (``first_touchdown_s``), where the controller started
  the leap;
* step 2 (``second``) at the last tick before the second stance's first floor contact
  (``second_touchdown_s``): the model flies the rest of the first flight and touches down
  itself.

It is driven by the controller's own leap references for the lead tripod and the sequences the
trial ran (:class:`~hexleap.control.leap_controller.LeapReference`, rebuilt from the trigger
time and the stored hip angles, through :func:`~hexleap.model.sagittal.leap_control`: the PD
law at the robot's ticks), the hurdle in place, and stopped :data:`AFTER_TAKEOFF_S` after its
first take-off. Before running, the rebuilt control is checked against the robot's: at every
tick of both windows the PD law on the robot's stored hips must give the voltage the robot's
controller set (``sim_voltage``, to :data:`VOLTAGE_MATCH_V`), so a sequence file changed since
the trial ran is a reason, not a wrong replay.

Compared at each step's take-off (the last physics state on the ground, for both): the whole
robot's COM ``vx``, ``vz``, height ``z`` and pitch, and the stance time: from the stance's
start (step 1: the trigger; step 2: each one's own first floor contact) to the take-off. The
names (:data:`QUANTITIES`) are those of ``hexleap lab replay --json``.

:func:`replay_trial` returns a :class:`TrialReplay`: per step the robot's, the model's and
|model - robot|, the model's trajectory for the report's Fig. 12, and the row keys and arrays a
lab trial stores (``replay_*``). A replay that cannot run gives a ``reason``, never an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np

from hexleap.control.buehler_clock import PDVoltage
from hexleap.control.leap_controller import LeapReference
from hexleap.errors import HexleapError
from hexleap.model.sagittal import (Obstacle, SagittalModel, SagittalSettings, Stop,
                                    build_model, leap_control, simulate, state_from_mujoco)
from hexleap.model.sagittal.control import Control, HipReferences
from hexleap.model.sagittal.state import SagittalState
from hexleap.planning.margin_design import STEP_FLIGHT_MIN_S, step_flights
from hexleap.sim.leap_config import LeapSettings, grippy_sequence, leap_sequence
from hexleap.sim.readout import RobotIndex

STEPS = ("first", "second")
"""The leap's two steps, as the record names them."""
QUANTITIES = ("vx_m_s", "vz_m_s", "pitch_deg", "z_m", "stance_s")
"""What a replay compares at each take-off: COM forward and vertical velocity [m/s], pitch
[deg], COM height [m], stance time [s]."""
PAPER_TOLERANCE_KEYS = {"vx_m_s": "final_velocity_difference",
                        "vz_m_s": "final_velocity_difference",
                        "pitch_deg": "pitch_difference_deg", "z_m": "vertical_com_difference"}
"""Each quantity's tolerance in the paper's reported numbers (``[model_vs_robot]``)."""
STANCE_TOLERANCE_S = 0.005
"""The stance-time tolerance [s]. Ours: the paper states none for it (2.5 control ticks, about
7 % of its ~70 ms second stance)."""
AFTER_TAKEOFF_S = 0.005
"""The model runs this long past its take-off [s]."""
TAKEOFF_WINDOW_S = 0.06
"""The model must take off within this long after the robot did [s]."""
VOLTAGE_MATCH_V = 1e-6
"""The rebuilt control gives the robot's own voltages to this [V] (the same arithmetic)."""
ARRAY_KEYS = ("replay_time_s", "replay_x", "replay_z", "replay_vx", "replay_vz",
              "replay_pitch", "replay_pitch_rate", "replay_grf_vertical", "replay_grf_fore_aft")
"""The model's replayed trajectory a trial stores: both steps at the control ticks (trial
clock; COM [m], velocities [m/s], pitch [rad], pitch rate [rad/s], the floor's force on the
robot [N], mean over each tick), a NaN row between them."""
_ROBOT_KEYS = {"vx_m_s": "vx", "vz_m_s": "vz", "pitch_deg": "pitch_deg", "z_m": "z"}


def tolerance(paper: dict) -> dict[str, float]:
    """The tolerance of each quantity: the paper's model-robot differences (its reported
    numbers, ``[model_vs_robot]``) and :data:`STANCE_TOLERANCE_S`."""
    section = paper.get("model_vs_robot", {})
    out = {}
    for key, name in PAPER_TOLERANCE_KEYS.items():
        v = section.get(name)
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            raise HexleapError(f"the paper's numbers have no [model_vs_robot] {name}")
        out[key] = float(v)
    out["stance_s"] = STANCE_TOLERANCE_S
    return out


class ReplayError(HexleapError):
    """A stored trial that cannot be replayed (the reason)."""


@dataclass(frozen=True)
class StepInput:
    """What the replay of one step needs, from a stored trial."""

    step: str
    stance: int
    t0: float
    """Where the model starts [s, trial clock]: a control tick."""
    state: SagittalState
    control: Control
    t_end: float
    obstacle: Obstacle
    robot: dict[str, float]
    """The robot at the step's take-off (:data:`QUANTITIES`, and ``t``)."""
    stance_start: float | None
    """The stance's start for the stance time [s]; None: the model's own first floor
    contact."""
    whole_leap: Control | None = None
    """The first step's: the leap's control from the trigger past the second take-off (for
    :func:`leap_from_trigger`)."""
    t_touchdown2: float | None = None
    """The first step's: the sequence's second touch-down [s from the trigger], where the
    leap's second flight is looked for after (as a design's prediction looks)."""


@dataclass
class StepReplay:
    step: str
    robot: dict[str, float]
    model: dict[str, float] | None
    """The model at its take-off (:data:`QUANTITIES`, and ``t``); None: it did not take off
    in time (``reason``)."""
    error: dict[str, float] | None
    """|model - robot| of each quantity."""
    run: object = field(repr=False, default=None)
    reason: str = ""


@dataclass
class TrialReplay:
    steps: dict[str, StepReplay]
    reason: str = ""
    settings: SagittalSettings | None = None

    @property
    def ok(self) -> bool:
        return not self.reason and all(s.error is not None for s in self.steps.values())

    def row(self) -> dict:
        """The row keys a lab trial stores: ``replay_reason`` ("" when both steps replayed),
        ``replay_friction_*`` (the model's [sagittal] frictions), per step
        ``replay_start_<step>_s``, ``replay_takeoff_<step>_<quantity>`` (the model's take-off,
        ``_t`` its time) and ``replay_error_<step>_<quantity>`` (|model - robot|)."""
        row: dict = {"replay_reason": self.reason}
        if self.settings is not None:
            row["replay_friction_first_step"] = self.settings.friction_first_step
            row["replay_friction_second_step"] = self.settings.friction_second_step
        for name, s in self.steps.items():
            if s.run is not None:
                row[f"replay_start_{name}_s"] = float(s.run.trajectory.t[0])
            if s.model is not None:
                row[f"replay_takeoff_{name}_t"] = s.model["t"]
                for q in QUANTITIES:
                    row[f"replay_takeoff_{name}_{q}"] = s.model[q]
                    row[f"replay_error_{name}_{q}"] = s.error[q]
        return row

    def arrays(self) -> dict[str, np.ndarray]:
        """The model's replayed trajectory (:data:`ARRAY_KEYS`), empty without a run."""
        parts = []
        for s in self.steps.values():
            if s.run is None:
                continue
            tr = s.run.trajectory
            fz = tr.fn.sum(axis=1) + tr.shell_fn
            fx = tr.ft.sum(axis=1) + tr.shell_ft
            block = np.array([tr.t, tr.x, tr.z, tr.vx, tr.vz, tr.pitch, tr.pitch_rate, fz, fx])
            if parts:
                parts.append(np.full((len(ARRAY_KEYS), 1), np.nan))
            parts.append(block)
        if not parts:
            return {}
        return dict(zip(ARRAY_KEYS, np.concatenate(parts, axis=1)))


def _number(row: dict, key: str) -> float:
    v = row.get(key)
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise ReplayError(f"the trial's row has no {key}")
    return float(v)


def _robot_takeoff(row: dict, step: str, start_key: str) -> dict[str, float]:
    out = {q: _number(row, f"robot_takeoff_{step}_{k}") for q, k in _ROBOT_KEYS.items()}
    out["t"] = _number(row, f"{step}_takeoff_s")
    out["stance_s"] = out["t"] - _number(row, start_key)
    return out


def leap_reference(row: dict, arrays: dict, config, leap: LeapSettings, base: Path,
                   i_trigger: int) -> LeapReference:
    """The controller's leap references as the trial ran them: the lead tripod's sequence
    (B's mirrored), from the trigger tick, unwrapped to the hips' whole turns there (the
    controller unwraps to its clock's angles, which the hips follow within a fraction of a
    turn)."""
    lead = row.get("lead_tripod")
    if lead not in ("A", "B"):
        raise ReplayError("the trial's row names no lead tripod (no leap was triggered)")
    grippy = grippy_sequence(leap, base) if row.get("floor") == "grippy" else None
    if grippy is not None:  # the leap its floor chose
        seq_a = seq_b = grippy
    else:
        seq_a = leap_sequence(config, leap, base, "A")
        seq_b = leap_sequence(config, leap, base, "B")
    t = arrays["sim_time_s"]
    return LeapReference.start(seq_a, seq_b, lead, float(t[i_trigger]),
                               np.asarray(arrays["sim_hip_angle"][i_trigger], float),
                               config.gait)


def _check_control(reference: LeapReference, arrays: dict, config, ix: RobotIndex,
                   first: int, last: int) -> None:
    """The PD law on the references the model runs (``reference`` tabulated at the control
    ticks, as :func:`~hexleap.model.sagittal.control.leap_control` tabulates it) and the
    robot's stored hips gives, at every tick from ``first`` to ``last``, the voltage the
    robot's controller set then (stored with the tick after it: ``sim_voltage`` is what was
    applied over the tick)."""
    pd = PDVoltage(config.gait.kp, config.gait.kd, config.params.motor.voltage)
    t, qpos, qvel, volt = (arrays[k] for k in ("sim_time_s", "sim_qpos", "sim_qvel",
                                               "sim_voltage"))
    dt = 1.0 / config.params.electronics.control_rate
    last = min(last, len(t) - 2)
    table = HipReferences.of_leap(reference, float(t[first]), float(t[last]), dt)
    worst = 0.0
    for i in range(first, last + 1):
        j = int(round(float(t[i]) / dt)) - table.first_tick
        v = pd(table.q[j], table.w[j], qpos[i, ix.hip_qpos], qvel[i, ix.hip_dof])
        worst = max(worst, float(np.abs(v - volt[i + 1]).max()))
    if worst > VOLTAGE_MATCH_V:
        raise ReplayError(f"the model's leap control differs from the robot's by up to "
                          f"{worst:.3g} V (a sequence file changed since the trial ran?)")


def _state_at(model: SagittalModel, mj_model: mujoco.MjModel, arrays: dict, i: int
              ) -> SagittalState:
    d = mujoco.MjData(mj_model)
    d.qpos[:] = arrays["sim_qpos"][i]
    d.qvel[:] = arrays["sim_qvel"][i]
    d.time = float(arrays["sim_time_s"][i])
    return state_from_mujoco(model, mj_model, d)


def step_inputs(row: dict, arrays: dict, config, leap: LeapSettings, base: Path,
                mj_model: mujoco.MjModel, model: SagittalModel) -> dict[str, StepInput]:
    """Both steps' replay inputs from a stored trial (its row and arrays) run with ``config``
    and ``leap`` (``base``: where its sequence files are) in the scene ``mj_model``; raises
    :class:`ReplayError` with the reason when the trial cannot be replayed."""
    for key in ("sim_time_s", "sim_qpos", "sim_qvel", "sim_hip_angle", "sim_voltage"):
        if key not in arrays or not len(arrays[key]):
            raise ReplayError(f"the trial stored no {key} (the full state is needed)")
    if row.get("lab_stop") == "trigger":
        raise ReplayError("the trial stopped after its trigger: no take-off to compare")
    if leap.scene != "hurdle":
        raise ReplayError(f"the model replays hurdle leaps, not the {leap.scene}'s")
    t = np.asarray(arrays["sim_time_s"], float)
    if arrays["sim_qpos"].shape[1] != mj_model.nq or arrays["sim_qvel"].shape[1] != mj_model.nv:
        raise ReplayError("the stored state is not of the trial's rebuilt robot")
    robot = {"first": _robot_takeoff(row, "first", "first_touchdown_s"),
             "second": _robot_takeoff(row, "second", "second_touchdown_s")}
    t_trig, t_td2 = _number(row, "first_touchdown_s"), _number(row, "second_touchdown_s")
    i1 = int(np.argmin(np.abs(t - t_trig)))
    if abs(t[i1] - t_trig) > 1e-6:
        raise ReplayError("the trigger is not a stored tick")
    i2 = int(np.searchsorted(t, t_td2 - 1e-9)) - 1  # the last tick before the touch-down
    if not i1 < i2 < len(t) - 1:
        raise ReplayError("the second touch-down lies outside the stored ticks")
    reference = leap_reference(row, arrays, config, leap, base, i1)
    ix = RobotIndex.of(mj_model)
    dt = 1.0 / config.params.electronics.control_rate
    ends = {name: robot[name]["t"] + TAKEOFF_WINDOW_S for name in STEPS}
    _check_control(reference, arrays, config, ix, i1,
                   int(np.searchsorted(t, robot["first"]["t"])))
    _check_control(reference, arrays, config, ix, i2,
                   int(np.searchsorted(t, robot["second"]["t"])))
    obstacle = Obstacle(_number(row, "obstacle_x"), config.scene.hurdle_height,
                        config.scene.hurdle_depth)  # the hurdle the trial ran against
    out = {}
    for name, stance, i, start in (("first", 1, i1, float(t[i1])), ("second", 2, i2, None)):
        t0 = float(t[i])
        out[name] = StepInput(name, stance, t0, _state_at(model, mj_model, arrays, i),
                              leap_control(reference, config.gait, t0, ends[name], dt),
                              ends[name], obstacle, robot[name], start)
    out["first"] = replace(out["first"], whole_leap=leap_control(
        reference, config.gait, out["first"].t0, ends["second"], dt),
        t_touchdown2=reference.sequence.knots.get("t_touchdown2"))
    return out


def run_step(model: SagittalModel, inp: StepInput) -> StepReplay:
    """One step's replay: the model from ``inp`` to a little past its take-off."""
    run = simulate(model, inp.state, inp.t0, inp.control,
                   Stop(inp.t_end, after_takeoff=AFTER_TAKEOFF_S), obstacle=inp.obstacle,
                   stance=inp.stance)
    take = run.takeoff(1)
    if take is None:
        return StepReplay(inp.step, inp.robot, None, None, run,
                          f"the model's {inp.step} step did not take off within "
                          f"{1000 * TAKEOFF_WINDOW_S:.0f} ms of the robot's")
    start = inp.stance_start
    if start is None:  # its own first floor contact
        starts = [iv[0][0] for iv in run.contact_intervals.values() if iv]
        start = min(starts) if starts else inp.t0
    model_to = {"t": take["t"], "vx_m_s": take["vx"], "vz_m_s": take["vz"],
                "pitch_deg": math.degrees(take["pitch"]), "z_m": take["z"],
                "stance_s": take["t"] - start}
    error = {q: abs(model_to[q] - inp.robot[q]) for q in QUANTITIES}
    return StepReplay(inp.step, inp.robot, model_to, error, run)


def leap_from_trigger(model: SagittalModel, inputs: dict[str, StepInput]) -> StepReplay:
    """The whole leap predicted from the trigger, as a design predicts it (no restart at the
    second touch-down): the model's second take-off against the robot's. Its ``stance_s``
    error is the second take-off's time error (both on the trial clock)."""
    first, second = inputs["first"], inputs["second"]
    run = simulate(model, first.state, first.t0, first.whole_leap,
                   Stop(second.t_end, min_flight=STEP_FLIGHT_MIN_S), obstacle=first.obstacle,
                   stance=1)
    flights = step_flights(run, first.t0, first.t_touchdown2)
    if len(flights) < 2:
        return StepReplay("second", second.robot, None, None, run,
                          "the model's leap from the trigger had no second flight by the "
                          "robot's second take-off")
    take = flights[1].takeoff
    model_to = {"t": take["t"], "vx_m_s": take["vx"], "vz_m_s": take["vz"],
                "pitch_deg": math.degrees(take["pitch"]), "z_m": take["z"],
                "stance_s": take["t"] - second.robot["t"] + second.robot["stance_s"]}
    error = {q: abs(model_to[q] - second.robot[q]) for q in QUANTITIES}
    return StepReplay("second", second.robot, model_to, error, run)


def replay_inputs(inputs: dict[str, StepInput], model: SagittalModel) -> TrialReplay:
    """Both steps' replays from their inputs (:func:`step_inputs`)."""
    steps = {name: run_step(model, inp) for name, inp in inputs.items()}
    reason = "; ".join(s.reason for s in steps.values() if s.reason)
    return TrialReplay(steps, reason, model.settings)


def replay_trial(row: dict, arrays: dict, config, leap: LeapSettings, base: Path,
                 mj_model: mujoco.MjModel, settings: SagittalSettings | None = None,
                 model: SagittalModel | None = None) -> TrialReplay:
    """A stored trial replayed on the sagittal model (``settings``: its [sagittal], default
    the package's; ``model``: one already built for the trial's robot). A trial that cannot
    be replayed gives a :class:`TrialReplay` with its ``reason`` and no steps."""
    try:
        model = model or build_model(config.params, config.model, settings)
        return replay_inputs(step_inputs(row, arrays, config, leap, base, mj_model, model),
                             model)
    except HexleapError as exc:
        return TrialReplay({}, str(exc) or type(exc).__name__,
                           model.settings if model is not None else settings)


__all__ = ["replay_trial", "replay_inputs", "leap_from_trigger", "step_inputs", "run_step", "tolerance",
           "TrialReplay", "StepReplay", "StepInput", "ReplayError", "STEPS", "QUANTITIES",
           "STANCE_TOLERANCE_S", "ARRAY_KEYS"]
