"""The two-step leap designed on the sagittal model, for margin over the robot's approaches.

The three-leg model of the paper gives the leap's shape (:mod:`hexleap.planning.leap_design`);
the sagittal model (:mod:`hexleap.model.sagittal`, the robot's own legs, contacts and control)
predicts what the robot does with a sequence, so the sequence is chosen on it:

1. **Approaches**: states the robot really reaches at its leap's trigger
   (:class:`DesignApproach`; the simulator's :func:`hexleap.sim.approaches.robot_approaches`
   runs them), both lead tripods. A leap led by B runs the sequence mirrored, as the
   controller does: each lead tripod gets its own sequence, designed on its own approaches,
   or (``one_sequence``) one for both, designed on all of them, or (``a_for_both``) one for
   both, designed on the A-led approaches. With ``from_first_release`` an approach is the
   robot's state later, after its first release under the config's first step
   (:attr:`DesignApproach.t_state`), and the search holds that step's knots.
2. **Prediction** (:func:`predict_leap`): from each approach the model runs the leap under the
   robot's own control (the sequence's references through the PD law) past the landing,
   against the obstacle made larger by what the planar model cannot see -- the robot yaws and
   rolls a few degrees by the time it crosses (:class:`DesignSettings` ``yaw_allowance_deg``,
   ``roll_allowance_deg``: the obstacle grows by the half-width times their sines, fore and
   aft and on top), and as a ghost (measured, not touched), so its clearance is the signed
   distance of the unhindered leap.
3. **Margin** (:func:`approach_loss`): the clearance short of ``clearance_target``, the second
   flight's rise short of ``rise_target``, the landing pitch beyond ``landing_pitch_deg``,
   the left and right legs of each pair apart by more than ``sync_limit_deg`` through the
   second stance (a tripod's legs that differ push the robot into yaw and roll the model does
   not follow), not upright after the landing, not past the obstacle. A candidate's loss is
   the mean over the approaches plus the worst: robust, not lucky.
4. **Search**: differential evolution over the sequence's knots (:data:`DESIGN_VECTOR`) and a
   shift of the obstacle (a change of the regulation's target ``d_j``), seeded with the
   three-leg model's design (or the config's sequence), within ``search_width`` of it.

Nothing here imports MuJoCo or the simulator.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from multiprocessing import get_context
from typing import Callable, Sequence

import numpy as np

from hexleap.config_tables import check_fields, setting
from hexleap.control.buehler_clock import GaitParams
from hexleap.control.leap_controller import LeapReference, sequence_from_knots
from hexleap.errors import HexleapError
from hexleap.model.sagittal import (Obstacle, SagittalModel, SagittalRun, SagittalState, Stop,
                                    leap_control, simulate)
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.robot.scene_settings import HURDLE_DEPTH_M, HURDLE_HEIGHT_M
from hexleap.workers import ignore_ctrl_c

LANDING_WINDOW_S = 0.6
"""The prediction runs this long past the second take-off: the flight (about 0.25 s) and a
third of a second on the ground, long enough to see a robot that lands head-up tip over."""
LEAP_TIME_LIMIT_S = 0.9
"""... and at most this long after the trigger [s]."""
FIRST_STEP_MIN_S = 0.03
"""A take-off sooner than this after the trigger is the running stride's, not the leap's."""
STEP_FLIGHT_MIN_S = 0.012
"""A step's flight lasts at least this long; a shorter one is a touch-down's bounce (a tripod
landing one side first leaves the floor for a few ms) and the stance goes on [s]."""
LANDING_PITCH_WEIGHT = 0.3
"""Loss per degree of landing pitch beyond ``landing_pitch_deg`` (a robot that lands 15 deg
head-up tips back over its hind legs)."""
SYNC_WEIGHT = 0.25
"""Loss per degree of left/right pair difference beyond ``sync_limit_deg``."""
FAILED_LOSS = 10.0
"""The loss of an approach whose leap has no second flight, or diverged."""
PITCHED_AFTER_TOUCHDOWN_S = 0.15
"""The pitch-rate allowance's flight runs on this long past its touch-down [s] (the hind
legs and the shell's tail may cross the obstacle after the front legs land)."""
RESUME_MARGIN_S = 0.01
"""The hind legs' landing swing ends at least this long before the resume [s]."""
BAD_KNOTS_LOSS = 50.0
"""The loss of a candidate whose knots are not a sequence (times out of order)."""

