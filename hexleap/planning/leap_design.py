"""Designing the two-step leap on the three-leg model, and turning it into a sequence.

The search (paper Sec. III, done by search rather than with the paper's constants):

1. **First step** from the robot's measured running touch-down state
   (``hexleap/data/robot_running_state.toml``: speed, COM height, pitch, pitch rate), one
   motor per model leg, at voltage ``V1`` (less voltage, less pitch-up: Fig. 3f).
2. **Synchronisation flight**: ballistic from the first take-off; the second touch-down is
   placed where the COM has fallen to ``z2`` (the legs of both tripods are put where the
   model's legs touch at that height and pitch). The pitch there is the take-off pitch plus
   the pitch rate times the flight time: it is not free, it is what the first step gives.
3. **Second step** with all six legs (two motors per model leg) from that state.

Over a grid of (V1, z2) the design keeps the leaps whose landing pitch is within
``landing_tolerance_deg`` of level and whose second flight carries the body's underside
highest above the obstacle, and records both steps' predicted take-off states, trajectories
and ground reaction forces (:func:`ground_reaction`).

:func:`design_knots` turns the design into :class:`~hexleap.planning.leap_sequence.SequenceKnots`
(times and hip angles from the model's touch-down and lift-off leg angles; hip angle = model
leg angle - body pitch). Nothing here imports the simulator or MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import read_toml
from hexleap.model.leap import simulate_leap
from hexleap.model.leap_result import LeapResult
from hexleap.model.touchdown import touchdown_state
from hexleap.model.two_step import SECOND_LEG_RATE
from hexleap.model.leg import LegGeometry, natural_leg_angle
from hexleap.model.stance_dynamics import LEG_NAMES, OUT_BETA, OUT_F, OUT_N
from hexleap.params import G, RobotParams
from hexleap.planning.leap_sequence import SequenceKnots
from hexleap.robot.scene_settings import HURDLE_HEIGHT_M

OBSTACLE_HEIGHT_M = HURDLE_HEIGHT_M
"""The default hurdle [m] (the paper's: :class:`hexleap.robot.scenes.SceneSettings`)."""
V1_GRID = tuple(np.arange(12.0, 24.01, 2.0))
"""First-step voltages searched [V]."""
Z2_GRID = tuple(np.round(np.arange(0.085, 0.1251, 0.005), 4))
"""Second touch-down COM heights searched [m]."""
LANDING_TOLERANCE_DEG = 5.0
"""A design must land within this of level [deg]."""
RESUME_LEAD_S = 0.0
"""The running clock takes over at the predicted landing (+ this) [s]."""


ROBOT_RUNNING_STATE_FILE = Path(__file__).resolve().parents[1] / "data" / "robot_running_state.toml"
"""The robot's measured running touch-down state shipped with the package (``hexleap sim
running-state CONFIG --write``): the planner's default initial condition."""


@dataclass(frozen=True)
class RobotRunningState:
    """The robot's running state at touch-down (measured on the MuJoCo robot)."""

    forward_speed: float
    vertical_speed: float
    touchdown_height: float
    pitch_deg: float = 0.0
    pitch_rate_deg_s: float = 0.0

    @classmethod
    def load(cls, path: str | Path) -> "RobotRunningState":
        d = read_toml(path, "running-state file")
        try:
            r = d["running"]
            return cls(float(r["forward_speed"]), float(r["vertical_speed"]),
                       float(r["touchdown_height"]), float(r.get("pitch_deg", 0.0)),
                       float(r.get("pitch_rate_deg_s", 0.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise HexleapError(f"{path}: not a running-state file ({exc})") from None


@dataclass
class StepPrediction:
    touchdown: dict
    takeoff: dict
    liftoff_s: dict
    flight_time: float
    landing_pitch_deg: float
    apex_z: float
    step_distance: float
    release_hip_deg: dict = field(default_factory=dict)
    """Per model leg: its hip angle (leg angle - body pitch) [deg] when it left the ground."""
    trajectory: dict = field(default_factory=dict)
    """t [s from this step's touch-down], x, z [m], pitch [deg]: stance then flight."""
    grf: dict = field(default_factory=dict)
    """The model's predicted ground reaction force on the robot over this step's stance
    (:func:`ground_reaction`); zero in flight."""


@dataclass
class LeapDesign:
    v1: float
    z2: float
    pitch2_deg: float
    first: StepPrediction
    second: StepPrediction
    underside_clearance: float
    """Second flight apex of the body's underside above the obstacle [m] (model)."""
    candidates: int

    def to_dict(self) -> dict:
        return asdict(self)


GRF_TIME_DIGITS = 7
"""Decimals of the GRF series' times [s]: event samples lie as little as ~2e-5 s apart."""
GRF_FORCE_DIGITS = 3
"""Decimals of the GRF series' forces [N]."""


def ground_reaction(res: LeapResult, legs_per_model_leg: int) -> dict:
    """The model's predicted ground reaction force on the whole robot at every stance sample.

    Each model leg's (f, N) is the ground's force on it, which the leg passes to the body at
    its hip (:func:`hexleap.model.leg.ground_force`; in the physical mode including the
    leg's and rotor's inertia, as the stance equations solve it). A model leg stands for
    ``legs_per_model_leg`` real legs in parallel (the second step: 2, so its force is that of
    two legs), so the three model legs' sum is the whole robot's: ``vertical`` = sum N,
    ``fore_aft`` = sum f (+ forward), in N, against ``t`` [s from this step's touch-down],
    from touch-down to the last lift-off (the take-off); ``legs`` has each model leg's share.
    ``touchdown_impulse`` is the ground's impulse at touch-down (vertical, fore_aft [N s]):
    in the physical mode the held legs meet the ground with a plastic impact
    (:mod:`hexleap.model.touchdown_impact`), a force too short for any sample. By the body's
    equations of motion the vertical series' time integral over the stance plus that impulse
    is m (vz_takeoff - vz_touchdown) + m g T (a test checks it)."""
    f = res.legs[:, :, OUT_F]
    n = res.legs[:, :, OUT_N]

    def r(a):
        return np.round(a, GRF_FORCE_DIGITS).tolist()

    return {"t": np.round(res.t, GRF_TIME_DIGITS).tolist(), "vertical": r(n.sum(axis=1)),
            "fore_aft": r(f.sum(axis=1)), "legs_per_model_leg": int(legs_per_model_leg),
            "touchdown_impulse": {"vertical": round(res.touchdown_impact["vertical_ns"], 6),
                                  "fore_aft": round(res.touchdown_impact["fore_aft_ns"], 6)},
            "legs": {name: {"vertical": r(n[:, i]), "fore_aft": r(f[:, i])}
                     for i, name in enumerate(LEG_NAMES)}}


def _prediction(res: LeapResult, step: int, n: int = 60) -> StepPrediction:
    td = res.touchdown
    tf, yf = res.flight(n)
    t = np.concatenate([res.t, tf])
    y = np.concatenate([res.y, yf])
    k = max(1, len(t) // 120)
    traj = {"t": t[::k].round(5).tolist(), "x": y[::k, 0].round(5).tolist(),
            "z": y[::k, 1].round(5).tolist(), "pitch_deg": np.degrees(y[::k, 2]).round(3).tolist()}
    release = {}
    for i, (leg, t_lo) in enumerate(res.liftoff_s.items()):
        j = int(np.searchsorted(res.t, t_lo)) if math.isfinite(t_lo) else len(res.t) - 1
        j = min(max(j - 1, 0), len(res.t) - 1)
        release[leg] = math.degrees(res.legs[j, i, OUT_BETA] - res.y[j, 2])
    return StepPrediction(
        release_hip_deg=release,
        touchdown={"z": td.z, "pitch_deg": math.degrees(td.pitch), "vx": td.vx, "vz": td.vz,
                   "pitch_rate_deg_s": math.degrees(td.pitch_rate)},
        takeoff=dict(res.takeoff), liftoff_s=dict(res.liftoff_s), flight_time=res.flight_time,
        landing_pitch_deg=res.landing_pitch_deg, apex_z=res.apex_z,
        step_distance=res.step_distance, trajectory=traj, grf=ground_reaction(res, step))


def second_touchdown(first: LeapResult, z2: float) -> tuple[float, float, float, float, float]:
    """(time after take-off, pitch [deg], vx, vz, pitch rate [deg/s]) when the first flight's
    COM has come down to ``z2``; None when it never reaches it going down."""
    to = first.takeoff
    z, vz = to["z"], to["vz"]
    disc = vz * vz + 2 * G * (z - z2)
    if disc < 0:
        return None
    tf = (vz + math.sqrt(disc)) / G
    return (tf, to["pitch_deg"] + to["pitch_rate_deg_s"] * tf, to["vx"], vz - G * tf,
            to["pitch_rate_deg_s"])


def design_leap(params: RobotParams, running: RobotRunningState,
                v1_grid=V1_GRID, z2_grid=Z2_GRID,
                landing_tolerance_deg: float = LANDING_TOLERANCE_DEG,
                obstacle_height: float = OBSTACLE_HEIGHT_M) -> LeapDesign:
    """The (V1, z2) design with the highest second-flight underside clearance over a hurdle
    ``obstacle_height`` high that lands within the tolerance of level (if none does, the one
    nearest level)."""
    underside = params.body.thickness / 2 - params.body.com_below_hips
    best, best_key, n_ok = None, None, 0
    for v1 in v1_grid:
        try:
            td1 = touchdown_state(running.touchdown_height, running.pitch_deg,
                                  running.forward_speed, running.vertical_speed,
                                  running.pitch_rate_deg_s)
            first = simulate_leap(params, td1, step=1, voltage=float(v1))
        except HexleapError:
            continue
        if not first.takeoff:
            continue
        for z2 in z2_grid:
            s = second_touchdown(first, float(z2))
            if s is None:
                continue
            _, p2, vx2, vz2, w2 = s
            try:
                # the placed legs arrive held (the chain's leg rate) and meet the ground
                # with an impact, as in hexleap.model.two_step
                second = simulate_leap(params, touchdown_state(float(z2), p2, vx2, vz2, w2,
                                                               leg_rate=SECOND_LEG_RATE),
                                       step=2)
            except HexleapError:
                continue
            if not second.ok:
                continue
            n_ok += 1
            clearance = second.apex_z - underside - obstacle_height
            level = abs(second.landing_pitch_deg) <= landing_tolerance_deg
            key = (level, clearance if level else -abs(second.landing_pitch_deg))
            if best_key is None or key > best_key:
                best_key = key
                best = (float(v1), float(z2), p2, first, second, clearance)
    if best is None:
        raise HexleapError("no first/second step combination on the grid gives a clean leap "
                           "in the model")
    v1, z2, p2, first, second, clearance = best
    # step 1: one real leg per model leg (a tripod); step 2: two (all six legs)
    return LeapDesign(v1, z2, p2, _prediction(first, 1), _prediction(second, 2), clearance,
                      n_ok)


def design_knots(params: RobotParams, design: LeapDesign) -> SequenceKnots:
    """The timing-based sequence of the design (middle-leg angles stand for each tripod).

    Times from the first touch-down (the trigger): first release at the model's first
    lift-off, second touch-down at the end of the first flight, second release at the
    model's second lift-off, the running clock back at the predicted landing."""
    geom = LegGeometry.from_params(params)
    f, s = design.first, design.second
    t_lo1 = f.takeoff["t"]
    t_td2 = t_lo1 + second_touchdown_time(f, design.z2)
    t_lo2 = t_td2 + s.takeoff["t"]
    # hip angle (body frame) = absolute leg angle - body pitch, at the middle hip
    p2 = math.radians(design.pitch2_deg)
    beta_td2 = natural_leg_angle(geom, design.z2 - params.body.com_below_hips * math.cos(p2)
                                 + params.body.com_ahead_of_mid_hip * math.sin(p2))
    td2 = math.degrees(beta_td2 - p2)
    rel1 = f.release_hip_deg["middle"]
    rel2 = s.release_hip_deg["middle"]
    return SequenceKnots(a_release1=rel1, t_release1=t_lo1, touchdown2=td2,
                         t_touchdown2=t_td2, release2=rel2, t_release2=t_lo2,
                         t_resume=t_lo2 + s.flight_time + RESUME_LEAD_S, b_start=0.0)


def second_touchdown_time(first: StepPrediction, z2: float) -> float:
    to = first.takeoff
    disc = to["vz"] ** 2 + 2 * G * (to["z"] - z2)
    return (to["vz"] + math.sqrt(max(disc, 0.0))) / G
