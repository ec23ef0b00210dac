"""The lab's hurdle trial: the autonomous leap (:mod:`hexleap.sim.leap_trial`) with the lab's
instruments on it, as a :class:`~hexleap.lab.trial.TrialOutcome`.

The leap keeps its own control loop (:meth:`LeapTrial.advance`); the instruments watch it
through the loop's observer hook (``on_tick``, called after every 500 Hz control tick), which
only reads the state, so the leap's physics and record are bit-identical with or without the
lab (a test checks). What that costs:

* The leap steps a control period with :meth:`RobotSim.advance` (ending with ``mj_step1``), so
  after a tick sites, sensors and contacts belong to the tick's state, as in the lab's
  running trials. The IMU's accelerometer is that of the tick's last physics step.
* The force plate samples at the control rate (500 Hz, not the plate's usual 1 kHz), each
  sample the mean of the tick's physics steps' forces (the loop's ``on_step`` hook: the plate's
  low-pass, :mod:`hexleap.sensors.force_plate`). Its rectangle lies on the runway before the
  hurdle (:data:`PLATE_BEHIND_D_J_M`), under the leap's second step.
* ``range_m``: the IR rangefinder's reading as the controller uses it (front of the robot to
  the obstacle, :meth:`ObstacleRanger.front_distance`), one sample per fresh reading, NaN when
  it saw no obstacle.
* ``markers_obstacle_distance`` (on ``markers_time_s``): the front of the robot (the chassis
  frame's front edge, rebuilt from the markers) to the hurdle's near face, the lab's measure of
  the approach (Fig. 10; the IR sensor folds readings below its 0.8 m-class minimum range).
* ``sim_phase``: the leap state machine's state every tick.
* ``replay_*``: the sagittal model's replay of the trial's two stances from the robot's own
  stored state (:mod:`hexleap.lab.replay`): its trajectory (``replay_time_s``, ...) and in
  the row its take-offs and |model - robot| at each (``replay_takeoff_*``,
  ``replay_error_*``); a replay that cannot run leaves its ``replay_reason``.
* ``model_*``: the three-leg model's prediction from the design ``[leap] model_design`` names
  (``hexleap plan leap --out``). The design records each step's trajectory (``t, x, z,
  pitch_deg`` from that step's touch-down); the model's velocities here are finite differences
  of it (``np.gradient``). Each step is put on the trial's clock at the robot's own touch-down
  of that step (first step: the leap's trigger; second: the second touch-down), its forward
  position at the robot's COM there: the model predicts each step from its touch-down.
  ``model_grf_time_s``, ``model_grf_vertical``, ``model_grf_fore_aft``: the model's predicted
  ground reaction force on the whole robot [N] (the design's ``grf`` of each step, zero in
  the step's flight), on the same clock and anchors, NaN rows between the steps.

Row: the leap record (``cleared``, ``d_j``, ``first_step_distance``, ..., ``transitions`` as
JSON text, ``robot_takeoff_*``, ``model_takeoff_*`` and ``model_prediction_*`` (the sagittal
model from the trial's trigger), ``design_takeoff_*``, ``shell_touched_ground``) by
:func:`flatten_record`, with the leap's events at physics-step resolution the report reads:
``first_touchdown_s`` (the leap's trigger, where d_j is measured: the tripod's touch-down that
starts the first step, P_A), ``first_takeoff_s``, ``second_touchdown_s`` (P_C: the first
physics state on the ground after the first flight), ``second_takeoff_s`` (the second step's
last state on the ground) and ``landing_s`` (P_E); and
``leap_sequence`` (the file the leap ran: ``sequence``, or ``sequence_b`` when tripod B
led), ``lead_tripod``, ``model_design``, ``model_design_is_sequence`` (did the robot run the
design's own sequence?), ``obstacle_x`` / ``obstacle_height`` / ``obstacle_depth``,
``robot_mass`` (the simulated robot's [kg], for the report's impulses),
``model_touchdown_impulse_second`` (the design's vertical impulse of its second touch-down
impact [N s], which no force sample holds), and with the plate
``plate_center_x`` / ``_y``, ``plate_size_x`` / ``_y``, ``max_plate_fz``.

A batch may end trials early: ``[set] "lab.stop" = "trigger"`` stops each trial
:data:`STOP_AFTER_TRIGGER_S` after the leap's trigger (the stride-regulation experiment needs
only the approach and d_j); such rows carry no ``cleared`` (nor ``passed_in_flight``,
``landed_upright``, ``resumed_running``).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from hexleap.control.leap_controller import FIRST_STEP
from hexleap.errors import HexleapError
from hexleap.lab.instrumented import _Truth
from hexleap.lab.replay import replay_trial
from hexleap.lab.trial import TrialOutcome, flatten_record
from hexleap.planning.margin_design import design_for_lead
from hexleap.robot.scene_settings import SceneSettings
from hexleap.sensors.force_plate import ForcePlate
from hexleap.sensors.imu import Imu
from hexleap.sensors.markers import marker_logger
from hexleap.sim.leap_trial import LeapTrial

EVENT_KEYS = ("first_touchdown_s", "first_takeoff_s", "second_touchdown_s", "second_takeoff_s",
              "landing_s")
"""The leap's events in the row (the record's, at physics-step resolution)."""
PLATE_BEHIND_D_J_M = 0.035
"""The force plate's centre lies ``[leap] d_j`` minus this before the hurdle's near face [m]
(with a ``d_j_b``, the mean of the two targets: a B-led leap starts closer):
the second step stands where the regulation puts the robot. With d_j 0.315 m the legs'
second-step contacts lay 0.077-0.486 m before the face in the four trials of
``lab_default.toml`` (centre 0.28 m: the plate weighed 76-99 % of the step; with its far
edge at the face the hind legs stood off it, 57-76 %)."""
STOP_AFTER_TRIGGER_S = 0.1
"""With ``lab.stop = "trigger"``: simulated time after the leap's trigger before stopping [s]."""
LAB_STOPS = ("end", "trigger")