DESIGN_VECTOR: tuple[tuple[str, float, float, str], ...] = (
    ("a_release1", 0.0, 60.0, "deg: the lead tripod's first release"),
    ("t_release1", 0.03, 0.12, "s: ... reached then"),
    ("touchdown2", -60.0, 20.0, "deg: all six legs' second touch-down angle"),
    ("flight1", 0.04, 0.18, "s: from there to the second touch-down (t_touchdown2 - "
     "t_release1), when all six legs reach it together (the synchronisation)"),
    ("thrust2", 0.05, 0.16, "s: the second thrust's length (t_release2 - t_touchdown2)"),
    ("release2", 20.0, 130.0, "deg: the second release"),
    ("hold2", 0.0, 0.15, "s: held there before the landing swing"),
    ("release2_front", -20.0, 50.0, "deg: the front legs' release, relative"),
    ("release2_hind", -20.0, 40.0, "deg: the hind legs' release, relative"),
    ("land_swing", 0.03, 0.20, "s: the landing swing's length (t_land - t_release2 - hold2)"),
    ("land_angle", -40.0, 30.0, "deg: the six legs' landing angle"),
    ("land_stagger", 0.0, 0.08, "s: middle and hind pairs' landing lag"),
    ("b_start", 0.0, 0.6, "when the other tripod starts to recirculate, as a share of the "
     "time to the second touch-down"),
    ("land_backward", 0.0, 3.0, "leg pairs that swing back under the body (rounded)"),
    ("shift", -0.03, 0.03, "m: the obstacle shift (added to the regulation's target d_j; "
     "a third of a stride at most, so the regulation still ends on the same tripod)"),
)
"""The search's vector: name, lower and upper bound, what it is. Times are lengths where a
knot follows another (the hold, the landing swing and its lags scaled to end before the
resume), so every vector in the bounds is a sequence with ordered times."""
VECTOR_NAMES = tuple(v[0] for v in DESIGN_VECTOR)
FIRST_STEP_KNOTS = ("a_release1", "t_release1", "b_start")
"""The knots that run before the first release (``[design] from_first_release`` keeps
them)."""
LANDING_KNOTS = ("land_angle", "land_backward", "land_stagger")
"""The knots of the landing's legs (``[design] keep_landing`` keeps them)."""


