"""The autonomous running-to-leaping controller: the paper's Sec. IV state machine.

run -> (obstacle closer than d_j + (n_s + 3) d_s, see ``detection_distance``) -> measure: d_m over the next stance, by
eq. (19) -> regulate: n_s or n_s + 1 strides at the adjusted slow-swing angle (eqs. 15-18, the
robot's own stride map; with ``replan_min_strides`` re-measured and re-planned every
``measure_strides`` strides, beyond the paper; with ``learn_stride_map`` on a stride map
learned on the approach, with ``learn_stride_scale`` on the map scaled by the floor's factor
learned from the re-plans, :mod:`hexleap.control.stride_learning`), after any whole lead
strides -> ordinary: one ordinary stride ->
leap: the timing-based sequence from the trigger (tripod touch-down), whose commanded phases
are first step, sync flight (both tripods placed for an all-six touch-down), second step,
landing -> running again on a fresh Buehler clock.

Stride instants here are tripod touch-downs (the slow swing's start): the clock's own events,
half a stride period apart. Every transition is logged with its time
(:attr:`LeapController.transitions`). The controller only sees what the robot has: time, its
hip encoders, the IR rangefinder (through :class:`~hexleap.sensors.rangefinder.ObstacleRanger`)
and the IMU pitch. The ditch trial has two triggers: by time (the paper's: the forward IR
sensor cannot see a ditch), or by its edge (:class:`EdgeTrigger`: the downward rangefinder,
through :class:`~hexleap.sensors.rangefinder.EdgeFinder`, sees the near edge a few centimetres
before the leap's distance; the leap starts at the touch-down nearest it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from hexleap.config_tables import check_fields, setting
from hexleap.control.buehler_clock import BuehlerClock, GaitParams, PDVoltage
from hexleap.control.floor_sensing import FloorReader
from hexleap.control.leap_feedback import FeedbackSettings, ImuReading, LeapFeedback
from hexleap.control.stride_learning import (MAX_STRIDES_PER_OBSERVATION, StrideMapLearner,
                                             StrideScaleLearner)
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots, sequence_for_gait
from hexleap.planning.stride_regulator import StrideMap, plan_stride, strides_needed

TWO_PI = 2.0 * math.pi

RUN, MEASURE, REGULATE, ORDINARY = "run", "measure", "regulate", "ordinary"
ABORTED = "aborted"
"""Regulation impossible (obstacle seen too late): the robot runs on without leaping."""
FIRST_STEP, SYNC_FLIGHT, SECOND_STEP, LANDING, RUNNING = (
    "first_step", "sync_flight", "second_step", "landing", "running")
STATES = (RUN, MEASURE, REGULATE, ORDINARY, FIRST_STEP, SYNC_FLIGHT, SECOND_STEP, LANDING,
          RUNNING)


def resumed_clock(gait: GaitParams, t_resume: float, lead: str) -> BuehlerClock:
    """A clock whose ``lead`` tripod touches down (starts its slow swing) at ``t_resume``."""
    t_start = t_resume + gait.slow_duration / 2 - (gait.period / 2 if lead == "B" else 0.0)
    return BuehlerClock(gait, t_start)


def sequence_from_knots(knots: SequenceKnots, gait: GaitParams, rate: float = 500.0) -> LeapSequence:
    """The 500 Hz table for a leap led by tripod A from nominal running on ``gait``."""
    return sequence_for_gait(knots, gait.period, gait.slow_duration, gait.slow_angle_deg,
                             gait.offset_deg, rate)


@dataclass(frozen=True)
class RegulationSettings:
    """What the regulation needs (paper Sec. IV). Lengths [m], angles [deg]. Its knobs'
    defaults, docs and bounds are written here once: ``[leap]``
    (:class:`~hexleap.sim.leap_config.LeapSettings`) takes them from here
    (:func:`regulation_setting`)."""

    d_j: float
    """Front of the robot to the obstacle at the leap's trigger [m]."""
    stride_map: StrideMap
    nominal_angle_deg: float
    """The gait's slow-swing angle: the nominal stride d_s = stride_map.stride(this)."""
    stride_period: float
    """Half the Buehler period [s] (1 / f_s)."""
    p_inc: float = setting(
        0.36, "Largest lengthening of a regulated stride, a fraction of the nominal stride "
        "(paper eq. 15; 0: never lengthen, shorten over one more stride).", lo=0.0, hi=1.0,
        hi_open=True)
    p_dec: float = setting(
        0.12, "Largest shortening of a regulated stride, a fraction of the nominal stride "
        "(paper eq. 15).", lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    d_j_b: float | None = setting(
        None, "The target of leaps led by tripod B (each lead tripod's sequence starts from "
        "its own touch-down state, so from its own distance); not set: d_j for both. A "
        "plan that ends on B is re-planned to this distance, and kept so when it still ends "
        "on B (else the plan to d_j stands).", unit="m", lo=0.0, hi=2.0, lo_open=True,
        hi_open=True, old_not_given=(0.0, "d_j for both"))

    @property
    def d_s(self) -> float:
        return self.stride_map.stride(self.nominal_angle_deg)

    @property
    def n_s(self) -> int:
        return strides_needed(self.p_inc, self.p_dec)

    measure_strides: int = setting(
        2, "Strides over which the readings for d_m are taken (eq. 19 over a longer window): "
        "the beam sees the obstacle only in part of each period (the running pitch swing), "
        "about once per Buehler period, so one stride may hold no reading.", lo=1, hi=10)
    slack_strides: int = setting(
        2, "Extra strides in the detection distance (a detection, or a rejected first "
        "measurement, can come a period late).", lo=0, hi=50)
    spread_lead_strides: bool = setting(
        False, "Regulate the lead strides too (beyond the paper): the change of stride "
        "length is spread over every stride from the measurement to D, so each changes least.")
    replan_min_strides: int | None = setting(
        None, "Closed-loop regulation (beyond the paper's one-shot plan): while at least this "
        "many regulated strides are still to be set, the distance is measured again over "
        "every measure_strides window and the remaining strides' slow-swing angle re-planned "
        "to end at D (the stride count, so the lead tripod, is kept); a long plan starts far "
        "out, where the IR reading's noise is largest, and the re-plan measures nearer. Not "
        "set: the paper's one-shot plan.", lo=1, hi=50,
        old_not_given=(0, "the paper's one-shot plan"))
    replan_p_inc: float | None = setting(
        None, "With replan_min_strides: the largest lengthening a re-plan may ask of a "
        "stride, a fraction of the nominal stride (a re-plan corrects the stride map's "
        "error on this floor, which may need strides longer than the plan's); not set: "
        "p_inc.", lo=0.0, hi=1.0, hi_open=True)
    replan_p_dec: float | None = setting(
        None, "With replan_min_strides: the largest shortening a re-plan may ask of a "
        "stride, a fraction of the nominal stride; not set: p_dec (or the near plan's).",
        lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    near_regulation: bool = setting(
        True, "When the obstacle is first measured too near for p_dec's n_s strides (a start "
        "inside the detection distance), shorten over fewer strides by up to the stride "
        "map's shortest valid stride instead of giving up (beyond the paper); false: no "
        "leap then, as the paper's eq. (16).")
    learn_stride_map: bool = setting(
        False, "Learn the stride map as the robot runs (beyond the paper): the drop of the "
        "measured distance to the obstacle between touch-downs, against the slow-swing angles "
        "of the strides run, refits (k, b) by recursive least squares with stride_map as the "
        "prior (hexleap/control/stride_learning.py); the plan and every re-plan use the "
        "learned map. false: stride_map as given, throughout.")
    learn_stride_scale: bool = setting(
        False, "With replan_min_strides: learn one factor for every stride of this floor "
        "over stride_map (beyond the paper): each accepted re-plan's re-measured distance, "
        "against the one before, gives the length the strides in between ran; the factor is "
        "their running ratio to the map's prediction, the map counting as "
        "stride_map_prior_strides nominal strides at 1, and every re-plan plans with the map "
        "scaled by it (hexleap/control/stride_learning.py). false: the map as given.")
    stride_map_prior_strides: float = setting(
        4.0, "With learn_stride_map or learn_stride_scale: how many strides of evidence the "
        "given stride_map counts as (half at each end of its valid range of slow-swing "
        "angles); a measured window of n strides counts n. Smaller: the map follows the floor sooner, and its noise.",
        unit="strides", lo=0.0, hi=1000.0, lo_open=True)
    grippy_accel_std: float | None = setting(
        None, "Read the floor at the start (beyond the paper): when the IMU's vertical "
        "specific force (read at each control tick) spreads by less than this (its std) over "
        "floor_window_s, the floor holds the legs' thrust, and the leap runs the grippy "
        "sequence to grippy_d_j (hexleap/control/floor_sensing.py). Not set: the floor is "
        "not read.", unit="m/s^2", lo=0.0, lo_open=True)
    grippy_d_j: float | None = setting(
        None, "The target d_j, for both lead tripods, on a floor read grippy; not set: "
        "d_j.", unit="m", lo=0.0, hi=2.0, lo_open=True, hi_open=True)
    slippery_accel_std: float | None = setting(
        None, "Read the floor at the start for slip (beyond the paper): when the IMU's "
        "vertical specific force spreads by more than this (its std) over floor_window_s, "
        "the rims slip at every thrust and the leap regulates to slippery_d_j "
        "(hexleap/control/floor_sensing.py). Not set: no floor reads slippery.",
        unit="m/s^2", lo=0.0, lo_open=True)
    slippery_window_s: tuple[float, float] | None = setting(
        None, "With slippery_accel_std: the span of the run from rest over which the floor "
        "is read for slip, from the start (a slippery reading stands when it closes); not "
        "set: floor_window_s.", unit="s", lo=0.0, hi=10.0, length=2)
    slippery_d_j: float | None = setting(
        None, "The target d_j, for both lead tripods, on a floor read slippery; not set: "
        "d_j.", unit="m", lo=0.0, hi=2.0, lo_open=True, hi_open=True)
    floor_window_s: tuple[float, float] = setting(
        (0.35, 1.05), "With grippy_accel_std or slippery_accel_std: the span of the run "
        "from rest over which the floor is read, from the start.", unit="s", lo=0.0,
        hi=10.0, length=2)

    def __post_init__(self) -> None:
        check_fields(self, "leap")
        check_regulation_pairs(self)

    @property
    def detection_distance(self) -> float:
        """d_j + (n_s + 2 + (measure_strides - 1) + slack_strides) d_s: below this front
        distance, d_m determination starts. The paper's d_j + (n_s + 2) d_s plus the longer
        measurement and the slack; a detection in time runs the surplus as ordinary lead
        strides (eq. 17's rem())."""
        extra = (self.measure_strides - 1) + self.slack_strides
        return self.d_j + (self.n_s + 2 + extra) * self.d_s

    @property
    def speed(self) -> float:
        """Nominal running speed [m/s]: one nominal stride per stride period."""
        return self.d_s / self.stride_period


def check_regulation_pairs(settings) -> None:
    """The regulation's knobs that only make sense together (``settings``: a
    :class:`RegulationSettings` or the ``[leap]`` table that carries its knobs): one-line
    errors naming them."""
    s = settings
    if s.learn_stride_scale and not s.replan_min_strides:
        raise HexleapError("[leap] learn_stride_scale learns from the re-plans' "
                           "re-measurements: it needs replan_min_strides")
    if s.learn_stride_scale and s.learn_stride_map:
        raise HexleapError("[leap] learn_stride_map and learn_stride_scale are two "
                           "learners of one map: set one")
    if (s.grippy_accel_std is not None and s.slippery_accel_std is not None
            and not s.slippery_accel_std > s.grippy_accel_std):
        raise HexleapError(f"[leap] slippery_accel_std {s.slippery_accel_std} m/s^2 "
                           f"must be above grippy_accel_std {s.grippy_accel_std}")
    for name in ("floor_window_s", "slippery_window_s"):
        window = getattr(s, name)
        if window is not None and window[1] - window[0] < 0.05:
            raise HexleapError(f"[leap] {name} {list(window)} must span at least 0.05 s "
                               "(tens of IMU readings), the first time first")


def regulation_setting(name: str):
    """A dataclass field with :class:`RegulationSettings`' default, doc and bounds for the
    knob ``name``: the settings that carry the regulation's knobs (``[leap]``) declare them
    with this, so each default is written once."""
    f = _REGULATION_FIELDS[name]
    return field(default=f.default, metadata=f.metadata)


_REGULATION_FIELDS = {f.name: f for f in fields(RegulationSettings)}


OUTLIER_M = 0.05
"""Eq. (19)'s terms farther than this from their median are dropped [m]: a beam that passed
over the obstacle and met the floor far beyond it gives a valid-looking far reading."""
CONFIRM_M = 0.10
"""A detection needs two successive accepted readings that agree within this [m] (after the
robot's own motion between them)."""
CONFIRM_WINDOW_S = 0.4
"""... taken no more than this apart [s]."""


REPLAN_MAX_CORRECTION_M = 0.05
"""A closed-loop re-plan acts on a re-measured distance at most this far from the plan's own
prediction [m] (half a stride): farther is a stray or folded reading, not the robot's drift."""

MIN_READINGS = 3
"""d_m needs at least this many accepted readings in its window ..."""
MIN_SPAN_S = 0.06
"""... spanning at least this long [s], so that their trend can be checked."""
APPROACH_TOLERANCE = 0.5
"""The readings' slope against time must be within this fraction of -speed. A true obstacle
closes in at the running speed; a folded one (true distance below the part's minimum, read as
d_min^2 / d) recedes as the robot nears it."""


def approaching(readings: list[tuple[float, float]], speed: float) -> bool:
    """Whether the readings can be an obstacle the robot runs toward (not a folded one)."""
    if len(readings) < MIN_READINGS:
        return False
    e = np.array([r[0] for r in readings])
    d = np.array([r[1] for r in readings])
    if np.ptp(e) < MIN_SPAN_S:
        return False
    slope = np.polyfit(e, d, 1)[0]
    return abs(slope + speed) <= APPROACH_TOLERANCE * speed


def eq19_estimate(readings: list[tuple[float, float]], speed: float, period: float) -> float:
    """Eq. (19) for readings (elapsed [s] since the stride instant, front distance [m]) that
    need not be one per control cycle (the sensor updates every ~21 ms and some readings are
    rejected): d_m = mean(d_i - v (1/f_s - elapsed_i)), the distance at the next instant.
    Filter (named): terms more than :data:`OUTLIER_M` from the terms' median are left out."""
    e = np.array([r[0] for r in readings])
    d = np.array([r[1] for r in readings])
    terms = d - speed * (period - e)
    keep = np.abs(terms - np.median(terms)) <= OUTLIER_M
    return float(np.mean(terms[keep]))


@dataclass(frozen=True)
class EdgeTrigger:
    """The ditch leap triggered by its near edge (``[leap] trigger = "ditch_edge"``).

    The downward sensor's sighting (:class:`~hexleap.sensors.rangefinder.EdgeSighting`: at
    time t_e the edge lay d_e ahead of the front) is carried forward at the nominal running
    speed: at a touch-down at time t (either tripod) the edge is d = d_e - speed (t - t_e)
    ahead. Touch-downs come one nominal stride apart, so the one nearest the design distance
    ``d_j`` is the first with d <= d_j + stride / 2: the leap starts there, led by that
    tripod. No regulation: the leap starts up to half a stride from ``d_j`` (or, when the
    edge is seen later than that, at the next touch-down)."""

    d_j: float
    """Front of the robot to the edge at the leap's trigger, by design [m]."""
    speed: float
    """Nominal running speed [m/s]."""
    stride: float
    """Nominal stride: the distance between successive touch-downs [m]."""

    def __post_init__(self) -> None:
        for name in ("d_j", "speed", "stride"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise HexleapError(f"edge trigger {name} = {value!r} must be a positive number")

    def distance_at(self, sighting, t: float) -> float:
        """The edge's distance ahead of the front at time ``t`` [m], from a sighting."""
        return sighting.distance - self.speed * (t - sighting.t)

    def fires(self, sighting, t: float) -> bool:
        """Whether a touch-down at ``t`` is the one nearest ``d_j``."""
        return self.distance_at(sighting, t) <= self.d_j + self.stride / 2


class LeapController:
    """Per control tick: ``step(t, q, w, front, pitch)`` -> six voltages."""

    def __init__(self, gait: GaitParams, sequence: LeapSequence, supply: float,
                 regulation: RegulationSettings | None = None,
                 trigger_time: float | None = None,
                 sequence_b: LeapSequence | None = None, clock_start: float = 0.0,
                 edge_trigger: EdgeTrigger | None = None,
                 feedback: dict[str, FeedbackSettings] | None = None,
                 sequence_grippy: LeapSequence | None = None) -> None:
        """``sequence``: the leap led by tripod A; ``sequence_b``: the one led by B, written
        as led by A (mirrored here; default: ``sequence``). ``clock_start``: the running
        clock's ``t_start`` (:class:`BuehlerClock`; the robot's initial pose).
        ``edge_trigger``: the ditch's edge triggers the leap (:meth:`step`'s ``edge``).
        ``feedback``: per lead tripod ("A", "B"), the leap's feedback
        (:mod:`hexleap.control.leap_feedback`, fed by :meth:`step`'s ``imu``); None or mode
        "none": the open-loop sequence."""
        if regulation is None and trigger_time is None and edge_trigger is None:
            raise HexleapError("the leap needs a rangefinder regulation, a trigger time or an "
                               "edge trigger")
        self.edge_trigger = edge_trigger
        self.feedback = feedback
        self.edge_sighting = None
        """The downward sensor's sighting of the edge (edge trigger), once made."""
        self.gait = gait
        self.sequence = sequence
        self.sequence_b = sequence if sequence_b is None else sequence_b
        self.sequence_grippy = sequence_grippy
        self.reg = regulation
        self.trigger_time = trigger_time
        self.clock = BuehlerClock(gait, clock_start)
        self.pd = PDVoltage(gait.kp, gait.kd, supply)
        self.state = RUN
        self.transitions: list[dict] = []
        self._readings: list[tuple[float, float]] = []
        self._last: tuple[float, float] | None = None
        self._stride_t0 = None
        self._leap_lead: str | None = None
        self._leap_t0 = None
        self._q_seq = None
        self._reference: LeapReference | None = None
        self.trigger_clock_angles: np.ndarray | None = None
        """The running clock's hip references at the leap's trigger [rad] (the sequence is
        unwrapped to them); None before it."""
        self._touchdowns = {"A": self.clock.a.cycles, "B": self.clock.b.cycles}
        self.heading = 0.0
        """The heading from the start [rad] (+ left), integrated from the IMU's yaw rate."""
        self._t_last: float | None = None
        self.d_m = None
        self.plan = None
        # the plan's largest shortening: p_dec, or more for a near plan
        self._p_dec = regulation.p_dec if regulation is not None else 0.0
        self.front_at_trigger = None
        self.learner: StrideMapLearner | None = None
        """With ``learn_stride_map``: the stride map learned from the approach so far."""
        if regulation is not None and regulation.learn_stride_map:
            self.learner = StrideMapLearner(regulation.stride_map,
                                            regulation.stride_map_prior_strides)
        self.scale_learner: StrideScaleLearner | None = None
        """With ``learn_stride_scale``: the floor's stride factor learned from the re-plans."""
        if regulation is not None and regulation.learn_stride_scale:
            self.scale_learner = StrideScaleLearner(regulation.stride_map,
                                                    regulation.stride_map_prior_strides,
                                                    regulation.nominal_angle_deg)
        self._scale_ref: tuple[int, float] | None = None  # (stride index, distance [m])
        self.floor: FloorReader | None = None
        """With ``grippy_accel_std`` or ``slippery_accel_std``: the floor read at the start
        (:mod:`hexleap.control.floor_sensing`)."""
        if regulation is not None and (regulation.grippy_accel_std is not None
                                       or regulation.slippery_accel_std is not None):
            self.floor = FloorReader(regulation.floor_window_s, regulation.grippy_accel_std,
                                     regulation.slippery_accel_std,
                                     regulation.slippery_window_s)
        self._learn_t0: float | None = None  # the open learning window's first touch-down
        self._learn_armed = False  # a reading seen: the next touch-down opens a window
        self._learn_readings: list[tuple[float, float]] = []
        self._learn_angles: list[float] = []  # the open window's strides
        self._learn_since: list[float] = []  # strides since the last distance estimate
        self._learn_last: float | None = None  # that estimate [m]
        self.log("run", 0.0)

    @property
    def stride_map(self) -> StrideMap:
        """The stride map the regulation plans with: the learned one with
        ``learn_stride_map`` or ``learn_stride_scale``, else the configured one."""
        if self.scale_learner is not None:
            return self.scale_learner.map
        return self.learner.map if self.learner is not None else self.reg.stride_map

    @property
    def grippy(self) -> bool:
        """Whether the floor has been read, and read grippy."""
        return self.floor_reading == "grippy"

    @property
    def floor_reading(self) -> str | None:
        """``grippy``, ``slippery`` or ``nominal`` once the floor has been read, else None."""
        return None if self.floor is None else self.floor.reading

    def written_sequence(self, lead: str) -> LeapSequence:
        """The sequence a leap led by ``lead`` runs, as written (led by A): the grippy one
        on a floor read grippy, else ``sequence`` or ``sequence_b``."""
        if self.grippy and self.sequence_grippy is not None:
            return self.sequence_grippy
        return self.sequence_b if lead == "B" else self.sequence

    @property
    def needs_imu(self) -> bool:
        """Whether :meth:`step` needs the IMU's reading (the leap's feedback, the floor)."""
        return self.feedback is not None or self.floor is not None

    @property
    def leap_sequence(self) -> LeapSequence | None:
        """The sequence the leap runs (the lead tripod's, mirrored for B), from the trigger
        on; None before it."""
        return self._seq if self._leap_t0 is not None else None

    @property
    def lead_tripod(self) -> str | None:
        """The tripod whose touch-down triggered the leap (None before it)."""
        return self._leap_lead

    def log(self, state: str, t: float, **info) -> None:
        self.state = state
        self.transitions.append({"state": state, "t": round(float(t), 4), **info})

    # -- events of the clock -----------------------------------------------------------------
    def _touchdown(self, t: float) -> str | None:
        """The tripod whose slow swing started at this tick, if any."""
        for name in ("A", "B"):
            tc = self.clock.tripod(name)
            tc.advance(t)
            if tc.cycles != self._touchdowns[name]:
                self._touchdowns[name] = tc.cycles
                return name
        return None

    # -- the state machine ----------------------------------------------------------------------
    def step(self, t: float, q: np.ndarray, w: np.ndarray, front: float | None,
             fresh: bool = True, yaw_rate: float = 0.0, edge=None,
             imu: ImuReading | None = None) -> np.ndarray:
        """The six voltages at time ``t`` from the hip angles ``q`` and speeds ``w``, the
        rangefinder's front distance (``fresh``: a new reading), the IMU's yaw rate
        [rad/s] (the heading hold, :attr:`GaitParams.steer_gain`) and, with an edge
        trigger, the downward sensor's sighting of the ditch's edge (an
        :class:`~hexleap.sensors.rangefinder.EdgeSighting`, given at the tick it is made;
        None otherwise) and the IMU's reading (the leap's feedback; None: none)."""
        if self._t_last is not None:
            self.heading += yaw_rate * (t - self._t_last)
        self._t_last = t
        if self._leap_t0 is None:
            if self.floor is not None and not self.floor.done and imu is not None:
                self.floor.update(t, imu.accel[2])
            td = self._touchdown(t)
            self._update_running(t, td, front, fresh, edge)
        if self._leap_t0 is not None:
            if self._reference.resumed:  # running on after the landing: steer back
                self._steer(self._reference.clock, yaw_rate, runout=True)
            return self._leap_voltage(t, q, w, imu)
        self._steer(self.clock, yaw_rate)
        q_ref, w_ref = self.clock.reference(t)
        return self.pd(q_ref, w_ref, q, w)

    def _steer(self, clock: BuehlerClock, yaw_rate: float, runout: bool = False) -> None:
        """The heading hold: the running clock's left-right slow-swing difference from the
        heading error and the yaw rate (a robot turned left, heading > 0, steers right);
        ``runout``: running on after the landing (:attr:`GaitParams.runout_steer_gain`)."""
        g = self.gait
        gain = g.steer_gain
        if runout and g.runout_steer_gain is not None:
            gain = g.runout_steer_gain
        if gain or g.steer_rate_gain:
            limit = math.radians(g.steer_limit_deg)
            clock.set_steer(min(max(gain * self.heading + g.steer_rate_gain * yaw_rate,
                                    -limit), limit))

    def _edge_running(self, t, td, edge) -> None:
        """Running toward the ditch with an edge trigger: note the sighting, then start the
        leap at the touch-down nearest the design distance (:class:`EdgeTrigger`)."""
        trig = self.edge_trigger
        if edge is not None and self.edge_sighting is None:
            self.edge_sighting = edge
            self.log(RUN, t, edge_seen=round(float(edge.distance), 4))
        if td is not None and self.edge_sighting is not None and trig.fires(self.edge_sighting, t):
            self._start_leap(t, td, edge_predicted=round(
                trig.distance_at(self.edge_sighting, t), 4))

    def _learn(self, t: float, td: str | None, front: float | None, fresh: bool) -> None:
        """Feed the stride-map learner: windows of ``measure_strides`` strides from the first
        touch-down after the first reading; at each window's end the eq. (19) distance (at
        the learned speed of the window's strides) and, with the last such estimate, one
        observation: the drop in distance over the strides run since, at their slow-swing
        angles. A window whose readings do not close in at that speed gives no estimate (its
        strides join the next observation)."""
        if td is None:
            if front is not None and fresh:
                if self._learn_t0 is not None:
                    self._learn_readings.append((t - self._learn_t0, front))
                self._learn_armed = True
            return
        if self._learn_t0 is None:
            if self._learn_armed:
                self._learn_t0 = t
            return
        other = "B" if td == "A" else "A"  # the stride that ends now was the other tripod's
        self._learn_angles.append(math.degrees(self.clock.tripod(other).phi))
        if len(self._learn_angles) < self.reg.measure_strides:
            return
        angles, readings = self._learn_angles, self._learn_readings
        self._learn_t0, self._learn_angles, self._learn_readings = t, [], []
        self._learn_since += angles
        if len(self._learn_since) > MAX_STRIDES_PER_OBSERVATION:  # too long without one
            self._learn_since, self._learn_last = [], None
        smap = self.learner.map
        try:
            run = sum(smap.stride(a) for a in angles)
        except HexleapError:  # a slow swing outside the map's angles: start afresh
            self._learn_since, self._learn_last = [], None
            return
        period = len(angles) * self.reg.stride_period
        if not approaching(readings, run / period):
            return
        d = eq19_estimate(readings, run / period, period)
        if self._learn_last is not None and self._learn_last - d > 0.0:
            self.learner.observe(self._learn_since, self._learn_last - d)
        self._learn_last, self._learn_since = d, []

    def _learned(self) -> dict:
        """The floor read and the learned map, for a log entry (empty without either)."""
        out = {}
        if self.floor_reading is not None:
            out = {"floor": self.floor_reading}
            if self.floor.spread is not None:
                out["floor_accel_std"] = round(self.floor.spread, 3)
            if self.floor.slippery_window is not None and self.floor.slippery_spread is not None:
                out["floor_slip_accel_std"] = round(self.floor.slippery_spread, 3)
        if self.scale_learner is not None:
            sl = self.scale_learner
            return {**out, "stride_scale": round(sl.scale, 4), "learned_strides": sl.strides}
        if self.learner is None:
            return out
        le = self.learner
        return {**out, "stride_map": [round(le.slope, 8), round(le.offset, 6)],
                "learned_strides": le.strides}

    def _update_running(self, t, td, front, fresh, edge=None) -> None:
        reg, st = self.reg, self.state
        if self.learner is not None and st in (RUN, MEASURE, REGULATE, ORDINARY):
            self._learn(t, td, front, fresh)
        if st == RUN:
            if self.edge_trigger is not None:
                self._edge_running(t, td, edge)
            elif reg is None:
                if t >= self.trigger_time and td == "A":
                    self._start_leap(t, td)
            elif front is not None and fresh:
                last, self._last = self._last, (t, front)
                if (front < reg.detection_distance and last is not None
                        and t - last[0] <= CONFIRM_WINDOW_S
                        and abs(front - (last[1] - reg.speed * (t - last[0]))) <= CONFIRM_M):
                    self.log(MEASURE, t, front=round(front, 4))
                    self._stride_t0 = None
        elif st == MEASURE:
            if td is not None and self._stride_t0 is None:
                self._stride_t0, self._readings, self._measured = t, [], 0
            elif td is not None:
                self._measured += 1
                if self._measured < reg.measure_strides:
                    return
                speed = (reg.speed if self.learner is None else
                         self.stride_map.stride(reg.nominal_angle_deg) / reg.stride_period)
                if not approaching(self._readings, speed):
                    # too few readings, or they do not close in at the running speed (a
                    # folded reading grows as the robot nears): measure again
                    self.log(MEASURE, t, rejected=len(self._readings))
                    self._stride_t0, self._measured, self._readings = t, 0, []
                    return
                window = reg.measure_strides * reg.stride_period
                d_m = eq19_estimate(self._readings, speed, window)
                self.d_m = d_m
                self._plan(t, td, d_m)
            elif self._stride_t0 is not None and front is not None and fresh:
                self._readings.append((t - self._stride_t0, front))
        elif st in (REGULATE, ORDINARY):
            if td is not None:
                self._strides_left -= 1
                if self._strides_left == 1 and st == REGULATE:
                    self.log(ORDINARY, t)
                elif self._strides_left == 0:
                    self._start_leap(t, td)
                elif st == REGULATE and reg.replan_min_strides:
                    self._replan_at(t, td)
            elif (st == REGULATE and reg.replan_min_strides and front is not None and fresh
                  and self._stride_t0 is not None):
                self._readings.append((t - self._stride_t0, front))

    def _plan(self, t: float, td: str, d_m: float) -> None:
        """At a touch-down of ``td`` with the obstacle d_m ahead: queue the strides."""
        reg = self.reg
        smap = self.stride_map
        d_s = smap.stride(reg.nominal_angle_deg)
        # regulation starts with the stance that starts now (its slow swing is re-planned on
        # its first tick, so the reference stays continuous) and ends one ordinary stride
        # before the trigger
        p_dec, near = reg.p_dec, False
        floor_d_j = {"grippy": reg.grippy_d_j,
                     "slippery": reg.slippery_d_j}.get(self.floor_reading)
        floor_target = floor_d_j is not None  # the floor's own, for both lead tripods
        d_j = floor_d_j if floor_target else reg.d_j
        try:
            plan = plan_stride(d_m, d_j + d_s, d_s, reg.p_inc, p_dec, smap,
                               reg.spread_lead_strides)
        except HexleapError as exc:
            # too near for n_s strides at p_dec: fewer strides, each shortened more, down to
            # the map's shortest valid stride (the robot can run it, only less evenly)
            p_near = 1.0 - smap.valid_range[0] / d_s
            plan, reason = None, str(exc)
            if reg.near_regulation and p_near > p_dec:
                try:
                    plan = plan_stride(d_m, d_j + d_s, d_s, reg.p_inc, p_near, smap,
                                       reg.spread_lead_strides)
                    p_dec, near = p_near, True
                except HexleapError as near_exc:
                    reason = str(near_exc)
            if plan is None:  # too close to regulate: no leap, and say why
                self.log(ABORTED, t, d_m=round(d_m, 4), reason=reason)
                return
        if reg.d_j_b is not None and not floor_target and _trigger_tripod(plan, td) == "B":
            try:
                plan_b = plan_stride(d_m, reg.d_j_b + d_s, d_s, reg.p_inc, p_dec,
                                     smap, reg.spread_lead_strides)
            except HexleapError:  # B's target out of reach from here: the plan to d_j stands
                plan_b = None
            if plan_b is not None and _trigger_tripod(plan_b, td) == "B":
                plan, d_j = plan_b, reg.d_j_b
        self._p_dec = p_dec
        self.plan = plan
        angles = ([reg.nominal_angle_deg] * plan.lead_strides
                  + [plan.slow_swing_angle_deg] * len(plan.strides) + [reg.nominal_angle_deg])
        other = "B" if td == "A" else "A"
        self.clock.tripod(td).phi = math.radians(angles[0])
        self.clock.queue_slow_angles(angles[1:], other)
        self._strides_left = len(angles)  # touch-downs until the trigger
        self._angles, self._d_j_plan = angles, d_j
        self._scale_ref = (0, d_m)
        self._stride_t0, self._readings, self._measured = t, [], 0
        self.log(REGULATE, t, d_m=round(d_m, 4), lead_strides=plan.lead_strides,
                 strides=len(plan.strides), slow_swing_angle_deg=round(plan.slow_swing_angle_deg, 3),
                 d_j=d_j, lead_tripod=_trigger_tripod(plan, td),
                 **({"near": True, "p_dec": round(p_dec, 4)} if near else {}),
                 **self._learned())

    def _replan_at(self, t: float, td: str) -> None:
        """Closed-loop regulation (``replan_min_strides``): at a touch-down of ``td`` in the
        regulation, after a full measurement window, measure the distance again and re-plan
        the angle of the regulated strides not yet set. The stride that starts now, and the
        other tripod's next one if its fast swing is already planned, are set; the ordinary
        stride stays nominal. A re-measured distance that disagrees with the plan by more
        than :data:`REPLAN_MAX_CORRECTION_M` is not used (a folded or stray reading)."""
        reg = self.reg
        self._measured += 1
        if self._measured < reg.measure_strides:
            return
        readings, self._readings = self._readings, []
        self._stride_t0, self._measured = t, 0
        angles = self._angles
        k = len(angles) - self._strides_left  # index of the stride that starts now
        other = "B" if td == "A" else "A"
        committed = k + 1 + (1 if self.clock.tripod(other).planned else 0)
        free = [i for i in range(committed, len(angles) - 1)
                if i >= self.plan.lead_strides]
        if len(free) < reg.replan_min_strides:
            return
        smap = self.stride_map
        speed = smap.stride(angles[k - 1]) / reg.stride_period  # the window's strides
        if not approaching(readings, speed):
            return
        d_now = eq19_estimate(readings, speed, reg.measure_strides * reg.stride_period)
        planned = [smap.stride(a) for a in angles[k:]]
        correction = d_now - (self._d_j_plan + sum(planned))
        if abs(correction) > REPLAN_MAX_CORRECTION_M:
            self.log(REGULATE, t, replan="rejected", d_m=round(d_now, 4),
                     correction=round(correction, 4), **self._learned())
            return
        if self.scale_learner is not None:
            # the strides run since the last accepted estimate, by the given map, against
            # the distance they covered; then the re-plan plans on the scaled map
            k_ref, d_ref = self._scale_ref
            if k > k_ref and d_ref > d_now:
                self.scale_learner.observe(angles[k_ref:k], d_ref - d_now)
            self._scale_ref = (k, d_now)
            smap = self.stride_map
            correction = d_now - (self._d_j_plan + sum(smap.stride(a) for a in angles[k:]))
        stride = smap.stride(angles[free[0]]) + correction / len(free)
        lo, hi = smap.valid_range
        d_s = smap.stride(reg.nominal_angle_deg)  # reg.d_s unless the map is learned
        p_inc = reg.p_inc if reg.replan_p_inc is None else reg.replan_p_inc
        p_dec = max(self._p_dec, reg.replan_p_dec or 0.0)
        lo, hi = max(lo, d_s * (1 - p_dec)), min(hi, d_s * (1 + p_inc))
        angle = smap.angle_deg(min(max(stride, lo), hi))
        for i in free:
            angles[i] = angle
        self.clock.a.next_phi.clear()
        self.clock.b.next_phi.clear()
        if committed == k + 2:  # the other tripod's next slow swing is already planned
            self.clock.tripod(other).next_phi.append(math.radians(angles[k + 1]))
        # strides alternate tripods from ``td``'s stride k: stride ``committed`` is the other
        # tripod's when it is k + 1, ``td``'s when k + 2
        self.clock.queue_slow_angles(angles[committed:],
                                     other if committed == k + 1 else td)
        self.log(REGULATE, t, replan="applied", d_m=round(d_now, 4),
                 correction=round(correction, 4), strides=len(free),
                 slow_swing_angle_deg=round(angle, 3), **self._learned())

    def _start_leap(self, t: float, lead: str, **info) -> None:
        q_now, _ = self.clock.reference(t)
        self.trigger_clock_angles = q_now
        seq = self.written_sequence(lead)
        ref = LeapReference.start(seq, seq, lead, t, q_now, self.gait)
        fb = (self.feedback or {}).get(lead)
        if fb is not None and fb.mode != "none":
            seq = ref.sequence
            ref.feedback = LeapFeedback(fb, seq.knots, seq.resume_time, seq.rate, seq.legs)
        self._reference = ref
        self._q_seq = ref.q
        self._seq = ref.sequence
        self._phases = _phase_times(ref.sequence)
        self._leap_t0, self._leap_lead = t, lead
        if self.floor is not None:
            info = {**info, "floor": self.floor.reading or "nominal"}
        self.log(FIRST_STEP, t, lead_tripod=lead, **info)

    @property
    def leap_reference(self) -> "LeapReference | None":
        """The leap's hip references as this controller runs them (None before the
        trigger): what a model replaying the leap drives its hips with."""
        return self._reference if self._leap_t0 is not None else None

    def _leap_voltage(self, t: float, q, w, imu=None) -> np.ndarray:
        ref = self._reference
        tt = t - self._leap_t0
        fb = ref.feedback
        if fb is not None and tt < ref.sequence.resume_time:
            n = len(fb.events)
            fb.observe(tt, imu)
            for ev in fb.events[n:]:  # what it measured and did, in the log (same state)
                self.transitions.append({"state": self.state, "t": round(float(t), 4), **ev})
        if tt < ref.sequence.resume_time:
            for name, t_start in self._phases:
                if tt >= t_start and self.state != name and _later(self.state, name):
                    self.log(name, t)
        resumed = ref.resumed
        q_ref, w_ref = ref.reference(t)
        if ref.resumed and not resumed:
            self.log(RUNNING, t)
        return self.pd(q_ref, w_ref, q, w)


class LeapReference:
    """The hip references of a leap from its trigger, as the controller runs them.

    From the trigger (time ``t_trigger``, tripod ``lead``'s touch-down) the sequence as run
    (``sequence``: tripod A's, or B's mirrored) gives the references, its columns unwrapped to
    the running clock's angles at the trigger (``q``, :meth:`LeapSequence.unwrapped_to`);
    from its ``resume_time`` on, a fresh Buehler clock with ``lead`` touching down then,
    shifted by whole turns to the sequence's last row at its first use. Open loop: the
    references depend on time only (given the ticks at which they are read); with a
    ``feedback`` (:class:`~hexleap.control.leap_feedback.LeapFeedback`) the sequence is read
    at its warped time and offset by it."""

    def __init__(self, sequence: LeapSequence, q: np.ndarray, t_trigger: float,
                 gait: GaitParams, lead: str) -> None:
        self.sequence, self.q = sequence, np.asarray(q, dtype=float)
        self.t_trigger, self.lead, self.gait = float(t_trigger), lead, gait
        self.clock = resumed_clock(gait, t_trigger + sequence.resume_time, lead)
        self.shift: np.ndarray | None = None
        self.feedback: LeapFeedback | None = None

    @classmethod
    def start(cls, sequence: LeapSequence, sequence_b: LeapSequence, lead: str, t: float,
              q_now: np.ndarray, gait: GaitParams) -> "LeapReference":
        """The leap that starts at ``t`` with ``lead``'s touch-down: A runs ``sequence``,
        B ``sequence_b`` mirrored (both written as led by A), unwrapped to ``q_now``."""
        if lead not in ("A", "B"):
            raise HexleapError(f"lead tripod must be 'A' or 'B', got {lead!r}")
        seq = sequence if lead == "A" else sequence_b.mirrored()
        return cls(seq, seq.unwrapped_to(q_now), t, gait, lead)

    @property
    def resumed(self) -> bool:
        """Whether the running clock has taken over (at a read past the resume time)."""
        return self.shift is not None

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(angles [rad], speeds [rad/s]) in leg order at time ``t``; reads must not go
        backward in time once past the resume time (the clock's rule)."""
        tt = t - self.t_trigger
        if tt < self.sequence.resume_time:
            fb = self.feedback
            if fb is None:
                return self.sequence.reference(tt, self.q)
            s, rate = fb.warp(tt)
            q_ref, w_ref = self.sequence.reference(s, self.q)
            dq, dw = fb.offset(s)
            return q_ref + dq, (w_ref + dw) * rate
        q_ref, w_ref = self.clock.reference(t)
        if self.shift is None:
            self.shift = TWO_PI * np.round((self.q[-1] - q_ref) / TWO_PI)
        return q_ref + self.shift, w_ref


def plan_entry(transitions: list[dict]) -> dict | None:
    """The regulation plan's entry in a controller log (the last ``regulate`` one that is not
    a closed-loop re-plan: those carry ``replan``), or None when the regulation never ran."""
    plans = [tr for tr in transitions if tr["state"] == REGULATE and "replan" not in tr]
    return plans[-1] if plans else None


def _trigger_tripod(plan, td: str) -> str:
    """Whose touch-down triggers the leap of ``plan``, made at a touch-down of ``td``: the
    lead strides, the regulated ones and one ordinary stride, alternating tripods."""
    n = plan.lead_strides + len(plan.strides) + 1
    return td if n % 2 == 0 else ("B" if td == "A" else "A")


_ORDER = {s: i for i, s in enumerate(STATES)}


def _later(current: str, new: str) -> bool:
    return _ORDER[new] > _ORDER[current]


def _phase_times(seq: LeapSequence) -> list[tuple[str, float]]:
    """The commanded phases' start times from the sequence's knots (a sequence from
    elsewhere has only first step and running)."""
    out = [(FIRST_STEP, 0.0)]
    k = seq.knots
    if k:
        out += [(SYNC_FLIGHT, k["t_release1"]), (SECOND_STEP, k["t_touchdown2"]),
                (LANDING, k["t_release2"])]
    return out