class LeapLab:
    """The lab's instruments on one :class:`~hexleap.sim.leap_trial.LeapTrial`: call
    :meth:`tick` from the trial's ``on_tick`` hook, then :meth:`arrays`."""

    def __init__(self, trial, instruments, seed: int, n: int) -> None:

        sim = trial.sim
        self.trial, self.sim, self.inst = trial, sim, instruments
        s_markers, s_imu = np.random.SeedSequence([seed, 0x1AB]).spawn(2)
        self.markers = (marker_logger(sim, instruments.markers, np.random.default_rng(s_markers))
                        if instruments.markers else None)
        self.imu = Imu(instruments.imu, np.random.default_rng(s_imu)) if instruments.imu else None
        self.plate = None
        if instruments.plate:
            # the leap starts d_j (A-led) or d_j_b (B-led) before the hurdle, and which one
            # is known only at the trigger: the plate is centred between the two
            leap = trial.leap
            d_j = 0.5 * (leap.d_j + (leap.d_j if leap.d_j_b is None else leap.d_j_b))
            spec = replace(instruments.plate, rate=1.0 / sim.control_dt,
                           center=(trial.obstacle_x - (d_j - PLATE_BEHIND_D_J_M),
                                   instruments.plate.center[1]))
            self.plate = ForcePlate(sim.model, spec)
        self.truth = _Truth(n, phases=False, nq=sim.model.nq if instruments.full_state else 0,
                            nv=sim.model.nv)
        self.phase: list[str] = []
        self.range_t: list[float] = []
        self.range_m: list[float] = []
        self.dt = sim.model.opt.timestep

    def tick(self, trial) -> None:
        sim, d = self.sim, self.sim.data
        if self.truth.n >= len(self.truth.traj.time):
            return  # more ticks than planned (a caller advancing further): ignore the rest
        self.truth.record(sim, None, False)
        self.phase.append(str(trial.ctl.state))
        t = d.time  # a tick ends with mj_step1: sites, sensors, contacts are this state's
        if self.markers and self.markers.due(t):
            self.markers.sample(t, sim.marker_positions())
        if self.imu and self.imu.due(t):
            self.imu.sample(t, sim.imu_gyro(), sim.imu_accel())
        if self.inst.rangefinder and trial.sensor.fresh:
            front = trial.ranger.front_distance(trial.sensor.value, trial.rec.pitch[-2]
                                                if len(trial.rec.pitch) > 1 else 0.0)
            self.range_t.append(d.time - sim.control_dt)  # read at the tick's start
            self.range_m.append(math.nan if front is None else front)

    def arrays(self) -> dict[str, np.ndarray]:
        out = self.truth.arrays(False)
        out["sim_phase"] = np.array(self.phase, dtype=str)
        if self.inst.rangefinder:
            out["range_time_s"] = np.array(self.range_t)
            out["range_m"] = np.array(self.range_m)
        for inst in (self.markers, self.plate, self.imu):
            if inst is not None:
                out.update(inst.arrays())
        if self.markers is not None:
            from hexleap.sensors.markers import fit_poses

            fit = fit_poses(self.markers.layout, out["markers_pos"])
            front = fit.point(np.array([self.sim.config.params.body.length / 2, 0.0, 0.0]))
            out["markers_obstacle_distance"] = self.trial.obstacle_x - front[:, 0]
        return out


# -- the model's prediction -------------------------------------------------------------------


MODEL_KEYS = ("model_time_s", "model_x", "model_z", "model_pitch", "model_vx", "model_vz",
              "model_pitch_rate")