@dataclass(frozen=True)
class DesignSettings:
    """How the sagittal design judges a leap (``hexleap plan leap``). SI units, degrees."""

    clearance_target: float = setting(
        0.02, "Clearance the design asks of every approach's leap over the enlarged obstacle "
        "(the robot's crossing yaw and roll allowed for).", unit="m", lo=0.0, hi=0.1)
    yaw_allowance_deg: float = setting(
        5.0, "Yaw the robot may have while it crosses (measured on its leaps: a few degrees, "
        "from the approach and the tripod's first step); the obstacle grows fore and aft "
        "by the robot's half-width times its sine.", unit="deg", lo=0.0, hi=30.0)
    roll_allowance_deg: float = setting(
        4.0, "Roll the robot may have while it crosses; the obstacle grows on top by the "
        "half-width times its sine.", unit="deg", lo=0.0, hi=30.0)
    pitch_rate_allowance_deg_s: float = setting(
        0.0, "Pitch rate by which the robot's second take-off is more head-up than the model "
        "predicts (on the design's own approaches a median 5-14 deg/s, by sequence: "
        "docs/sagittal_model.md); the clearance is the smaller of the predicted flight's and "
        "of the same flight started at the second lift-off with this much less pitch rate. "
        "0: off.", unit="deg/s", lo=0.0, hi=60.0)
    rise_target: float = setting(
        0.08, "The second flight's rise, COM apex above its take-off, that the design asks "
        "for (the paper's robot: about 0.1 m).", unit="m", lo=0.0, hi=0.3)
    landing_pitch_deg: float = setting(
        5.0, "Landing pitch beyond this costs (a level landing).", unit="deg", lo=0.0,
        hi=45.0)
    sync_limit_deg: float = setting(
        5.0, "Mean left/right difference of each pair's hip angle over the second stance "
        "beyond which the design pays (six legs alike: no yaw or roll pushed into the "
        "robot).", unit="deg", lo=0.0, hi=90.0)
    t_resume: float = setting(
        0.705, "When the running clock takes over again, from the trigger.", unit="s",
        lo=0.3, hi=1.5)
    upright_deg: float = setting(
        45.0, "Landed upright: the body's pitch stays within this from the landing on.",
        unit="deg", lo=5.0, hi=90.0)
    clearance_weight: float = setting(40.0, "Loss per metre of clearance short of the "
                                      "target.", unit="1/m", lo=0.0)
    rise_weight: float = setting(10.0, "Loss per metre of rise short of the target.",
                                 unit="1/m", lo=0.0)
    approach_starts: tuple[float, ...] = setting(
        tuple(np.round(np.linspace(2.90, 3.10, 12), 4)), "Start distances of the approaches "
        "the design is chosen on (front of the robot to the hurdle).", unit="m", lo=0.5,
        hi=20.0)
    approach_seeds: tuple[float, ...] = setting(
        tuple(float(s) for s in range(3000, 3012)), "One seed per start (the rangefinder's "
        "noise, the start's perturbation): seeds no judging set uses.", lo=0.0)
    rounds: int = setting(
        2, "Design rounds: after each, the approaches are run again to the new targets d_j "
        "(a new target changes the regulation's strides, so the trigger's state) and the "
        "search goes on from the last design.", lo=1, hi=5)
    generations: int = setting(40, "Differential-evolution generations per round.", lo=1,
                               hi=1000)
    popsize: int = setting(6, "Population per design variable (scipy's popsize).", lo=2,
                           hi=50)
    seed: int = setting(1, "The search's random seed.", lo=0)
    one_sequence: bool = setting(
        False, "One sequence for both lead tripods, designed on every approach (a B-led leap "
        "runs it mirrored, as the controller does; the robot is mirror-symmetric). False: "
        "each lead tripod its own sequence, designed on its own approaches.")
    approach_frictions: tuple[float, ...] = setting(
        (), "Floor frictions ([ground] friction) the approaches run on, in turn (approach i "
        "on entry i mod n), for a leap that holds on each; empty: the gait config's floor.",
        lo=0.1, hi=3.0)
    a_for_both: bool = setting(
        False, "One sequence for both lead tripods, designed on the A-led approaches alone "
        "(B-led leaps run it mirrored): the shipped hurdle leap's kind. Not with "
        "one_sequence.")
    from_first_release: bool = setting(
        False, "Design the second step from the robot's own state at its first release: "
        "the first step (a_release1, t_release1, b_start) stays the gait config's "
        "sequence's, each approach runs on the robot under it to the tick after the first "
        "release, and the model runs the leap from there (the model's own first "
        "stance misses the robot's sideways foot friction: docs/sagittal_model.md). Needs "
        "a_for_both.")
    search_width: float = setting(
        1.0, "Each design variable is searched within this share of its bounds' span either "
        "side of its start (clipped to the bounds): below 1 the search stays near the start, "
        "where the model was checked against the robot (a trust region); 1: the whole "
        "bounds.", lo=0.01, hi=1.0)
    keep_landing: bool = setting(
        False, "The landing (land_angle, land_backward, land_stagger) stays the gait config's "
        "sequence's: the legs' landing sets the run-out's heading (docs/leap.md), which the "
        "planar model cannot see.")

    def __post_init__(self) -> None:
        check_fields(self, "design")
        if self.one_sequence and self.a_for_both:
            raise HexleapError("[design] one_sequence and a_for_both are two ways to one "
                               "sequence: give one of them")
        if self.from_first_release and not self.a_for_both:
            raise HexleapError("[design] from_first_release runs the A-led approaches on the "
                               "robot into the gait config's sequence: it needs a_for_both = "
                               "true")
        if len(self.approach_starts) != len(self.approach_seeds) or not self.approach_seeds:
            raise HexleapError(f"[design] approach_starts ({len(self.approach_starts)}) and "
                               f"approach_seeds ({len(self.approach_seeds)}) need one seed "
                               "per start")
        if any(s != int(s) for s in self.approach_seeds):
            raise HexleapError(f"[design] approach_seeds {list(self.approach_seeds)} must be "
                               "whole numbers")

    @property
    def one_file(self) -> bool:
        """Whether the design writes one sequence for both lead tripods."""
        return self.one_sequence or self.a_for_both

    def obstacle(self, x: float, half_width: float, height: float = HURDLE_HEIGHT_M,
                 depth: float = HURDLE_DEPTH_M) -> Obstacle:
        """The enlarged ghost of a hurdle ``height`` high and ``depth`` deep (default: the
        default ``[scene]``'s) whose near face is at ``x``."""
        dx = half_width * math.sin(math.radians(self.yaw_allowance_deg))
        dz = half_width * math.sin(math.radians(self.roll_allowance_deg))
        return Obstacle(x - dx, height + dz, depth + 2 * dx, ghost=True)


