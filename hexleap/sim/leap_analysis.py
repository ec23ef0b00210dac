"""What a leap trial measured: the trial record (:class:`LeapTrialResult`, the ``--json`` of
``hexleap sim run``), the tick record it is made from (:class:`TickRecord`), and
:func:`analyse`, which turns one into the other.

* ``cleared``: no robot geom touched the obstacle (hurdle; ditch walls or floor) at any
  physics step of the whole trial (the scene's contact sensors, read between ticks too), the
  second step's flight passed it (every ground contact before that flight's lift-off lies
  before the obstacle's near face, every one at the landing beyond its far face: no leg on
  the ground in between, the paper's leap, not a step over), and the robot landed upright
  (body up within 30 deg of vertical at landing and within 45 deg from the landing on).
* The leap's events at physics-step resolution (0.25 ms; the trial watches every physics
  step near the obstacle): ``first_touchdown_s`` (the trigger), ``first_takeoff_s``,
  ``second_touchdown_s``, ``second_takeoff_s``, ``landing_s``; a take-off is a step's last
  physics state with a robot geom on the ground, a touch-down the first one after a flight.
* ``second_flight_s``, ``first_step_distance``, ``second_step_distance`` (the whole robot's
  COM travel, touch-down to touch-down, m: the first step from the trigger, the lead
  tripod's touch-down, to the second touch-down; the second from there to the landing),
  ``landing_pitch_deg`` (paper sign: + = head down), ``resumed_running`` (ran on >= 1 s
  after landing, upright, at >= half the nominal speed along its path),
  ``heading_change_deg`` (the robot may land turned), ``d_j`` (front of the robot to the
  obstacle at the leap's trigger), ``transitions``, ``regulation``, ``robot_takeoff`` (first
  and second step: the whole robot's COM, velocity, pitch and pitch rate at the take-off's
  physics step), ``model_takeoff`` (the same, as the sagittal model predicts this leap from
  its trigger, :mod:`hexleap.sim.leap_prediction`) with ``model_prediction`` (the model's
  clearance, rise, landing pitch), and ``design_takeoff`` (the ``[leap] model_design``
  file's, a design's leap from its own approaches).
* ``shell_touched_ground``, ``shell_ground_s``, ``shell_ground_phase``: the chassis shell on
  the ground (the second touch-down's tail strike), reported beside ``cleared``, not in it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from hexleap.control.leap_controller import FIRST_STEP, LeapController, plan_entry
from hexleap.model.flight import MIN_FLIGHT_S
from hexleap.planning.leap_sequence import LeapSequence

UPRIGHT_LANDING = math.cos(math.radians(30.0))
"""Landed upright: body up within 30 deg of world up at the landing tick."""
UPRIGHT_AFTER = math.cos(math.radians(45.0))
"""... and within 45 deg of it from the landing on (a robot tipped further is falling: it
neither runs on nor rights itself)."""
RESUME_TIME_S = 1.0
"""Resumed running: at least this long running on after the landing [s]."""
RESUME_SPEED_FRACTION = 0.5
"""... at no less than this fraction of the nominal running speed."""




@dataclass
class TickRecord:
    """The trial's state at the end of every control tick (appended as it runs): the whole
    robot's COM (``x``, ``y``, ``z``) and its velocity, pitch and pitch rate (the IMU's),
    uprightness, the front of the robot (the chassis frame plus half the body), heading; and
    what the tick's physics steps saw of the ground."""

    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    z: list = field(default_factory=list)
    vx: list = field(default_factory=list)
    vz: list = field(default_factory=list)
    pitch: list = field(default_factory=list)
    rate: list = field(default_factory=list)
    up: list = field(default_factory=list)
    front: list = field(default_factory=list)
    ground_lo: list = field(default_factory=list)   # smallest x of a ground contact, nan: none
    ground_hi: list = field(default_factory=list)
    y: list = field(default_factory=list)
    yaw: list = field(default_factory=list)
    ground_first: list = field(default_factory=list)
    """Time [s] of the tick's first physics state with a robot geom on the ground (nan: none)."""
    ground_first_x: list = field(default_factory=list)
    """The COM's x [m] then."""
    ground_last: list = field(default_factory=list)
    """Time [s] of the tick's last physics state on the ground (nan: none) ..."""
    last_contact: list = field(default_factory=list)
    """... and the robot then: (COM x, z, vx, vz, pitch, pitch rate), None without contact."""
    shell_first: list = field(default_factory=list)
    """Time [s] of the tick's first physics state with the chassis shell on the ground."""


