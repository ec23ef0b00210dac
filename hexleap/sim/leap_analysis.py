"""What a leap trial measured: the trial record (:class:`LeapTrialResult`, the ``--json`` of
``hexleap sim run``), the tick record it is made from (:class:`TickRecord`), and
:func:`analyse`, which turns one into the other.

* ``cleared``: no robot geom touched the obstacle (hurdle; ditch walls or floor) at any
  physics step of the whole trial (the scene's contact sensors, read between ticks too), the
  second step's flight passed it (every ground contact before that flight's lift-off lies
  before the obstacle's near face, every one at the landing beyond its far face: no leg on
  the ground in between, the paper's leap, not a step over), and the robot landed upright
  (body up within 30 deg of vertical at landing and never beyond 60 deg after).
* ``second_flight_s``, ``first_step_distance``, ``second_step_distance`` (COM travel,
  touch-down to touch-down, m: the first step from the trigger, the lead tripod's
  touch-down, to the second touch-down; the second from there to the landing),
  ``landing_pitch_deg`` (paper sign: + = head down), ``resumed_running`` (ran on >= 1 s
  after landing, upright, at >= half the nominal speed along its path),
  ``heading_change_deg`` (the robot may land turned), ``d_j`` (front of the robot to the
  obstacle at the leap's trigger), ``transitions``, ``regulation``, ``robot_takeoff`` (first
  and second step) and ``model_takeoff`` (the design's prediction).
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
UPRIGHT_AFTER = math.cos(math.radians(60.0))
"""... and never beyond 60 deg afterwards (a roll-over is a fall)."""
RESUME_TIME_S = 1.0
"""Resumed running: at least this long running on after the landing [s]."""
RESUME_SPEED_FRACTION = 0.5
"""... at no less than this fraction of the nominal running speed."""




@dataclass
class TickRecord:
    """The trial's state at the end of every control tick (appended as it runs)."""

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


@dataclass
class LeapTrialResult:
    cleared: bool = False
    failed: bool = False
    error: str = ""
    scene: str = ""
    start_distance: float = 0.0
    d_j: float | None = None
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
    transitions: list = field(default_factory=list)
    regulation: dict = field(default_factory=dict)
    """The stride regulation as run: ``strides`` (regulated, after ``lead_strides`` ordinary
    ones), ``target_d_j`` (what it regulated to: d_j, or d_j_b for a B-led plan),
    ``planned_angle_deg`` (the first plan's slow-swing angle), ``final_angle_deg``
    (after the closed-loop re-plans), ``change`` (``shortened``/``lengthened``/``nominal``
    against the gait's angle), ``replans`` applied and ``replans_rejected``; empty when the
    leap was triggered by time or the regulation never started."""
    robot_takeoff: dict = field(default_factory=dict)
    model_takeoff: dict = field(default_factory=dict)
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
    t0 = trig[0]["t"]
    i0 = int(np.searchsorted(t, t0))
    res.d_j = near - rec.front[max(i0 - 1, 0)]
    knots = _knot_times(seq)
    t_td2, t_res = t0 + knots["t_touchdown2"], t0 + seq.resume_time
    flights = [(a, b) for a, b in _intervals(~contact)
               if t[b - 1] - t[a] >= MIN_FLIGHT_S - 1e-9 if b < len(t)]
    second = [(a, b) for a, b in flights if t_td2 - 0.04 <= t[a] <= t_res + 0.1]
    if not second:
        res.error = res.error or "no second-step flight"
        return
    a2, b2 = max(second, key=lambda ab: t[ab[1]] - t[ab[0]])
    res.second_flight_s = float(t[b2] - t[a2])
    first = [(a, b) for a, b in flights if t0 <= t[a] and b <= a2 and (a, b) != (a2, b2)]
    # second touch-down: start of the contact run that ends at the second lift-off
    runs = [(a, b) for a, b in _intervals(contact) if b == a2]
    td2 = runs[0][0] if runs else a2
    if first:
        a1, b1 = max(first, key=lambda ab: t[ab[1]] - t[ab[0]])
        res.first_flight_s = float(t[b1] - t[a1])
        lo1 = a1
    else:
        lo1 = td2
    # the first step begins at the trigger: tripod A's touch-down (a running robot may never
    # leave the ground between strides, so "the contact run before the flight" can be the
    # whole approach)
    res.first_step_distance = float(x[td2] - x[i0])
    res.second_step_distance = float(x[b2] - x[td2])
    res.landing_pitch_deg = math.degrees(pitch[b2])
    res.robot_takeoff = {
        "first": _state(rec, lo1 - 1), "second": _state(rec, a2 - 1)}
    before = hi[:a2][np.isfinite(hi[:a2])]
    after = lo[b2:b2 + 25][np.isfinite(lo[b2:b2 + 25])]
    res.passed_in_flight = bool(len(before) and before.max() < near and len(after)
                                and after.min() > far)
    res.landed_upright = bool(up[b2] >= UPRIGHT_LANDING and up[b2:].min() >= UPRIGHT_AFTER)
    res.cleared = bool(not res.touched_obstacle and res.passed_in_flight and res.landed_upright
                       and not res.failed)
    yaw = np.unwrap(np.array(rec.yaw))
    res.heading_change_deg = math.degrees(yaw[-1] - yaw[max(i0 - 1, 0)])
    tail = t >= t[b2] + RESUME_TIME_S - 1e-9
    if tail.any() and not res.failed:
        w = t >= t[-1] - RESUME_TIME_S
        y = np.array(rec.y)
        # along its path (the robot may land turned: heading_change_deg says how much)
        speed = math.hypot(x[w][-1] - x[w][0], y[w][-1] - y[w][0]) / (t[w][-1] - t[w][0])
        res.resumed_speed = speed
        res.resumed_running = bool(up[b2:].min() >= UPRIGHT_AFTER
                                   and speed >= RESUME_SPEED_FRACTION * nominal_speed)


def _state(rec: TickRecord, i: int) -> dict:
    return {"t": rec.t[i], "x": rec.x[i], "z": rec.z[i], "vx": rec.vx[i], "vz": rec.vz[i],
            "pitch_deg": math.degrees(rec.pitch[i]),
            "pitch_rate_deg_s": math.degrees(rec.rate[i])}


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