AS_BUILT = DesignSettings(yaw_allowance_deg=0.0, roll_allowance_deg=0.0)
"""A prediction of one trial's leap is judged against the hurdle as built, not a design's
enlarged one."""


@dataclass(frozen=True)
class DesignApproach:
    """One approach as the design sees it: the sagittal state at the trigger and what the
    controller starts the leap from (:class:`hexleap.sim.approaches.Approach`)."""

    state: SagittalState
    t_trigger: float
    lead: str
    clock_angles: np.ndarray
    obstacle_x: float
    obstacle_height: float = HURDLE_HEIGHT_M
    """The hurdle the approach ran toward (its experiment's ``[scene]``) [m]."""
    obstacle_depth: float = HURDLE_DEPTH_M
    floor_friction: float | None = None
    """The floor's ``[ground] friction`` the approach ran on (None: the model's own); the
    model's effective frictions scale with it."""
    t_state: float | None = None
    """When ``state`` is, if not at the trigger: the robot run on into its leap (a design
    from the first release) [s]."""

    @property
    def t_start(self) -> float:
        """When the model's leap starts: at ``state``."""
        return self.t_trigger if self.t_state is None else self.t_state


@dataclass
class LeapPrediction:
    """What the sagittal model predicts of one leap (None where it did not happen)."""

    clearance: float
    """Signed clearance of the enlarged ghost obstacle [m]."""
    takeoff: list[dict] = field(default_factory=list)
    """The first and second take-off states (t from the trigger; COM x, z, vx, vz; pitch and
    pitch rate in degrees)."""
    rise: float | None = None
    landing_pitch_deg: float | None = None
    upright: bool = False
    passed: bool = False
    sync_deg: float | None = None
    failed: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


def knots_of(x: Sequence[float], t_resume: float) -> tuple[SequenceKnots, float]:
    """A design vector (:data:`DESIGN_VECTOR`) as knots and the obstacle shift [m]."""
    d = dict(zip(VECTOR_NAMES, (float(v) for v in x)))
    t_td2 = d["t_release1"] + d["flight1"]
    t_rel2 = t_td2 + d["thrust2"]
    # the hold, the landing swing and the pairs' lags share the time left before the resume
    # (scaled down together when they would run past it)
    left = t_resume - RESUME_MARGIN_S - t_rel2
    need = d["hold2"] + d["land_swing"] + 2 * d["land_stagger"]
    if need > left > 0:
        for name in ("hold2", "land_swing", "land_stagger"):
            d[name] *= left / need
    t_land = t_rel2 + d["hold2"] + d["land_swing"]
    knots = SequenceKnots(
        a_release1=d["a_release1"], t_release1=d["t_release1"], touchdown2=d["touchdown2"],
        t_touchdown2=t_td2, release2=d["release2"], t_release2=t_rel2, t_resume=t_resume,
        b_start=d["b_start"] * t_td2, land_backward=float(round(d["land_backward"])),
        hold2=d["hold2"], release2_front=d["release2_front"],
        release2_hind=d["release2_hind"], t_land=t_land, land_angle=d["land_angle"],
        land_stagger=d["land_stagger"])
    return knots, d["shift"]


