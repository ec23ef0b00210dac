"""The robot's shipped hurdle leap, kept in the package, and the sagittal model's prediction of
it: ``hexleap model two-step`` on the package default.

The file (:data:`ROBOT_LEAP_FILE`, written by ``hexleap sim robot-leap
experiments/hurdle.toml --write``) holds one trial of the shipped hurdle experiment: the
robot's state at its leap's trigger (as a sagittal state, with the trigger's time, lead tripod,
the running clock's hip references and the hurdle's place), the lead tripod's sequence as it ran,
the experiment's ``[gait]``, ``[model]`` and ``[scene]`` tables, and what the robot then did
(its take-offs, step lengths, landing pitch, clearance). :func:`predict_robot_leap` runs the
sagittal model (identified on other trials) from that trigger under the same control and
compares: the paper's method on one trial, with no MuJoCo in the loop.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from hexleap.config_tables import from_table
from hexleap.control.buehler_clock import GaitParams
from hexleap.errors import HexleapError
from hexleap.model.sagittal import SagittalRun, SagittalState, build_model
from hexleap.params import default_params
from hexleap.planning.leap_sequence import LeapSequence
from hexleap.planning.margin_design import (AS_BUILT, DesignApproach, predict_leap,
                                            step_flights)
from hexleap.robot.config import ModelConfig
from hexleap.robot.scene_settings import SceneSettings

ROBOT_LEAP_FILE = Path(__file__).resolve().parents[1] / "data" / "robot_leap.json"
"""The shipped hurdle trial's trigger state and outcome (the package's copy)."""
PAIRS = ("front", "middle", "hind")
STATE_ARRAYS = ("hip", "rim", "hip_rate", "rim_rate")


def state_to_dict(state: SagittalState) -> dict:
    return {k: (np.asarray(v).tolist() if k in STATE_ARRAYS else float(v))
            for k, v in asdict(state).items()}


def load_robot_leap(path: str | Path = ROBOT_LEAP_FILE) -> dict:
    """The robot leap file at ``path``; a one-line error when it is missing or not one."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise HexleapError(f"robot leap file not found: {path} (write it with `hexleap sim "
                           "trigger-state experiments/hurdle.toml --write`)") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise HexleapError(f"robot leap file {path}: {exc}") from None
    missing = [k for k in ("trigger", "sequence", "gait", "model", "scene", "robot")
               if k not in data]
    if missing:
        raise HexleapError(f"robot leap file {path} has no {', '.join(missing)}")
    return data


def _pair_liftoffs(run: SagittalRun, t_touchdown: float, t_takeoff: float) -> dict:
    """Each leg pair's lift-off in the stance from ``t_touchdown`` to the whole robot's
    take-off: its last floor contact (either side) then, from the touch-down [s]."""
    out = {}
    for pair in PAIRS:
        ends = [last for leg, iv in run.contact_intervals.items() if leg.startswith(pair)
                for first, last in iv if first <= t_takeoff + 1e-9 and last >= t_touchdown]
        out[pair] = max(ends) - t_touchdown if ends else None
    return out


def predict_robot_leap(data: dict) -> dict:
    """The sagittal model's leap from the file's trigger, beside the robot's: ``model`` and
    ``robot`` (each: ``takeoff`` per step on the trial clock, ``first_step_distance``,
    ``second_step_distance`` (COM travel, trigger to second touch-down to landing [m]),
    ``landing_pitch_deg``, ``clearance`` [m]; the model also ``liftoff_s`` per pair in each
    step, ``rise``, ``upright``, ``passed``), ``error`` (|model - robot| at each take-off) and
    ``ok``/``reason`` (a clean leap: two flights, over the hurdle, upright, clear of it)."""
    gait = from_table(GaitParams, data["gait"], "gait")
    model_config = from_table(ModelConfig, data["model"], "model")
    scene = from_table(SceneSettings, data["scene"], "scene")
    model = build_model(default_params(), model_config)
    trig = data["trigger"]
    state = SagittalState(**trig["state"])
    approach = DesignApproach(state, float(trig["t"]), str(trig["lead"]),
                              np.asarray(trig["clock_angles"], float),
                              float(trig["obstacle_x"]), scene.hurdle_height,
                              scene.hurdle_depth)
    seq = LeapSequence.from_dict(data["sequence"])
    p, run = predict_leap(model, approach, seq, gait, AS_BUILT)
    t0 = approach.t_trigger
    model_out: dict = {"takeoff": {}, "clearance": p.clearance, "rise": p.rise,
                       "landing_pitch_deg": p.landing_pitch_deg, "upright": p.upright,
                       "passed": p.passed}
    flights = step_flights(run, t0, seq.knots.get("t_touchdown2"))
    tr = run.trajectory
    x_at = lambda t: float(np.interp(t, tr.t, tr.x))  # noqa: E731 -- the COM's x then
    starts = [t0] + [f.touchdown for f in flights[:1]]
    for name, f, start in zip(("first", "second"), flights[:2], starts):
        to = f.takeoff
        model_out["takeoff"][name] = {"t": to["t"], "x": to["x"], "z": to["z"],
                                      "vx": to["vx"], "vz": to["vz"],
                                      "pitch_deg": math.degrees(to["pitch"]),
                                      "pitch_rate_deg_s": math.degrees(to["pitch_rate"])}
        model_out.setdefault("liftoff_s", {})[name] = _pair_liftoffs(run, start, to["t"])
        if f.touchdown is not None:
            model_out[f"{name}_step_distance"] = x_at(f.touchdown) - x_at(start)
    robot = data["robot"]
    error = {step: {q: abs(model_out["takeoff"][step][q] - robot["takeoff"][step][q])
                    for q in ("t", "z", "vx", "vz", "pitch_deg")}
             for step in ("first", "second")
             if step in model_out["takeoff"] and step in robot["takeoff"]}
    reason = p.failed or ("the model's leap does not pass the hurdle in its second flight"
                          if not p.passed else "the model's leap touches the hurdle"
                          if p.clearance <= 0 else "the model lands tipped over"
                          if not p.upright else "")
    return {"ok": not reason, "reason": reason, "model": model_out, "robot": robot,
            "error": error, "source": data.get("source", ""), "trial": data.get("trial", {})}


__all__ = ["ROBOT_LEAP_FILE", "load_robot_leap", "predict_robot_leap", "state_to_dict"]