MODEL_GRF_KEYS = ("model_grf_time_s", "model_grf_vertical", "model_grf_fore_aft")


def _joined(parts: list[np.ndarray], keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Blocks (len(keys), n_k) joined with one NaN column between them."""
    nan = np.full((len(keys), 1), np.nan)
    blocks = [b for k, part in enumerate(parts) for b in ((nan, part) if k else (part,))]
    return dict(zip(keys, np.concatenate(blocks, axis=1)))


def model_grf_arrays(design: dict, anchors: list[float]) -> dict[str, np.ndarray]:
    """The design's predicted ground reaction force of each step (its ``grf``: stance samples,
    then zero from take-off to the end of its flight) on the trial's clock, step k from
    ``anchors[k]`` and cut where the next step starts. Empty when the design has no ``grf``
    (a design written before it recorded forces)."""
    parts = []
    for k, (name, t0) in enumerate(zip(("first", "second"), anchors)):
        step = design.get(name, {})
        grf = step.get("grf") or {}
        if not all(len(grf.get(key, ())) > 2 for key in ("t", "vertical", "fore_aft")):
            return {}
        t = np.asarray(grf["t"], float)
        flight = float(step.get("flight_time", 0.0))
        end = t[-1] + (flight if math.isfinite(flight) else 0.0)
        # the force drops to zero at take-off (a leg may leave loaded) and stays zero in flight
        cols = np.array([t0 + np.r_[t, t[-1], end],
                         np.r_[np.asarray(grf["vertical"], float), 0.0, 0.0],
                         np.r_[np.asarray(grf["fore_aft"], float), 0.0, 0.0]])
        if k + 1 < len(anchors):
            cols = cols[:, cols[0] < anchors[k + 1]]
        parts.append(cols)
    return _joined(parts, MODEL_GRF_KEYS)


def model_arrays(design: dict, anchors: list[tuple[float, float]]) -> dict[str, np.ndarray]:
    """The design's two steps on the trial's clock: step k starts at ``anchors[k] = (time,
    COM x)``; a step is cut where the next one starts; NaN rows separate the steps. With the
    design's predicted forces (:func:`model_grf_arrays`) when it has them."""
    parts = []
    for k, (name, (t0, x0)) in enumerate(zip(("first", "second"), anchors)):
        tr = design.get(name, {}).get("trajectory") or {}
        if not all(key in tr and len(tr[key]) > 2 for key in ("t", "x", "z", "pitch_deg")):
            raise HexleapError(f"[leap] model_design: the design's {name} step has no "
                               "trajectory (t, x, z, pitch_deg): re-run hexleap plan leap --out")
        t = np.asarray(tr["t"], float)
        x, z = np.asarray(tr["x"], float), np.asarray(tr["z"], float)
        pitch = np.radians(np.asarray(tr["pitch_deg"], float))
        cols = [t0 + t, x0 + x, z, pitch, np.gradient(x, t), np.gradient(z, t),
                np.gradient(pitch, t)]
        if k + 1 < len(anchors):
            keep = cols[0] < anchors[k + 1][0]
            cols = [c[keep] for c in cols]
        parts.append(np.array(cols))
    return _joined(parts, MODEL_KEYS) | model_grf_arrays(design, [t0 for t0, _ in anchors])


def load_design(base: Path, name: str) -> dict:
    try:
        return json.loads((Path(base) / name).read_text())
    except (OSError, ValueError) as exc:
        raise HexleapError(f"[leap] model_design {name}: {exc}") from None


def _obstacle_size(kind: str, scene: SceneSettings) -> dict[str, float]:
    """The obstacle's height and depth [m] for the report's drawing (a hurdle only): the
    experiment's ``[scene]``, the one the trial ran against."""

    if kind != "hurdle":
        return {}
    return {"obstacle_height": scene.hurdle_height, "obstacle_depth": scene.hurdle_depth}


def _same_knots(design_knots: dict, sequence) -> bool:
    """Did the robot run the design's own sequence (its knots, to 1e-6)?"""
    knots = getattr(sequence, "knots", None) or {}
    shared = set(design_knots) & set(knots)
    return bool(shared) and all(abs(float(design_knots[k]) - float(knots[k])) < 1e-6
                                for k in shared)


# -- one trial ------------------------------------------------------------------------------------


def split_lab_table(experiment: dict) -> tuple[dict, str]:
    """The experiment without its ``[lab]`` table, and ``lab.stop``."""
    experiment = dict(experiment)
    lab = experiment.pop("lab", {})
    if not isinstance(lab, dict) or set(lab) - {"stop"}:
        raise HexleapError(f"[lab] {lab!r}: the only key is stop = \"end\" or \"trigger\"")
    stop = lab.get("stop", "end")
    if stop not in LAB_STOPS:
        raise HexleapError(f"lab.stop = {stop!r}; known: {', '.join(LAB_STOPS)}")
    return experiment, stop