@dataclass
class LeapTrialResult:
    cleared: bool = False
    failed: bool = False
    error: str = ""
    scene: str = ""
    start_distance: float = 0.0
    d_j: float | None = None
    first_touchdown_s: float | None = None
    """The leap's trigger [s] (the lead tripod's touch-down of the clock: the first step)."""
    first_takeoff_s: float | None = None
    """The first step's take-off [s]: its last physics state on the ground."""
    second_touchdown_s: float | None = None
    """The second touch-down P_C [s]: the first physics state on the ground after the first
    flight (often the shell's: ``shell_ground_s``)."""
    second_takeoff_s: float | None = None
    """The second step's take-off [s]: its last physics state on the ground."""
    landing_s: float | None = None
    """The landing P_E [s]: the first physics state on the ground after the second flight."""
    second_flight_s: float | None = None
    first_flight_s: float | None = None
    first_step_distance: float | None = None
    second_step_distance: float | None = None
    landing_pitch_deg: float | None = None
    resumed_running: bool = False
    resumed_speed: float | None = None
    """Speed along its path over the last second [m/s]."""
    heading_change_deg: float | None = None
    """Yaw from the trigger to the end [deg] (+ = to the left)."""
    touched_obstacle: list = field(default_factory=list)
    passed_in_flight: bool = False
    landed_upright: bool = False
    obstacle_clearance: float | None = None
    """Smallest distance [m] between the robot's colliding geoms and the obstacle's over the
    trial, at every physics step near it (negative: penetration; capped at 0.1 m)."""
    d_m: float | None = None
    lead_tripod: str | None = None
    """The tripod whose touch-down triggered the leap (its own sequence ran: ``sequence`` for
    A, ``sequence_b`` for B where the config has one)."""
    floor: str | None = None
    """How the floor read at the start (``[leap] grippy_accel_std``, ``slippery_accel_std``):
    ``grippy`` (the leap ran ``grippy_sequence``), ``slippery`` (it regulated to
    ``slippery_d_j``) or ``nominal``; None where the floor is not read."""
    transitions: list = field(default_factory=list)
    regulation: dict = field(default_factory=dict)
    """The stride regulation as run: ``strides`` (regulated, after ``lead_strides`` ordinary
    ones), ``target_d_j`` (what it regulated to: d_j, or d_j_b for a B-led plan),
    ``planned_angle_deg`` (the first plan's slow-swing angle), ``final_angle_deg``
    (after the closed-loop re-plans), ``change`` (``shortened``/``lengthened``/``nominal``
    against the gait's angle), ``replans`` applied and ``replans_rejected``; empty when the
    leap was triggered by time or the regulation never started."""
    robot_takeoff: dict = field(default_factory=dict)
    """Per step (``first``, ``second``), the robot at its take-off (``*_takeoff_s``): the whole
    robot's COM ``x``, ``z`` [m] and velocity ``vx``, ``vz`` [m/s], ``pitch_deg``,
    ``pitch_rate_deg_s`` (the IMU's); no ``first`` without a first flight."""
    model_takeoff: dict = field(default_factory=dict)
    """The sagittal model's prediction of this leap from its trigger, per step as
    ``robot_takeoff`` (``t`` on the trial clock); empty when not asked or not a hurdle leap
    (:meth:`hexleap.sim.leap_trial.LeapTrial.result`)."""
    model_prediction: dict = field(default_factory=dict)
    """... and what else it expects: ``clearance`` (signed, of its unhindered leap [m]),
    ``rise`` [m], ``landing_pitch_deg``, ``upright``, ``passed``, ``failed``."""
    design_takeoff: dict = field(default_factory=dict)
    """The ``[leap] model_design`` file's predicted take-offs (t from each step's
    touch-down): the design's leap, from its own approaches."""
    shell_touched_ground: bool = False
    """The chassis shell touched the ground (at any physics step; the ditch: its runways),
    e.g. the tail strike of a second touch-down. Not part of ``cleared``."""
    shell_ground_s: float | None = None
    """When it first did [s] ..."""
    shell_ground_phase: str = ""
    """... and in which of the controller's states."""
    duration: float = 0.0
    wall_time_s: float = 0.0
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return plain(asdict(self))