def vector_of(knots: SequenceKnots, shift: float = 0.0) -> np.ndarray:
    """The design vector of ``knots`` (the inverse of :func:`knots_of`, clipped to the
    bounds; knots without a six-leg landing get the middle of its bounds)."""
    k = asdict(knots)
    land_swing = (k["t_land"] - k["t_release2"] - k["hold2"]) if k["t_land"] else 0.1
    d = dict(k, flight1=k["t_touchdown2"] - k["t_release1"],
             thrust2=k["t_release2"] - k["t_touchdown2"], land_swing=land_swing,
             b_start=k["b_start"] / k["t_touchdown2"], shift=shift)
    return np.array([min(max(d[name], lo), hi) for name, lo, hi, _ in DESIGN_VECTOR])


def on_floor(model: SagittalModel, friction: float | None) -> SagittalModel:
    """``model`` on a floor of ``[ground] friction`` ``friction`` (None: as it is)."""
    if friction is None or friction == model.params.ground.friction:
        return model
    return replace(model, params=model.params.on_floor(friction))


def leap_control_for(model: SagittalModel, approach: DesignApproach, sequence: LeapSequence,
                     gait: GaitParams):
    """The robot's control of the leap of ``sequence`` from ``approach`` (a B-led approach
    runs it mirrored), over the prediction's window."""
    t0 = approach.t_trigger
    ref = LeapReference.start(sequence, sequence, approach.lead, t0, approach.clock_angles,
                              gait)
    return leap_control(ref, gait, t0, t0 + LEAP_TIME_LIMIT_S,
                        1.0 / model.params.electronics.control_rate)


def predict_leap(model: SagittalModel, approach: DesignApproach, sequence: LeapSequence,
                 gait: GaitParams, settings: DesignSettings, shift: float = 0.0
                 ) -> tuple[LeapPrediction, SagittalRun]:
    """The leap of ``sequence`` (written as led by A; a B-led approach runs it mirrored, as
    the controller does) from ``approach``, the obstacle ``shift`` m further."""
    model = on_floor(model, approach.floor_friction)
    t0 = approach.t_trigger
    t_end = t0 + LEAP_TIME_LIMIT_S
    control_dt = 1.0 / model.params.electronics.control_rate
    half_width = model.params.body.width / 2
    control = leap_control_for(model, approach, sequence, gait)
    obstacle = settings.obstacle(approach.obstacle_x + shift, half_width,
                                 approach.obstacle_height, approach.obstacle_depth)
    run = simulate(model, approach.state, approach.t_start, control,
                   Stop(t_end, after_takeoff=LANDING_WINDOW_S, takeoffs=2,
                        min_flight=STEP_FLIGHT_MIN_S), obstacle=obstacle)
    out = LeapPrediction(clearance=float(run.clearance))
    if run.stop == "diverged":
        out.failed = "the model diverged"
        return out, run
    flights = step_flights(run, t0, sequence.knots.get("t_touchdown2"))
    if settings.pitch_rate_allowance_deg_s and len(flights) >= 2 and flights[1].touchdown:
        out.clearance = min(out.clearance, _pitched_clearance(
            model, approach, control, obstacle, flights[1], settings))
    out.takeoff = [{"t": f.takeoff["t"] - t0, "x": f.takeoff["x"], "z": f.takeoff["z"],
                    "vx": f.takeoff["vx"], "vz": f.takeoff["vz"],
                    "pitch_deg": math.degrees(f.takeoff["pitch"]),
                    "pitch_rate_deg_s": math.degrees(f.takeoff["pitch_rate"])}
                   for f in flights[:2]]
    if len(flights) < 2 or flights[1].touchdown is None:
        out.failed = "no second flight and landing"
        return out, run
    first, second = flights[0], flights[1]
    tr = run.trajectory
    airborne = (tr.t >= second.liftoff) & (tr.t <= second.touchdown)
    out.rise = float(tr.z[airborne].max() - second.takeoff["z"]) if airborne.any() else 0.0
    k = min(int(np.searchsorted(tr.t, second.touchdown)), len(tr.t) - 1)
    out.landing_pitch_deg = math.degrees(tr.pitch[k])
    out.upright = bool(np.abs(np.degrees(tr.pitch[k:])).max() < settings.upright_deg)
    out.passed = bool(tr.x[k] > approach.obstacle_x + shift + approach.obstacle_depth)
    stance2 = (tr.t >= (first.touchdown or second.liftoff) - control_dt) & (
        tr.t <= second.takeoff["t"])
    out.sync_deg = _pair_sync_deg(model, tr.hip[stance2])
    return out, run