def run_leap_lab(config, leap, base: Path, instruments, duration: float | None = None,
                 stop: str = "end", model=None, on_tick=None) -> TrialOutcome:
    """One leap trial with the lab's instruments: row (the leap record + times) and arrays
    (instruments, ``sim_*`` truth, ``sim_phase``, ``model_*``). ``on_tick(trial, lab)``: a
    further observer (a recording). The outcome's ``result`` is the leap's
    :class:`LeapTrialResult`."""

    duration = config.run.duration if duration is None else duration
    design = load_design(base, leap.model_design) if leap.model_design else None
    trial = LeapTrial(config, leap, base, model=model)
    n = int(round(duration / trial.sim.control_dt))
    lab = LeapLab(trial, instruments, config.run.seed, n)

    def tick(tr):
        lab.tick(tr)
        if on_tick is not None:
            on_tick(tr, lab)

    d = trial.sim.data
    step = (lambda: lab.plate.add_step(d)) if lab.plate is not None else None
    if stop == "trigger":
        trig: list[float] = []

        def after_trigger(ctl) -> bool:
            if not trig and ctl.state == FIRST_STEP:
                trig.append(trial.sim.data.time)
            return bool(trig) and trial.sim.data.time >= trig[0] + STOP_AFTER_TRIGGER_S - 1e-9

        trial.advance(n, stop=after_trigger, on_tick=tick, on_step=step)
    else:
        trial.advance(n, on_tick=tick, on_step=step)
    result = trial.result(predict=True)
    record = result.to_dict()
    arrays = lab.arrays()
    times = {k: record[k] for k in EVENT_KEYS if record.get(k) is not None}
    row: dict[str, Any] = {"seed": int(config.run.seed), "failed": bool(result.failed),
                           "reason": result.error if result.failed else "",
                           "note": "" if result.failed else result.error,
                           "warnings": ",".join(result.warnings), "lab_stop": stop}
    row.update(flatten_record({k: v for k, v in record.items()
                               if k not in ("failed", "error", "warnings")}))
    if stop == "trigger":  # no leap was run to its end: what it would have done is unknown
        for key in ("cleared", "passed_in_flight", "landed_upright", "resumed_running"):
            row.pop(key, None)
    used = trial.ctl.leap_sequence  # the lead tripod's (None: no leap)
    if design is not None:
        design = design_for_lead(design, trial.ctl.lead_tripod)
    lead = trial.ctl.lead_tripod or ""
    row.update(leap_sequence=leap.sequence_file(lead or "A") or "knots",
               lead_tripod=lead, model_design=leap.model_design or "",
               obstacle_x=float(trial.obstacle_x), robot_mass=float(config.params.body.mass),
               **_obstacle_size(leap.scene, config.scene))
    if design is not None:
        row["model_design_is_sequence"] = _same_knots(design.get("knots", {}),
                                                      used if used is not None else trial.seq)
        # the model's second touch-down impact: an impulse, not a sampled force
        jump = (design.get("second", {}).get("grf") or {}).get("touchdown_impulse") or {}
        row["model_touchdown_impulse_second"] = float(jump.get("vertical", 0.0))
    if lab.plate:
        spec = lab.plate.spec
        row.update(plate_center_x=spec.center[0], plate_center_y=spec.center[1],
                   plate_size_x=spec.size[0], plate_size_y=spec.size[1],
                   max_plate_fz=float(arrays["plate_force"][:, 2].max())
                   if len(arrays["plate_force"]) else math.nan)
    if design is not None and "first_touchdown_s" in times and "second_touchdown_s" in times:
        t_sim, x_sim = arrays["sim_time_s"], arrays["sim_com"][:, 0]
        anchors = [(times[k], float(np.interp(times[k], t_sim, x_sim)))
                   for k in ("first_touchdown_s", "second_touchdown_s")]
        arrays.update(model_arrays(design, anchors))
    _replay(row, arrays, config, leap, base, trial.sim.model)
    return TrialOutcome(row, arrays, result)


def _replay(row: dict, arrays: dict, config, leap, base: Path, mj_model) -> None:
    """The sagittal model's replay of the trial's two stances from its stored state
    (:mod:`hexleap.lab.replay`): ``replay_*`` row keys and arrays. A replay that cannot run
    is its ``replay_reason``, never a failed trial."""
    try:
        rep = replay_trial(row, arrays, config, leap, base, mj_model)
    except Exception as exc:  # noqa: BLE001 -- the model's failure is not the trial's
        row["replay_reason"] = f"{type(exc).__name__}: {exc}"[:300]
        return
    row.update(rep.row())
    arrays.update(rep.arrays())