def plain(x):
    """``x`` with numpy scalars as Python ones and non-finite floats as None (JSON-ready)."""
    if isinstance(x, dict):
        return {k: plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else round(float(x), 5)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index pairs of the runs of True."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    dm = np.diff(m)
    return list(zip(np.flatnonzero(dm == 1), np.flatnonzero(dm == -1)))


def analyse(res: LeapTrialResult, rec: TickRecord, ctl: LeapController, seq: LeapSequence,
            near: float, far: float, nominal_speed: float) -> None:
    shell = np.array(rec.shell_first, dtype=float)
    if np.isfinite(shell).any():
        res.shell_touched_ground = True
        res.shell_ground_s = float(shell[np.isfinite(shell)][0])
        res.shell_ground_phase = _phase_at(ctl.transitions, res.shell_ground_s)
    if len(rec.t) < 3:
        return
    t = np.array(rec.t)
    x = np.array(rec.x)
    pitch = np.array(rec.pitch)
    up = np.array(rec.up)
    lo, hi = np.array(rec.ground_lo), np.array(rec.ground_hi)
    contact = np.isfinite(lo)
    trig = [tr for tr in ctl.transitions if tr["state"] == FIRST_STEP]
    if not trig:
        res.error = res.error or "the leap never started"
        return
    # the trigger's tick: the state the controller read when it started the leap (the log
    # rounds its times to 0.1 ms)
    i0 = min(int(np.searchsorted(t, trig[0]["t"] - 5e-5)), len(t) - 1)
    t0 = float(t[i0])
    res.d_j = near - rec.front[i0]
    res.first_touchdown_s = t0
    knots = _knot_times(seq)
    t_td2, t_res = t0 + knots["t_touchdown2"], t0 + seq.resume_time
    flights = [(a, b) for a, b in _intervals(~contact)
               if t[b - 1] - t[a] >= MIN_FLIGHT_S - 1e-9 if b < len(t)]
    second = [(a, b) for a, b in flights if t_td2 - 0.04 <= t[a] <= t_res + 0.1]
    if not second:
        res.error = res.error or "no second-step flight"
        return
    a2, b2 = max(second, key=lambda ab: t[ab[1]] - t[ab[0]])
    first = [(a, b) for a, b in flights if t0 <= t[a] and b <= a2 and (a, b) != (a2, b2)]
    # second touch-down: the first contact after the first step's flight; a stance can
    # bounce (ticks off the ground, shorter than a flight), so not the start of the contact
    # run that ends at the second lift-off. No first flight: that run's start.
    runs = [(a, b) for a, b in _intervals(contact) if b == a2]
    td2 = (max(first, key=lambda ab: t[ab[1]] - t[ab[0]])[1] if first
           else runs[0][0] if runs else a2)
    # each event at its physics step: a take-off is the last state on the ground before a
    # flight, a touch-down the first one after it
    res.second_touchdown_s = rec.ground_first[td2]
    res.second_takeoff_s = rec.ground_last[a2 - 1]
    res.landing_s = rec.ground_first[b2]
    res.second_flight_s = float(res.landing_s - res.second_takeoff_s)
    res.robot_takeoff = {"second": _state(rec, a2 - 1)}
    if first:
        a1, b1 = max(first, key=lambda ab: t[ab[1]] - t[ab[0]])
        res.first_takeoff_s = rec.ground_last[a1 - 1]
        res.first_flight_s = float(rec.ground_first[b1] - res.first_takeoff_s)
        res.robot_takeoff = {"first": _state(rec, a1 - 1), **res.robot_takeoff}
    # the first step begins at the trigger: tripod A's touch-down (a running robot may never
    # leave the ground between strides, so "the contact run before the flight" can be the
    # whole approach); the COM's travel, touch-down to touch-down
    res.first_step_distance = float(rec.ground_first_x[td2] - x[i0])
    res.second_step_distance = float(rec.ground_first_x[b2] - rec.ground_first_x[td2])
    res.landing_pitch_deg = math.degrees(pitch[b2])
    before = hi[:a2][np.isfinite(hi[:a2])]
    after = lo[b2:b2 + 25][np.isfinite(lo[b2:b2 + 25])]
    res.passed_in_flight = bool(len(before) and before.max() < near and len(after)
                                and after.min() > far)
    res.landed_upright = bool(up[b2] >= UPRIGHT_LANDING and up[b2:].min() >= UPRIGHT_AFTER)
    res.cleared = bool(not res.touched_obstacle and res.passed_in_flight and res.landed_upright
                       and not res.failed)
    yaw = np.unwrap(np.array(rec.yaw))
    res.heading_change_deg = math.degrees(yaw[-1] - yaw[i0])
    tail = t >= t[b2] + RESUME_TIME_S - 1e-9
    if tail.any() and not res.failed:
        w = t >= t[-1] - RESUME_TIME_S
        y = np.array(rec.y)
        # along its path (the robot may land turned: heading_change_deg says how much)
        speed = math.hypot(x[w][-1] - x[w][0], y[w][-1] - y[w][0]) / (t[w][-1] - t[w][0])
        res.resumed_speed = speed
        res.resumed_running = bool(up[b2:].min() >= UPRIGHT_AFTER
                                   and speed >= RESUME_SPEED_FRACTION * nominal_speed)


def _phase_at(transitions: list, t: float) -> str:
    """The controller's state at time ``t`` (its last transition at or before ``t``)."""
    state = ""
    for tr in transitions:
        if tr["t"] <= t + 1e-12:
            state = tr["state"]
    return state


def _state(rec: TickRecord, i: int) -> dict:
    """The robot at tick ``i``'s last physics state on the ground (a take-off)."""
    x, z, vx, vz, pitch, rate = rec.last_contact[i]
    return {"t": rec.ground_last[i], "x": x, "z": z, "vx": vx, "vz": vz,
            "pitch_deg": math.degrees(pitch), "pitch_rate_deg_s": math.degrees(rate)}


def _knot_times(seq: LeapSequence) -> dict:
    return seq.knots or {"t_touchdown2": 0.0}


def regulation_record(transitions: list, nominal_deg: float) -> dict:
    """:attr:`LeapTrialResult.regulation` from the controller's log."""
    plan = plan_entry(transitions)
    if plan is None:
        return {}
    applied = [tr for tr in transitions if tr.get("replan") == "applied"]
    angle = plan["slow_swing_angle_deg"]
    change = ("nominal" if abs(angle - nominal_deg) < 1e-6
              else "shortened" if angle < nominal_deg else "lengthened")
    return {"strides": plan["strides"], "lead_strides": plan["lead_strides"],
            "target_d_j": plan.get("d_j"),
            "planned_angle_deg": angle,
            "final_angle_deg": applied[-1]["slow_swing_angle_deg"] if applied else angle,
            "change": change, "replans": len(applied),
            "replans_rejected": sum(tr.get("replan") == "rejected" for tr in transitions)}