def _pitched_clearance(model: SagittalModel, approach: DesignApproach, control, obstacle,
                       second, settings: DesignSettings) -> float:
    """The clearance of the second flight started at its first control tick airborne with
    ``pitch_rate_allowance_deg_s`` less pitch rate (the robot's take-off, more head-up than
    the model's), run on under the same control to a little past its touch-down."""
    dt = 1.0 / model.params.electronics.control_rate
    t_cut = math.ceil(second.liftoff / dt - 1e-9) * dt
    if t_cut >= second.touchdown:
        return math.inf
    t0 = approach.t_trigger
    at_cut = simulate(model, approach.state, approach.t_start, control, Stop(t_cut),
                      obstacle=obstacle).final
    state = replace(at_cut, pitch_rate=at_cut.pitch_rate
                    - math.radians(settings.pitch_rate_allowance_deg_s))
    post = simulate(model, state, t_cut, control,
                    Stop(min(second.touchdown + PITCHED_AFTER_TOUCHDOWN_S,
                             t0 + LEAP_TIME_LIMIT_S)),
                    obstacle=obstacle, stance=3)
    return float(post.clearance)


def _pair_sync_deg(model: SagittalModel, hips: np.ndarray) -> float:
    """Mean |left - right| hip angle of the leg pairs over the rows of ``hips`` [deg]."""
    if not len(hips) or model.legs_per_model_leg != 1:
        return 0.0
    legs = list(model.legs)
    diffs = []
    for pair in ("front", "middle", "hind"):
        a, b = legs.index(f"{pair}_left"), legs.index(f"{pair}_right")
        diffs.append(np.abs(np.remainder(hips[:, a] - hips[:, b] + math.pi, 2 * math.pi)
                            - math.pi).mean())
    return float(np.degrees(np.mean(diffs)))


def approach_loss(p: LeapPrediction, s: DesignSettings) -> float:
    """One approach's loss (module docstring, step 3); 0: every margin met."""
    short = s.clearance_weight * max(0.0, s.clearance_target - p.clearance)
    if p.failed:
        return FAILED_LOSS + short
    loss = short + s.rise_weight * max(0.0, s.rise_target - p.rise)
    loss += LANDING_PITCH_WEIGHT * max(0.0, abs(p.landing_pitch_deg) - s.landing_pitch_deg)
    loss += 0.0 if p.upright else 2.0
    loss += 0.0 if p.passed else 2.0
    loss += SYNC_WEIGHT * max(0.0, p.sync_deg - s.sync_limit_deg)
    return loss


def pinned_knots(x, t_resume: float, pinned: dict[str, float] | None = None
                 ) -> tuple[SequenceKnots, float]:
    """:func:`knots_of` with the knots (and ``shift``) named in ``pinned`` held at its
    values."""
    knots, shift = knots_of(x, t_resume)
    if not pinned:
        return knots, shift
    return (replace(knots, **{k: v for k, v in pinned.items() if k != "shift"}),
            pinned.get("shift", shift))


def search_bounds(x0, pinned: dict[str, float], width: float = 1.0
                  ) -> list[tuple[float, float]]:
    """The search's bounds about the start ``x0``: each variable's :data:`DESIGN_VECTOR`
    bounds narrowed to ``width`` of their span either side of its start (clipped to them);
    a pinned one's shrunk to its start (differential evolution needs lo < hi)."""
    return [(x - 1e-9, x + 1e-9) if name in pinned else
            (max(lo, x - width * (hi - lo)), min(hi, x + width * (hi - lo)))
            for x, (name, lo, hi, _) in zip(x0, DESIGN_VECTOR)]


