"""One leap of the three-leg model as a hybrid system.

Phases and transitions, spelled out:

* **touch-down** (initial condition): all three legs on the ground with their springs at rest;
  :func:`touchdown_state` maps the body state (COM height, pitch, velocities) to leg angles.
* **stance**: :func:`hexleap.model.stance_dynamics.stance_rhs`; integrated with a fixed-step
  classical Runge-Kutta scheme compiled by numba.
* **lift-off** guard, one per leg: its normal force N_i reaches zero. Reset map: the leg leaves
  (exerts nothing after).
* **toe** guards: a rolling leg's contact reaches the end of its half circle (the toe); it then
  pivots on its toe tip (the contact point pinned) until it lifts off or rolls back.
  Every event time is located to round-off by re-taking the step with a shorter length (a root
  of the guard over the step length, Illinois regula falsi); the state is continuous.
* **flight** after the last lift-off: ballistic COM, constant pitch rate (eq. 14), in closed form.
* **landing**: the COM comes back down to its height at touch-down.

:func:`simulate_leap` runs it and returns a :class:`LeapResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, natural_leg_angle, rotate
from hexleap.model.stance_dynamics import (
    LEG_NAMES, N_OUT, N_STATE, OUT_GAMMA, OUT_N, ModelConstants, stance_rhs)
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

DEFAULT_STEP = 2e-4
"""RK4 step [s]; the tests show it agrees with a 1e-11-tolerance solve_ivp to < 1e-6."""
STANCE_TIME_LIMIT = 0.5
"""A leg still on the ground after this long [s] means the body never leaves the ground."""
FRICTION_RATIO_MIN_LOAD = 0.2
"""``peak_friction_ratio`` counts only while N exceeds this fraction of the body weight: N -> 0
at lift-off while f need not, so |f/N| grows without bound in a leg's last instants (where the
real leg slips, as the paper observed). When each leg first needs more than the ground's
friction is reported separately, as ``slip_s``."""

# status codes of the compiled stance integrator
OK, NO_LIFTOFF, OUT_OF_REACH, OFF_ARC = 0, 1, 2, 3
_REASONS = {
    NO_LIFTOFF: "a leg never lifted off within {limit:.2f} s: the body never leaves the ground",
    OUT_OF_REACH: "a leg could not follow the body (hip out of the leg's reach) at t = {t:.4f} s",
    OFF_ARC: "the {leg} leg's contact passed the top of its half circle at t = {t:.4f} s",
}


@dataclass(frozen=True)
class TouchdownState:
    """Body state at touch-down (the leap's initial condition), SI units, pitch in rad."""

    z: float
    pitch: float
    vx: float
    vz: float
    pitch_rate: float = 0.0
    x: float = 0.0

    def array(self) -> np.ndarray:
        return np.array([self.x, self.z, self.pitch, self.vx, self.vz, self.pitch_rate, 0.0])


@dataclass
class LeapResult:
    """Everything a leap produced. Times from touch-down (s); pitch in degrees where named."""

    ok: bool
    reason: str
    liftoff_s: dict[str, float]
    t: np.ndarray                 # stance samples
    y: np.ndarray                 # (n, 7) state samples
    legs: np.ndarray              # (n, 3, N_OUT) leg outputs (f, N, tau, phidot, delta, ...)
    touchdown: TouchdownState
    on_toe_s: dict[str, float] = field(default_factory=dict)  # when each leg reached its toe
    slip_s: dict[str, float] = field(default_factory=dict)    # when |f| first exceeded mu N
    takeoff: dict[str, float] = field(default_factory=dict)
    apex_z: float = float("nan")
    flight_time: float = float("nan")
    flight_distance: float = float("nan")
    step_distance: float = float("nan")
    landing_pitch_deg: float = float("nan")
    motor_work_j: float = float("nan")
    peak_friction_ratio: float = float("nan")

    def flight(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """Flight samples (t, y) from take-off to landing by eq. (14)."""
        if not self.ok:
            return np.zeros(0), np.zeros((0, N_STATE))
        tt = np.linspace(0.0, self.flight_time, n)
        y0 = self.y[-1]
        y = np.empty((n, N_STATE))
        y[:, 0] = y0[0] + y0[3] * tt
        y[:, 1] = y0[1] + y0[4] * tt - 0.5 * GRAVITY * tt ** 2
        y[:, 2] = y0[2] + y0[5] * tt
        y[:, 3] = y0[3]
        y[:, 4] = y0[4] - GRAVITY * tt
        y[:, 5] = y0[5]
        y[:, 6] = y0[6]
        return self.t[-1] + tt, y

    def summary(self) -> dict:
        """The JSON-able summary of ``hexleap model leap --json``."""
        return {
            "ok": self.ok, "reason": self.reason, "liftoff_s": self.liftoff_s,
            "on_toe_s": self.on_toe_s, "slip_s": self.slip_s,
            "takeoff": self.takeoff, "apex_z": self.apex_z, "flight_time": self.flight_time,
            "flight_distance": self.flight_distance, "step_distance": self.step_distance,
            "landing_pitch_deg": self.landing_pitch_deg, "motor_work_j": self.motor_work_j,
            "peak_friction_ratio": self.peak_friction_ratio,
        }


def touchdown_legs(params: RobotParams, td: TouchdownState) -> tuple[np.ndarray, np.ndarray]:
    """Leg angles (beta = gamma, springs at rest) and rolling constants at touch-down.

    Raises HexleapError naming the leg when its hip is out of reach from the ground.
    """
    geom = LegGeometry.from_params(params)
    hips_x = ModelConstants(params).hip_body_x()
    warm = np.zeros((3, 2))
    xref = np.zeros(3)
    for i, bx in enumerate(hips_x):
        px, pz = rotate(td.pitch, bx, params.body.com_below_hips)
        try:
            beta = natural_leg_angle(geom, td.z + pz)
        except HexleapError as exc:
            raise HexleapError(
                f"initial condition z0 = {td.z} m, pitch = {math.degrees(td.pitch):.2f} deg "
                f"puts the {LEG_NAMES[i]} hip out of reach: {exc}") from None
        # arc centre O = hip + rotate(beta, 0, -e); rolling constant x_ref = O_x - r*gamma
        ox = td.x + px + rotate(beta, 0.0, -geom.hip_to_centre)[0]
        warm[i] = beta, beta
        xref[i] = ox - geom.radius * beta
    return warm, xref


@njit(cache=True)
def _rk4(C, y, h, contact, toe, xref, warm, out, k1, k2, k3, k4, tmp, ynew):
    """One classical RK4 step; ``k1`` is the derivative at ``y``, already known (the previous
    step's last evaluation), so each step costs four right-hand sides, not five."""
    ok = True
    for j in range(N_STATE):
        tmp[j] = y[j] + 0.5 * h * k1[j]
    ok &= stance_rhs(C, tmp, contact, toe, xref, warm, out, k2)
    for j in range(N_STATE):
        tmp[j] = y[j] + 0.5 * h * k2[j]
    ok &= stance_rhs(C, tmp, contact, toe, xref, warm, out, k3)
    for j in range(N_STATE):
        tmp[j] = y[j] + h * k3[j]
    ok &= stance_rhs(C, tmp, contact, toe, xref, warm, out, k4)
    for j in range(N_STATE):
        ynew[j] = y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return ok


@njit(cache=True)
def _trial_step(C, y, s, contact, toe, xref, warm, wtry, out, work, ytry):
    """One RK4 step of length s from y (legs warm-started from ``warm``; ``work[0]`` holds
    the derivative at y); leaves the leg outputs and the derivative at the step's end in
    ``out`` and ``work[5]``. Returns False if a leg could not be solved."""
    wtry[:, :] = warm
    ok = _rk4(C, y, s, contact, toe, xref, wtry, out, work[0], work[1], work[2], work[3],
              work[4], ytry)
    ok &= stance_rhs(C, ytry, contact, toe, xref, wtry, out, work[5])
    return ok


@njit(cache=True)
def _guards(out, contact, toe, g):
    """Guard values, one per (leg, kind); a guard fires when it falls from > 0 to <= 0.

    kind 0: normal force (lift-off); kind 1: a rolling leg's contact reaches its toe
    (contact rim angle -gamma); kind 2: a leg on its toe starts rolling again (gamma).
    Guards that cannot fire are +1.
    """
    for i in range(3):
        g[i, 0] = out[i, OUT_N] if contact[i] != 0.0 else 1.0
        on = contact[i] != 0.0
        g[i, 1] = -out[i, OUT_GAMMA] if on and toe[i] == 0.0 else 1.0
        g[i, 2] = out[i, OUT_GAMMA] if on and toe[i] != 0.0 else 1.0


@njit(cache=True)
def integrate_stance(C, y0, xref0, warm0, h, t_max, t_rec, y_rec, leg_rec, liftoff, toe_at):
    """Integrate stance from touch-down to the last lift-off.

    Records every step in ``t_rec``, ``y_rec``, ``leg_rec`` (preallocated); ``liftoff[i]``
    receives leg i's lift-off time and ``toe_at[i]`` the time it first stood on its toe (-1:
    never). Returns (number of records, status, index of the leg concerned or -1).
    """
    contact = np.ones(3)
    toe = np.zeros(3)
    xref = xref0.copy()
    warm = warm0.copy()
    wtry = warm0.copy()
    out = np.zeros((3, N_OUT))
    work = np.zeros((6, N_STATE))
    ynew = np.zeros(N_STATE)
    ytry = np.zeros(N_STATE)
    g0 = np.zeros((3, 3))
    g1 = np.zeros((3, 3))
    gend = np.zeros((3, 3))
    y = y0.copy()
    t = 0.0
    liftoff[:] = -1.0
    toe_at[:] = -1.0
    # a leg that would pull on the ground at touch-down leaves at once
    stance_rhs(C, y, contact, toe, xref, warm, out, work[0])
    for i in range(3):
        if out[i, OUT_N] <= 0.0:
            contact[i] = 0.0
            liftoff[i] = 0.0
    stance_rhs(C, y, contact, toe, xref, warm, out, work[0])
    t_rec[0] = t
    y_rec[0, :] = y
    leg_rec[0, :, :] = out
    n = 1
    maxrec = t_rec.shape[0]
    while contact.sum() > 0.0:
        if t >= t_max or n >= maxrec:
            return n, 1, -1
        # a leg in contact that no longer presses on the ground leaves now (its normal force
        # can sit at zero within round-off right after another leg's event)
        left = False
        for i in range(3):
            if contact[i] != 0.0 and out[i, OUT_N] <= 0.0:
                contact[i] = 0.0
                liftoff[i] = t
                left = True
        if left:
            stance_rhs(C, y, contact, toe, xref, warm, out, work[0])
            continue
        _guards(out, contact, toe, g0)
        if not _trial_step(C, y, h, contact, toe, xref, warm, wtry, out, work, ynew):
            return n, 2, -1
        _guards(out, contact, toe, gend)  # guards at the end of the full step, kept apart
        s_best = h
        ev_leg = -1
        ev_kind = -1
        for i in range(3):
            for kind in range(3):
                if gend[i, kind] > 0.0 or g0[i, kind] <= 0.0:
                    continue
                # the guard fell through zero in this step: Illinois regula falsi on the
                # step length finds where
                a, fa = 0.0, g0[i, kind]
                b, fb = h, gend[i, kind]
                side = 0
                s = h
                for _ in range(80):
                    s = (a * fb - b * fa) / (fb - fa)
                    _trial_step(C, y, s, contact, toe, xref, warm, wtry, out, work, ytry)
                    _guards(out, contact, toe, g1)
                    fs = g1[i, kind]
                    if abs(fs) < 1e-12 * (1.0 + abs(g0[i, kind])) or b - a < 1e-16:
                        break
                    if fs < 0.0:
                        b, fb = s, fs
                        if side == -1:
                            fa *= 0.5
                        side = -1
                    else:
                        a, fa = s, fs
                        if side == 1:
                            fb *= 0.5
                        side = 1
                if s <= s_best:
                    s_best = s
                    ev_leg = i
                    ev_kind = kind
        if ev_leg >= 0 or s_best != h:
            _trial_step(C, y, s_best, contact, toe, xref, warm, wtry, out, work, ynew)
        y[:] = ynew
        warm[:, :] = wtry
        work[0, :] = work[5]  # the derivative at the new state starts the next step
        t += s_best
        t_rec[n] = t
        y_rec[n, :] = y
        leg_rec[n, :, :] = out  # forces just before the event at this instant
        n += 1
        if ev_leg >= 0:
            # reset maps; the state is continuous. At gamma = 0 the rolling contact point is
            # x_ref, which is then where the toe stands (and vice versa).
            if ev_kind == 0:
                contact[ev_leg] = 0.0
                liftoff[ev_leg] = t
            elif ev_kind == 1:
                toe[ev_leg] = 1.0
                if toe_at[ev_leg] < 0.0:
                    toe_at[ev_leg] = t
            else:
                toe[ev_leg] = 0.0
            stance_rhs(C, y, contact, toe, xref, warm, out, work[0])
        for i in range(3):
            if contact[i] != 0.0 and -out[i, OUT_GAMMA] > math.pi:
                return n, 3, i
    return n, 0, -1


def touchdown_state(z0: float, pitch_deg: float, vx: float, vz: float,
                    pitch_rate_deg_s: float = 0.0) -> TouchdownState:
    """A touch-down state from user units (degrees), validated."""
    for name, v in (("z0", z0), ("pitch_deg", pitch_deg), ("vx", vx), ("vz", vz),
                    ("pitch_rate_deg_s", pitch_rate_deg_s)):
        if not math.isfinite(v):
            raise HexleapError(f"{name} = {v} is not a finite number")
    if z0 <= 0:
        raise HexleapError(f"z0 = {z0} m must be above the ground (> 0)")
    if abs(pitch_deg) >= 60:
        raise HexleapError(f"pitch_deg = {pitch_deg} is not a leap posture (|pitch| < 60 deg)")
    return TouchdownState(z=z0, pitch=math.radians(pitch_deg), vx=vx, vz=vz,
                          pitch_rate=math.radians(pitch_rate_deg_s))


def simulate_leap(params: RobotParams, td: TouchdownState, *, step: int = 1,
                  voltage: float | None = None, h: float = DEFAULT_STEP,
                  t_max: float = STANCE_TIME_LIMIT) -> LeapResult:
    """Run one leap from touch-down to landing. ``step`` 1: one motor per model leg (tripod);
    2: two (all six legs thrusting, the second step of the paper's two-step leap)."""
    if step not in (1, 2):
        raise HexleapError(f"step = {step} must be 1 or 2")
    if voltage is not None and not (0.0 <= voltage <= params.motor.voltage):
        raise HexleapError(f"voltage = {voltage} V must be within 0 .. {params.motor.voltage} V "
                           "(the supply)")
    if not (0.0 < h <= 1e-3):
        raise HexleapError(f"integration step h = {h} s must be in (0, 1e-3]")
    warm, xref = touchdown_legs(params, td)
    C = ModelConstants(params, legs_per_model_leg=step, voltage=voltage).array()
    nmax = int(t_max / h) + 16
    t_rec = np.zeros(nmax)
    y_rec = np.zeros((nmax, N_STATE))
    leg_rec = np.zeros((nmax, 3, N_OUT))
    lo = np.zeros(3)
    toe_at = np.zeros(3)
    n, status, leg = integrate_stance(C, td.array(), xref, warm, h, t_max, t_rec, y_rec,
                                      leg_rec, lo, toe_at)
    res = LeapResult(ok=False, reason="", t=t_rec[:n].copy(), y=y_rec[:n].copy(),
                     legs=leg_rec[:n].copy(), touchdown=td,
                     liftoff_s={name: (float(v) if v >= 0 else float("nan"))
                                for name, v in zip(LEG_NAMES, lo)},
                     on_toe_s={name: (float(v) if v >= 0 else float("nan"))
                               for name, v in zip(LEG_NAMES, toe_at)})
    if status != OK:
        res.reason = _REASONS[status].format(limit=t_max, t=float(res.t[-1]),
                                             leg=LEG_NAMES[leg] if leg >= 0 else "")
        return res
    if np.all(lo == 0.0):
        res.reason = ("no leg pushes on the ground at touch-down (every normal force <= 0): "
                      "the body is not in stance, so this is not a leap")
        return res
    _finish_flight(params, res)
    return res


def _finish_flight(params: RobotParams, res: LeapResult) -> None:
    y = res.y[-1]
    t_to = float(res.t[-1])
    res.takeoff = {"t": t_to, "x": float(y[0]), "z": float(y[1]), "vx": float(y[3]),
                   "vz": float(y[4]), "pitch_deg": math.degrees(y[2]),
                   "pitch_rate_deg_s": math.degrees(y[5])}
    res.motor_work_j = float(y[6])
    weight = params.body.mass * GRAVITY
    n = res.legs[:, :, OUT_N]
    f = res.legs[:, :, 0]
    loaded = n > FRICTION_RATIO_MIN_LOAD * weight
    res.peak_friction_ratio = float(np.max(np.abs(f[loaded] / n[loaded]))) if loaded.any() \
        else float("nan")
    slipping = np.abs(f) > params.ground.friction * n
    for i, name in enumerate(LEG_NAMES):
        k = np.flatnonzero(slipping[:, i])
        res.slip_s[name] = float(res.t[k[0]]) if k.size else float("nan")
    vz = y[4]
    res.apex_z = float(y[1] + max(vz, 0.0) ** 2 / (2 * GRAVITY))
    drop = y[1] - res.touchdown.z
    disc = vz * vz + 2 * GRAVITY * drop
    if res.apex_z < res.touchdown.z or disc < 0:
        res.reason = (f"the COM never came back up to its touch-down height "
                      f"({res.touchdown.z:.4f} m): apex {res.apex_z:.4f} m")
        return
    tf = (vz + math.sqrt(disc)) / GRAVITY
    res.flight_time = tf
    res.flight_distance = float(y[3] * tf)
    res.step_distance = float(y[0] + y[3] * tf - res.touchdown.x)
    res.landing_pitch_deg = math.degrees(y[2] + y[5] * tf)
    res.ok = True