def candidate_loss(model: SagittalModel, approaches: Sequence[DesignApproach],
                   gait: GaitParams, s: DesignSettings, x,
                   pinned: dict[str, float] | None = None) -> float:
    """A candidate vector's loss: mean plus worst over ``approaches`` (``pinned``: knots
    held, :func:`pinned_knots`)."""
    knots, shift = pinned_knots(x, s.t_resume, pinned)
    try:
        knots.check()
        seq = sequence_from_knots(knots, gait).as_saved()
    except HexleapError:
        return BAD_KNOTS_LOSS
    losses = [approach_loss(predict_leap(model, a, seq, gait, s, shift)[0], s)
              for a in approaches]
    return float(np.mean(losses) + max(losses))


@dataclass
class LeadDesign:
    """A designed sequence (of one lead tripod, or of both) and what the model predicts of
    it."""

    leads: str
    """The lead tripods it was designed on and is for: "A", "B" or "AB"."""
    knots: SequenceKnots
    shift: float
    loss: float
    start_loss: float
    evaluations: int
    predictions: list[LeapPrediction]
    prediction_leads: list[str]
    """The lead tripod of each prediction's approach."""

    def of_lead(self, lead: str) -> list[LeapPrediction]:
        """The predictions of the approaches led by ``lead``."""
        return [p for p, a in zip(self.predictions, self.prediction_leads) if a == lead]


_WORKER: tuple | None = None


def _init_worker(model, approaches, gait, settings, pinned) -> None:
    global _WORKER
    ignore_ctrl_c()  # a Ctrl-C stops the design in the parent, quietly
    _WORKER = (model, approaches, gait, settings, pinned)


def _worker_loss(x) -> float:
    assert _WORKER is not None
    model, approaches, gait, settings, pinned = _WORKER
    return candidate_loss(model, approaches, gait, settings, x, pinned)


def design_lead(model: SagittalModel, approaches: Sequence[DesignApproach], gait: GaitParams,
                settings: DesignSettings, start: SequenceKnots, workers: int = 1,
                progress: Callable[[float], None] | None = None,
                pinned: dict[str, float] | None = None) -> LeadDesign:
    """The sequence (and obstacle shift) searched on ``approaches`` (of one lead tripod or of
    both: a B-led approach runs the sequence mirrored) from ``start`` (the three-leg model's
    design). ``pinned``: knots (and ``shift``) held at these values (the search's vector
    keeps them at ``start``'s)."""
    from scipy.optimize import differential_evolution

    if not approaches:
        raise HexleapError("design_lead needs at least one approach")
    pinned = dict(pinned or {})
    x0 = vector_of(start, pinned.get("shift", 0.0))
    start_loss = candidate_loss(model, approaches, gait, settings, x0, pinned)
    bounds = search_bounds(x0, pinned, settings.search_width)
    callback = None if progress is None else (lambda xk, convergence=0.0: progress(
        float(candidate_loss(model, approaches, gait, settings, xk, pinned))) and False)
    if workers > 1:
        with get_context("spawn").Pool(workers, _init_worker,
                                       (model, list(approaches), gait, settings,
                                        pinned)) as pool:
            res = differential_evolution(_worker_loss, bounds, x0=x0,
                                         maxiter=settings.generations,
                                         popsize=settings.popsize, seed=settings.seed,
                                         workers=pool.map, updating="deferred",
                                         polish=False, tol=1e-8, callback=callback)
    else:
        res = differential_evolution(lambda x: candidate_loss(model, approaches, gait,
                                                              settings, x, pinned),
                                     bounds, x0=x0, maxiter=settings.generations,
                                     popsize=settings.popsize, seed=settings.seed,
                                     polish=False, tol=1e-8, callback=callback)
    knots, shift = pinned_knots(res.x, settings.t_resume, pinned)
    seq = sequence_from_knots(knots, gait).as_saved()
    preds = [predict_leap(model, a, seq, gait, settings, shift)[0] for a in approaches]
    leads = "".join(sorted({a.lead for a in approaches}))
    return LeadDesign(leads, knots, shift, float(res.fun), float(start_loss), int(res.nfev),
                      preds, [a.lead for a in approaches])


def design_time_per_leap(model: SagittalModel, approach: DesignApproach, gait: GaitParams,
                         settings: DesignSettings, knots: SequenceKnots,
                         repeat: int = 5) -> float:
    """Wall time of one predicted leap [s] (the median of ``repeat``; the bench's model
    side)."""
    seq = sequence_from_knots(knots, gait).as_saved()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        predict_leap(model, approach, seq, gait, settings)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def design_for_lead(design: dict, lead: str | None) -> dict:
    """The steps (and knots) of the design's leap led by ``lead``: a design of both leads
    (``hexleap plan leap --write-config``) has them per lead (``by_lead``, and each lead's
    ``knots``); a lead it has none of runs A's sequence mirrored, the same leap (the shipped
    hurdle design); a design of one leap is that leap."""
    by_lead = design.get("by_lead", {})
    if not by_lead:
        return design
    lead = lead if lead in by_lead else "A"
    return dict(design, **by_lead[lead], knots=design.get(lead, {}).get("knots", {}))


def step_flights(run: SagittalRun, t0: float, t_touchdown2: float | None = None) -> list:
    """The leap's step flights of ``run`` (trigger at ``t0``): flights of at least
    :data:`STEP_FLIGHT_MIN_S` from a take-off :data:`FIRST_STEP_MIN_S` or more after the
    trigger. Given the sequence's second touch-down (``t_touchdown2`` from the trigger), the
    second is the longest flight leaving after it: a stance's bounce is not the leap."""
    end = float(run.trajectory.t[-1]) if len(run.trajectory.t) else t0
    flights = [f for f in run.flights
               if f.takeoff is not None and f.takeoff["t"] - t0 >= FIRST_STEP_MIN_S
               and (f.touchdown is None or f.touchdown - f.liftoff >= STEP_FLIGHT_MIN_S)]
    if t_touchdown2 is None or not flights:
        return flights
    later = [f for f in flights[1:] if f.liftoff - t0 > float(t_touchdown2)]
    later.sort(key=lambda f: (f.touchdown if f.touchdown is not None else end) - f.liftoff)
    return flights[:1] + later[-1:]


def prediction_steps(run: SagittalRun, t_trigger: float,
                     t_touchdown2: float | None = None) -> dict[str, dict]:
    """A predicted leap as the lab reads a design (``[leap] model_design``): per step
    (``first`` from the trigger, ``second`` from the second touch-down) its ``takeoff`` (t
    from that step's touch-down; COM x, z, vx, vz; pitch and pitch rate in degrees), its
    ``trajectory`` (t from the step's touch-down, COM x relative to it, z, pitch_deg: the
    stance and the flight), its ``flight_time`` and ``grf`` (the ground's force on the whole
    robot over the stance: t, vertical, fore_aft [N])."""
    tr = run.trajectory
    flights = step_flights(run, t_trigger, t_touchdown2)
    out: dict[str, dict] = {}
    start = t_trigger
    for name, f in zip(("first", "second"), flights[:2]):
        end = f.touchdown if f.touchdown is not None else tr.t[-1]
        sel = (tr.t >= start - 1e-9) & (tr.t <= end + 1e-9)
        x0 = float(np.interp(start, tr.t, tr.x))
        stance = sel & (tr.t <= f.takeoff["t"] + 1e-9)
        to = f.takeoff
        out[name] = {
            "takeoff": {"t": to["t"] - start, "x": to["x"] - x0, "z": to["z"], "vx": to["vx"],
                        "vz": to["vz"], "pitch_deg": math.degrees(to["pitch"]),
                        "pitch_rate_deg_s": math.degrees(to["pitch_rate"])},
            "flight_time": float(end - to["t"]),
            "trajectory": {"t": np.round(tr.t[sel] - start, 5).tolist(),
                           "x": np.round(tr.x[sel] - x0, 5).tolist(),
                           "z": np.round(tr.z[sel], 5).tolist(),
                           "pitch_deg": np.round(np.degrees(tr.pitch[sel]), 3).tolist()},
            "grf": {"t": np.round(tr.t[stance] - start, 5).tolist(),
                    "vertical": np.round(tr.fn[stance].sum(axis=1) + tr.shell_fn[stance],
                                         3).tolist(),
                    "fore_aft": np.round(tr.ft[stance].sum(axis=1) + tr.shell_ft[stance],
                                         3).tolist()}}
        start = end
    return out
