"""One leap of the three-leg model as a hybrid system.

Phases and transitions, spelled out:

* **touch-down** (initial condition): all three legs on the ground with their springs at rest;
  :func:`touchdown_state` maps the body state (COM height, pitch, velocities) to leg angles.
  Legs arriving at a given rate (physical mode) meet the ground with the plastic impact of
  :mod:`hexleap.model.touchdown_impact` (a reset map of the velocities); legs without a rate
  turn as rolling needs (the paper's model).
* **stance**: :func:`hexleap.model.stance_dynamics.stance_rhs`; integrated with a fixed-step
  classical Runge-Kutta scheme compiled by numba.
* **lift-off** guard, one per leg: its normal force N_i reaches zero. Reset map: the leg leaves
  (exerts nothing after; in the physical mode it coasts on its inertia, motor off).
* **slip / stick** guards (physical mode): a rolling leg needs mu N (|f| reaches mu N): it
  slides, its angle becoming a state; a sliding leg's slip speed crosses zero: it rolls again
  where its contact now is (or slides the other way if rolling would need more than mu N).
* **current-limit** guards (physical mode): the free eq. (8) torque reaches the limit
  k_t N_g E_g I_max, or falls back below it.
* **toe** guards: a rolling leg's contact reaches the end of its half circle (the toe); it then
  pivots on its toe tip (the contact point pinned) until it lifts off or rolls back.
  Every event time is located to round-off by re-taking the step with a shorter length (a root
  of the guard over the step length, Illinois regula falsi); the state is continuous.
* **flight** after the last lift-off: ballistic COM, constant pitch rate (eq. 14), in closed form.
* **landing**: the COM comes back down to its height at touch-down. A leap whose body turns
  over (|pitch| >= 90 deg) or whose shell touches the ground is not a clean leap.

:func:`simulate_leap` runs it and returns a :class:`LeapResult`.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, natural_leg_angle, rotate
from hexleap.model.touchdown_impact import touchdown_impact
from hexleap.model.stance_dynamics import (
    DEFAULT_MODE, FRICTION_WORK, K_FRICTION, K_GEOM, K_HIPX, K_HIPZ, K_TORQUE_LIMIT,
    K_TORQUE_PER_AMP,
    LEG_ANGLE, LEG_NAMES, LEG_RATE, MODE_CLIP, MODE_CONTACT, MODE_JAM, MODE_SLIP, MODE_TOE,
    K_SPRING, MOTOR_WORK, OUT_ARC_MARGIN, OUT_DELTA, OUT_JAM, sliding_is_consistent,
    N_MODE, N_OUT, N_STATE, OUT_BETA, OUT_BETADOT, OUT_CONTACT_X, OUT_F, OUT_GAMMA, OUT_N,
    OUT_NRISE, OUT_SLIP, OUT_SLIP_SPEED, OUT_TAU, OUT_TAU_FREE, PITCH, PITCH_RATE, VX, VZ, X, Z,
    INNER_LOOP, ModelConstants, stance_energy, stance_rhs)
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

DEFAULT_STEP = 2e-4
"""RK4 step [s]; the tests show it agrees with a 1e-11-tolerance solve_ivp to < 1e-6."""
STANCE_TIME_LIMIT = 0.5
"""A leg still on the ground after this long [s] means the body never leaves the ground."""
FRICTION_RATIO_MIN_LOAD = 0.2
"""The filter of ``peak_friction_ratio_loaded``: |f/N| counted only while N exceeds this
fraction of the body weight. ``peak_friction_ratio`` counts the whole contact (in the paper
mode |f/N| grows without bound as N -> 0 at lift-off, where the real leg slips)."""
MAX_VX = 5.0
"""Largest touch-down speed [m/s] a leap of this robot can start from (|vx|, |vz|): RHex-class
robots run at up to about 2.7 m/s; beyond this the model is not about this robot."""

# status codes of the compiled stance integrator
OK, NO_LIFTOFF, OUT_OF_REACH, OFF_ARC, TOO_MANY_EVENTS, DIVERGED = range(6)
DIVERGED_SPEED = 50.0
"""[m/s, rad/s] A body speed or pitch rate beyond this in stance is a divergence, not a leap."""
_REASONS = {
    NO_LIFTOFF: "a leg never lifted off within {limit:.2f} s: the body never leaves the ground",
    OUT_OF_REACH: "a leg could not follow the body at t = {t:.4f} s (its hip out of reach, or "
                  "a sliding leg's massless arc at its kinematic limit)",
    OFF_ARC: "the {leg} leg's contact passed the top of its half circle at t = {t:.4f} s",
    TOO_MANY_EVENTS: "more contact events than the record holds by t = {t:.4f} s "
                     "(stick-slip chatter)",
    DIVERGED: "the stance diverged at t = {t:.4f} s (body speed or pitch rate beyond 50 m/s "
              "or rad/s: in the physical mode a sliding leg's normal force turning singular, "
              "in the paper mode eq. (8) without a current limit)",
}

TOUCHDOWN_ROUNDOFF_S = 1e-12
"""[s] A lift-off this soon after touch-down is at touch-down: a leg pressing with N = 0 to
round-off and N falling leaves either in ``settle_modes`` at t = 0 or after a located step of
~1e-17 s, depending on the sign of its round-off (the reference always says 0)."""


def stance_failure(status: int, leg: int, liftoff, t_max: float, t_end: float) -> str:
    """Why the compiled stance is not a leap ("" if it is one): the integrator's status, or
    no leg pressing at touch-down (every lift-off within :data:`TOUCHDOWN_ROUNDOFF_S` of 0)."""
    if status != OK:
        return _REASONS[status].format(limit=t_max, t=t_end,
                                       leg=LEG_NAMES[leg] if leg >= 0 else "")
    if np.all(np.asarray(liftoff) <= TOUCHDOWN_ROUNDOFF_S):
        return ("no leg pushes on the ground at touch-down (every normal force <= 0): "
                "the body is not in stance, so this is not a leap")
    return ""


# guard kinds, one guard per (leg, kind)
(GUARD_LIFTOFF, GUARD_TOE_ON, GUARD_TOE_OFF, GUARD_SLIP, GUARD_STICK, GUARD_CLIP_ON,
 GUARD_CLIP_OFF, GUARD_ARC_LIMIT) = range(8)
N_GUARD = 8
ARC_MARGIN_MIN = 1e-3
"""[m/rad] A sliding leg whose contact height changes less than this per radian of its arc
angle is at the kinematic limit of the massless arc (gamma_dot -> inf there): the contact
cannot be kept and the leg leaves (``arc_limit_s``)."""
SPRING_AT_REST = 1e-12
"""[rad] A sliding leg whose spring deflection is below this is at rest to round-off (its
N = K delta / lever is zero; at touch-down delta comes out ~1e-15 from re-solving the arc
angle): whether it stays on the ground is decided by the sign of dN/dt, not of N."""


@dataclass(frozen=True)
class TouchdownState:
    """Body state at touch-down (the leap's initial condition), SI units, pitch in rad.

    ``leg_rate`` is the legs' speed relative to the body at touch-down [rad/s] (physical mode;
    0: the controller holds them still; they meet the ground with a plastic impact); None:
    each leg arrives turning exactly as rolling needs (the paper's model, where it is
    implied)."""

    z: float
    pitch: float
    vx: float
    vz: float
    pitch_rate: float = 0.0
    x: float = 0.0
    leg_rate: float | None = None

    def array(self) -> np.ndarray:
        y = np.zeros(N_STATE)
        y[X], y[Z], y[PITCH] = self.x, self.z, self.pitch
        y[VX], y[VZ], y[PITCH_RATE] = self.vx, self.vz, self.pitch_rate
        return y


@dataclass
class LeapResult:
    """Everything a leap produced. Times from touch-down (s); pitch in degrees where named."""

    ok: bool
    reason: str
    liftoff_s: dict[str, float]
    t: np.ndarray                 # stance samples
    y: np.ndarray                 # (n, N_STATE) state samples (named: StateView)
    legs: np.ndarray              # (n, 3, N_OUT) leg outputs (OUT_* columns)
    touchdown: TouchdownState
    mode: str = DEFAULT_MODE
    on_toe_s: dict[str, float] = field(default_factory=dict)  # when each leg reached its toe
    slip_s: dict[str, float] = field(default_factory=dict)    # when each leg first slid
    slip_time_s: dict[str, float] = field(default_factory=dict)      # time spent sliding
    jam_time_s: dict[str, float] = field(default_factory=dict)   # rolling on |f| > mu N
    arc_limit_s: dict[str, float] = field(default_factory=dict)  # sliding arc at its limit
    friction_work_j: dict[str, float] = field(default_factory=dict)  # lost to sliding, >= 0
    peak_current_a: dict[str, float] = field(default_factory=dict)   # per motor
    takeoff: dict[str, float] = field(default_factory=dict)
    apex_z: float = float("nan")
    flight_time: float = float("nan")
    flight_distance: float = float("nan")
    step_distance: float = float("nan")
    landing_pitch_deg: float = float("nan")
    motor_work_j: float = float("nan")
    peak_friction_ratio: float = float("nan")
    peak_friction_ratio_loaded: float = float("nan")
    lowest_body_z: float = float("nan")   # lowest point of the body shell, stance + flight
    touchdown_impact: dict = field(default_factory=lambda: impact_summary(0.0, np.zeros(3)))
    constants: np.ndarray | None = field(default=None, repr=False, compare=False)  # C packed

    @property
    def state(self):
        """Named view on the stance samples: ``res.state.z``, ``.pitch_rate``, ..."""
        from hexleap.model.stance_dynamics import StateView
        return StateView(self.y)

    def flight(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """Flight samples (t, y) from take-off to landing by eq. (14)."""
        if not math.isfinite(self.flight_time):
            return np.zeros(0), np.zeros((0, N_STATE))
        tt = np.linspace(0.0, self.flight_time, n)
        return self.t[-1] + tt, ballistic(self.y[-1], tt)

    def summary(self) -> dict:
        """The JSON-able summary of ``hexleap model leap --json``."""
        return {
            "ok": self.ok, "reason": self.reason, "mode": self.mode,
            "liftoff_s": self.liftoff_s, "on_toe_s": self.on_toe_s, "slip_s": self.slip_s,
            "slip_time_s": self.slip_time_s, "jam_time_s": self.jam_time_s,
            "arc_limit_s": self.arc_limit_s,
            "friction_work_j": self.friction_work_j,
            "peak_current_a": self.peak_current_a,
            "takeoff": self.takeoff, "apex_z": self.apex_z, "flight_time": self.flight_time,
            "flight_distance": self.flight_distance, "step_distance": self.step_distance,
            "landing_pitch_deg": self.landing_pitch_deg, "motor_work_j": self.motor_work_j,
            "peak_friction_ratio": self.peak_friction_ratio,
            "peak_friction_ratio_loaded": self.peak_friction_ratio_loaded,
            "peak_friction_ratio_loaded_filter": f"N > {FRICTION_RATIO_MIN_LOAD:g} m g",
            "lowest_body_z": self.lowest_body_z,
            "touchdown_impact": self.touchdown_impact,
            "energy_balance": self.energy_balance(),
        }

    def energy_balance(self) -> dict:
        """How well the stance record's energy adds up (issue #7), from the records as they
        are (no trajectory is re-run). See :func:`stance_energy_balance`."""
        return stance_energy_balance(self.constants, self.t, self.y, self.legs, self.liftoff_s)


ENERGY_BALANCE_TOL_J = 0.05
"""[J] Largest |unaccounted - lift-off springs| of a leap whose energy balance is called
consistent. The RK4 error of the energy over a whole stance at the default step is below
5e-3 J on the leaps looked at (first steps of the package default and the refit over
z0 = 0.09..0.125 m, the tests' leaps; worst, 1e-3..4e-3 J, where sliding legs run into
their arc limit, gamma_dot -> inf, ``arc_limit_s``; else 1e-8 J), so 0.05 J is ten times
that; the energies it must not hide are the lift-off springs (0.1..2 J each) and
touch-down transients (hundreds of J on the refit's second step), against ~15-20 J of
mechanical energy in a leap."""


def stance_energy_balance(C, t, y, legs, liftoff_s) -> dict:
    """The energy balance of a stance record (``energy_balance`` of a leap's summary).

    E_k = :func:`stance_energy` at record k (body, legs, rotors; gravity; springs), the legs
    as recorded: a leg in contact holds its spring energy 1/2 k delta^2; a lifted leg's
    record has delta = 0 and its coasting rate, so its kinetic and rotor energy stay in
    E_k and its spring energy does not. The record at a lift-off instant holds the leg
    still in contact (its forces just before the event), so each leg's ``liftoff_spring_j``
    is the spring energy it holds in the last record at its lift-off time; the model's
    massless rim drops it there (the leg leaves with its spring deflected).

    * residual R_k = (motor work - friction work)_k - (E_k - E_0): energy put in that is not
      found in the record (> 0: lost);
    * ``unaccounted_j``: R at the end of stance with the take-off's lifted legs' springs
      dropped too, i.e. (W_motor - W_friction) - (E_takeoff - E_0), E_takeoff the energy
      the body and legs carry into flight. It equals sum(``liftoff_spring_j``) when nothing
      else is lost; ``unexplained_j`` is the difference;
    * ``largest_jump_j``, ``at_s``: the largest change of R not explained by a lift-off
      (each leg's spring energy taken off R from the record after its lift-off record)
      between two successive records (signed, > 0: lost), and the later record's time;
    * ``consistent``: |``unexplained_j``| <= ``tolerance_j`` (:data:`ENERGY_BALANCE_TOL_J`).
    Legs that never lift off have ``liftoff_spring_j`` NaN (their springs stay in E)."""
    n = len(t)
    springs = {name: float("nan") for name in LEG_NAMES}
    out: dict[str, Any] = {"unaccounted_j": float("nan"), "liftoff_spring_j": springs,
                           "unexplained_j": float("nan"), "largest_jump_j": float("nan"),
                           "at_s": float("nan"), "tolerance_j": ENERGY_BALANCE_TOL_J,
                           "consistent": False}
    if C is None or n == 0:
        return out
    e = np.array([stance_energy(C, y[k], legs[k]) for k in range(n)])
    work = y[:, MOTOR_WORK] - y[:, FRICTION_WORK:FRICTION_WORK + 3].sum(axis=1)
    resid = work - (e - e[0])
    explained = np.zeros(n)   # lift-off spring energy dropped by record k
    at_end = 0.0              # springs of the legs leaving at the last record (take-off)
    for i, name in enumerate(LEG_NAMES):
        lo = liftoff_s.get(name, float("nan"))
        if not math.isfinite(lo):
            continue
        # the lift-off record: the last at or before the lift-off time (an adaptive
        # integrator's record may repeat the event instant), not a zero-length step's
        # record that already has the leg lifted (delta = 0)
        k = int(np.searchsorted(t, lo, side="right")) - 1
        if k < 0:
            continue
        while k > 0 and t[k - 1] == t[k] and legs[k, i, OUT_DELTA] == 0.0:
            k -= 1
        springs[name] = float(0.5 * C[K_SPRING] * legs[k, i, OUT_DELTA] ** 2)
        explained[k + 1:] += springs[name]
        if k == n - 1:
            at_end += springs[name]
    unaccounted = float(resid[-1] + at_end)
    total = sum(v for v in springs.values() if math.isfinite(v))
    out["unaccounted_j"] = unaccounted
    out["unexplained_j"] = unaccounted - total
    if n > 1:
        jumps = np.diff(resid - explained)
        j = int(np.argmax(np.abs(jumps)))
        out["largest_jump_j"] = float(jumps[j])
        out["at_s"] = float(t[j + 1])
    else:
        out["largest_jump_j"] = 0.0
        out["at_s"] = float(t[0])
    out["consistent"] = bool(abs(out["unexplained_j"]) <= ENERGY_BALANCE_TOL_J)
    return out


def ballistic(y0: np.ndarray, tt: np.ndarray) -> np.ndarray:
    """States a time ``tt`` after ``y0`` in flight (eq. 14: ballistic COM, constant pitch
    rate)."""
    y = np.repeat(np.asarray(y0)[None, :], len(tt), axis=0)
    y[:, X] = y0[X] + y0[VX] * tt
    y[:, Z] = y0[Z] + y0[VZ] * tt - 0.5 * GRAVITY * tt ** 2
    y[:, PITCH] = y0[PITCH] + y0[PITCH_RATE] * tt
    y[:, VZ] = y0[VZ] - GRAVITY * tt
    y[:, LEG_ANGLE:LEG_ANGLE + 3] = y0[LEG_ANGLE:LEG_ANGLE + 3] + np.outer(
        tt, y0[LEG_RATE:LEG_RATE + 3])
    return y


def body_lowest_z(params: RobotParams, y: np.ndarray) -> np.ndarray:
    """Lowest point of the body shell (a box centred on the COM) for states y (n, N_STATE)."""
    hl, ht = params.body.length / 2, params.body.thickness / 2
    th = y[:, PITCH]
    c, s = np.cos(th), np.sin(th)
    # corners (+-hl, -ht) and (+-hl, +ht) rotated: z = -s*bx + c*bz
    zs = [y[:, Z] - s * bx + c * bz for bx in (-hl, hl) for bz in (-ht, ht)]
    return np.min(zs, axis=0)


@njit(cache=True)
def touchdown_legs_kernel(C, e, z, pitch, x, warm, xref):
    """:func:`touchdown_legs` compiled: fills ``warm`` and ``xref`` from the packed constants
    and the arc centre's depth below the hip ``e``; returns the index of the first leg whose
    hip is out of reach (``natural_leg_angle``'s range), or -1."""
    r = C[K_GEOM]
    for i in range(3):
        px, pz = rotate(pitch, C[K_HIPX + i], C[K_HIPZ])
        h = z + pz
        if not (r - e < h <= r + e + 1e-12):
            return i
        beta = -math.acos(min(1.0, (h - r) / e))
        # arc centre O = hip + rotate(beta, 0, -e); rolling constant x_ref = O_x - r*gamma
        ox = x + px + rotate(beta, 0.0, -e)[0]
        warm[i, 0] = beta
        warm[i, 1] = beta
        xref[i] = ox - r * beta
    return -1


def touchdown_legs(params: RobotParams, td: TouchdownState) -> tuple[np.ndarray, np.ndarray]:
    """Leg angles (beta = gamma, springs at rest) and rolling constants at touch-down.

    Raises HexleapError naming the leg when its hip is out of reach from the ground.
    """
    warm = np.zeros((3, 2))
    xref = np.zeros(3)
    bad = touchdown_legs_kernel(ModelConstants(params).array(), params.hip_to_centre, td.z,
                                td.pitch, td.x, warm, xref)
    if bad >= 0:
        raise HexleapError(touchdown_reach_error(params, td, bad))
    return warm, xref


def touchdown_reach_error(params: RobotParams, td: TouchdownState, leg: int) -> str:
    """The message of a touch-down that puts hip ``leg`` out of its leg's reach."""
    geom = LegGeometry.from_params(params)
    bx = ModelConstants(params).hip_body_x()[leg]
    pz = rotate(td.pitch, bx, params.body.com_below_hips)[1]
    try:
        natural_leg_angle(geom, td.z + pz)
        why = "out of the leg's reach"
    except HexleapError as exc:
        why = str(exc)
    return (f"initial condition z0 = {td.z} m, pitch = {math.degrees(td.pitch):.2f} deg "
            f"puts the {LEG_NAMES[leg]} hip out of reach: {why}")


@njit(cache=True)
def touchdown_modes_kernel(C, y, leg_rate, xref, warm, mode, impulse):
    """:func:`touchdown_modes` compiled; ``leg_rate`` NaN: None. Fills ``impulse`` (each
    leg's touch-down impulse along its strut [N s]) and returns the energy the impact took
    out [J] (0 without one; -1: no consistent impact)."""
    for i in range(3):
        impulse[i] = 0.0
        for k in range(N_MODE):
            mode[i, k] = 0.0
        mode[i, MODE_CONTACT] = 1.0
    out = np.zeros((3, N_OUT))
    dy = np.zeros(N_STATE)
    stance_rhs(C, y, mode, xref, warm.copy(), out, dy)  # the rolling legs' rates
    for i in range(3):
        y[LEG_ANGLE + i] = out[i, OUT_BETA]
        y[LEG_RATE + i] = out[i, OUT_BETADOT]
    if math.isnan(leg_rate) or not math.isfinite(C[K_FRICTION]):
        return 0.0
    for i in range(3):
        y[LEG_RATE + i] = y[PITCH_RATE] + leg_rate
    lost = touchdown_impact(C, y, out, impulse)
    trial = mode.copy()
    for i in range(3):
        trial[i, MODE_SLIP] = 1.0
    stance_rhs(C, y, trial, xref, warm.copy(), out, dy)  # the contacts' speeds
    for i in range(3):
        vs = out[i, OUT_SLIP_SPEED]
        if impulse[i] == 0.0 and abs(vs) > 1e-9:
            mode[i, MODE_SLIP] = 1.0 if vs > 0 else -1.0
        else:
            # stuck by its impulse (its pivot now moves across its strut only), or
            # arriving at its rolling rate: it rolls
            y[LEG_RATE + i] = out[i, OUT_BETADOT]
    return lost


def touchdown_modes(C: np.ndarray, td: TouchdownState, y: np.ndarray, xref: np.ndarray,
                    warm: np.ndarray) -> tuple[np.ndarray, dict]:
    """Each leg's contact mode at touch-down, its angle and rate into ``y``, and the
    touch-down impact (:func:`impact_summary`).

    With ``td.leg_rate`` given (physical mode), the legs meet the ground with the plastic
    impact of :mod:`hexleap.model.touchdown_impact` (a leg that takes an impulse rolls); a
    leg without impulse whose contact point moves slides (the friction law then decides).
    With None, or in the paper mode, every leg rolls, turning as rolling needs (no impact).
    """
    mode = np.zeros((3, N_MODE))
    impulse = np.zeros(3)
    vx0, vz0 = y[VX], y[VZ]
    lost = touchdown_modes_kernel(C, y, math.nan if td.leg_rate is None else float(td.leg_rate),
                                  xref, warm, mode, impulse)
    # the ground's impulse on the whole robot is its momentum change (no other force is
    # impulsive)
    return mode, impact_summary(lost, impulse, C[0] * (y[VZ] - vz0), C[0] * (y[VX] - vx0))


def impact_summary(lost: float, impulse, vertical: float = 0.0, fore_aft: float = 0.0) -> dict:
    """The ``touchdown_impact`` entry of a leap's summary: the kinetic energy the plastic
    touch-down impact took out (J, >= 0; 0: no impact, as with legs turning as rolling
    needs), each leg's impulse along its strut, and the ground's whole impulse on the robot,
    vertical and fore-aft (+ forward) (N s)."""
    return {"energy_lost_j": float(lost),
            "impulse_ns": {name: float(v) for name, v in zip(LEG_NAMES, impulse)},
            "vertical_ns": float(vertical), "fore_aft_ns": float(fore_aft)}


NO_CONSISTENT_IMPACT = ("no set of legs gives a consistent touch-down impact (every "
                        "impulse >= 0, no leg without one moving into the ground)")


@njit(**INNER_LOOP)
def _rk4(C, y, h, mode, xref, warm, out, k1, k2, k3, k4, tmp, ynew):
    """One classical RK4 step; ``k1`` is the derivative at ``y``, already known (the previous
    step's last evaluation), so each step costs four right-hand sides, not five."""
    ok = True
    for j in range(N_STATE):
        tmp[j] = y[j] + 0.5 * h * k1[j]
    ok &= stance_rhs(C, tmp, mode, xref, warm, out, k2)
    for j in range(N_STATE):
        tmp[j] = y[j] + 0.5 * h * k2[j]
    ok &= stance_rhs(C, tmp, mode, xref, warm, out, k3)
    for j in range(N_STATE):
        tmp[j] = y[j] + h * k3[j]
    ok &= stance_rhs(C, tmp, mode, xref, warm, out, k4)
    for j in range(N_STATE):
        ynew[j] = y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return ok


@njit(**INNER_LOOP)
def _trial_step(C, y, s, mode, xref, warm, wtry, out, work, ytry):
    """One RK4 step of length s from y (legs warm-started from ``warm``; ``work[0]`` holds
    the derivative at y); leaves the leg outputs and the derivative at the step's end in
    ``out`` and ``work[5]``. Returns False if a leg could not be solved."""
    for i in range(3):
        wtry[i, 0] = warm[i, 0]
        wtry[i, 1] = warm[i, 1]
    ok = _rk4(C, y, s, mode, xref, wtry, out, work[0], work[1], work[2], work[3],
              work[4], ytry)
    ok &= stance_rhs(C, ytry, mode, xref, wtry, out, work[5])
    return ok


@njit(**INNER_LOOP)
def guards(C, out, mode, g):
    """Guard values, one per (leg, GUARD_* kind); a guard fires when it falls from > 0 to
    <= 0. Guards that cannot fire in the leg's present mode are +1."""
    mu = C[K_FRICTION]
    lim = C[K_TORQUE_LIMIT]
    for i in range(3):
        for kind in range(N_GUARD):
            g[i, kind] = 1.0
        if mode[i, MODE_CONTACT] == 0.0:
            continue
        g[i, GUARD_LIFTOFF] = out[i, OUT_N]
        if mode[i, MODE_TOE] == 0.0:
            g[i, GUARD_TOE_ON] = -out[i, OUT_GAMMA]   # the contact reaches the toe
        else:
            g[i, GUARD_TOE_OFF] = out[i, OUT_GAMMA]   # the toe starts rolling again
        slip = mode[i, MODE_SLIP]
        if slip == 0.0:
            if math.isfinite(mu):
                # rolling: the demand reaches mu N; jammed: it falls back to mu N
                g[i, GUARD_SLIP] = (mu * out[i, OUT_N] - abs(out[i, OUT_F])) * (
                    -1.0 if mode[i, MODE_JAM] != 0.0 else 1.0)
        else:
            g[i, GUARD_STICK] = slip * out[i, OUT_SLIP_SPEED]
            g[i, GUARD_ARC_LIMIT] = out[i, OUT_ARC_MARGIN] - ARC_MARGIN_MIN
        if math.isfinite(lim):
            clip = mode[i, MODE_CLIP]
            if clip == 0.0:
                g[i, GUARD_CLIP_ON] = lim - abs(out[i, OUT_TAU_FREE])
            else:
                g[i, GUARD_CLIP_OFF] = clip * out[i, OUT_TAU_FREE] - lim


@njit(**INNER_LOOP)
def locate_event(C, y, h, mode, xref, warm, wtry, out, work, ytry, g0, gend, g1):
    """The earliest guard that falls through zero within the step of length h from y.

    ``g0`` and ``gend`` are the guards at the step's start and end. Each crossing is found by
    Illinois regula falsi on the step length (re-taking the step each time), to round-off.
    Returns (step length, leg, guard kind); leg -1 when no guard fires (length h).
    """
    s_best = h
    ev_leg = -1
    ev_kind = -1
    for i in range(3):
        for kind in range(N_GUARD):
            if gend[i, kind] > 0.0 or g0[i, kind] <= 0.0:
                continue
            a, fa = 0.0, g0[i, kind]
            b, fb = h, gend[i, kind]
            side = 0
            s = h
            for _ in range(80):
                s = (a * fb - b * fa) / (fb - fa)
                _trial_step(C, y, s, mode, xref, warm, wtry, out, work, ytry)
                guards(C, out, mode, g1)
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
    return s_best, ev_leg, ev_kind


@njit(cache=True)
def _leave(y, mode, out, i):
    """Reset map of a lift-off: the leg keeps its angle and rate and coasts."""
    y[LEG_ANGLE + i] = out[i, OUT_BETA]
    y[LEG_RATE + i] = out[i, OUT_BETADOT]
    mode[i, MODE_CONTACT] = 0.0
    mode[i, MODE_SLIP] = 0.0
    mode[i, MODE_CLIP] = 0.0
    mode[i, MODE_JAM] = 0.0


@njit(cache=True)
def _start_slip(C, y, mode, xref, warm, out, i, sign):
    """Reset map of stick -> slip: the leg's angle and rate become dynamic states. Where
    sliding would be inconsistent (:func:`sliding_is_consistent`) the leg jams instead."""
    y[LEG_ANGLE + i] = out[i, OUT_BETA]
    y[LEG_RATE + i] = out[i, OUT_BETADOT]
    if sliding_is_consistent(C, y, mode, xref, warm, out, i, sign):
        mode[i, MODE_SLIP] = sign
    else:
        mode[i, MODE_JAM] = 1.0


@njit(cache=True)
def _reverse_if_rolling_lifts(C, y, mode, xref, warm, out, i, slid):
    """At a re-stick the massless arc's rolling statics may give the leg N < 0 where it
    pressed with hundreds of newtons sliding an instant before (its sliding N is K delta /
    lever and the spring is still deflected): rolling is then no consistent motion, and
    neither is leaving with the spring loaded. Coulomb's other option at zero slip speed is
    sliding the other way: taken when it presses (N > 0) and is consistent
    (:func:`sliding_is_consistent`); else the leg rolls and ``settle_modes`` lets it leave."""
    dy = np.zeros(N_STATE)
    stance_rhs(C, y, mode, xref, warm, out, dy)
    if out[i, OUT_N] >= 0.0:
        return
    trial = mode.copy()
    trial[i, MODE_SLIP] = -slid
    stance_rhs(C, y, trial, xref, warm, out, dy)
    if out[i, OUT_N] > 0.0 and sliding_is_consistent(C, y, mode, xref, warm, out, i, -slid):
        mode[i, MODE_SLIP] = -slid
    stance_rhs(C, y, mode, xref, warm, out, dy)


@njit(cache=True)
def settle_modes(C, y, mode, xref, warm, out, dy, t, liftoff, skip_clip=-1):
    """Make every leg's mode consistent with its forces at this instant, as the contact laws
    say: a leg that no longer presses leaves; a rolling leg that needs more than mu N slides
    against its friction; the current limit holds or releases. Repeats until nothing changes
    (one leg's switch changes the others' forces). Returns False if a leg cannot be solved."""
    mu = C[K_FRICTION]
    lim = C[K_TORQUE_LIMIT]
    ok = True
    for _ in range(12):
        ok = stance_rhs(C, y, mode, xref, warm, out, dy)
        changed = False
        for i in range(3):
            if mode[i, MODE_CONTACT] == 0.0:
                continue
            n = out[i, OUT_N]
            f = out[i, OUT_F]
            leaves = n < 0.0 or (n == 0.0 and out[i, OUT_NRISE] <= 0.0)
            if (leaves and mode[i, MODE_SLIP] != 0.0 and out[i, OUT_NRISE] > 0.0
                    and abs(out[i, OUT_DELTA]) <= SPRING_AT_REST):
                # a sliding leg's N is K delta / (a lever): with its spring at rest N is zero
                # and only the sign of its round-off is known (a leg just touched down
                # sliding: |delta| up to ~1e-13 from re-solving its arc angle). N rising
                # (OUT_NRISE, dN/dt at delta = 0), the leg is pressed on: it stays
                leaves = False
            if leaves:
                _leave(y, mode, out, i)
                liftoff[i] = t
                changed = True
                continue
            if (mode[i, MODE_SLIP] == 0.0 and mode[i, MODE_JAM] == 0.0
                    and abs(f) > mu * n * (1.0 + 1e-12)):
                _start_slip(C, y, mode, xref, warm, out, i, -1.0 if f > 0.0 else 1.0)
                changed = True
                continue
            if mode[i, MODE_JAM] != 0.0 and abs(f) < mu * n * (1.0 - 1e-9):
                mode[i, MODE_JAM] = 0.0
                changed = True
            clip = mode[i, MODE_CLIP]
            free = out[i, OUT_TAU_FREE]
            # the leg whose clip event was just located sits at the limit to round-off: its
            # guard, not this check, decides when it switches again
            if i == skip_clip:
                continue
            if clip == 0.0 and abs(free) > lim:
                mode[i, MODE_CLIP] = 1.0 if free > 0.0 else -1.0
                changed = True
            elif clip != 0.0 and clip * free < lim:
                mode[i, MODE_CLIP] = 0.0
                changed = True
        if not changed:
            break
    return ok


@njit(cache=True)
def apply_event(C, y, mode, xref, warm, out, i, kind, t, liftoff, toe_at, arc_limit):
    """Reset map of guard ``kind`` of leg i at time t; the state is continuous. At gamma = 0
    the rolling contact point is x_ref, which is then where the toe stands (and vice versa)."""
    if kind == GUARD_LIFTOFF:
        _leave(y, mode, out, i)
        liftoff[i] = t
    elif kind == GUARD_TOE_ON:
        mode[i, MODE_TOE] = 1.0
        if toe_at[i] < 0.0:
            toe_at[i] = t
    elif kind == GUARD_TOE_OFF:
        mode[i, MODE_TOE] = 0.0
    elif kind == GUARD_SLIP:
        if mode[i, MODE_JAM] != 0.0:
            mode[i, MODE_JAM] = 0.0
        else:
            _start_slip(C, y, mode, xref, warm, out, i, -1.0 if out[i, OUT_F] > 0.0 else 1.0)
    elif kind == GUARD_STICK:
        # rolls (or stands) again where the contact now is
        slid = mode[i, MODE_SLIP]
        mode[i, MODE_SLIP] = 0.0
        xref[i] = out[i, OUT_CONTACT_X] - C[K_GEOM] * out[i, OUT_GAMMA] * (
            1.0 - mode[i, MODE_TOE])
        warm[i, 0] = out[i, OUT_BETA]
        warm[i, 1] = out[i, OUT_GAMMA]
        _reverse_if_rolling_lifts(C, y, mode, xref, warm, out, i, slid)
    elif kind == GUARD_CLIP_ON:
        mode[i, MODE_CLIP] = 1.0 if out[i, OUT_TAU_FREE] > 0.0 else -1.0
    elif kind == GUARD_CLIP_OFF:
        mode[i, MODE_CLIP] = 0.0
    else:
        arc_limit[i] = t
        _leave(y, mode, out, i)
        liftoff[i] = t


@njit(cache=True)
def integrate_stance(C, y0, mode0, xref0, warm0, h, t_max, t_rec, y_rec, leg_rec, liftoff,
                     toe_at, arc_limit):
    """Integrate stance from touch-down to the last lift-off.

    ``mode0`` is each leg's contact mode at touch-down (MODE_* columns). Records every step
    in ``t_rec``, ``y_rec``, ``leg_rec`` (preallocated); ``liftoff[i]`` receives leg i's
    lift-off time and ``toe_at[i]`` the time it first stood on its toe (-1: never). Returns
    (number of records, status, index of the leg concerned or -1).
    """
    mode = mode0.copy()
    xref = xref0.copy()
    warm = warm0.copy()
    wtry = warm0.copy()
    out = np.zeros((3, N_OUT))
    work = np.zeros((6, N_STATE))
    ynew = np.zeros(N_STATE)
    ytry = np.zeros(N_STATE)
    g0 = np.zeros((3, N_GUARD))
    g1 = np.zeros((3, N_GUARD))
    gend = np.zeros((3, N_GUARD))
    y = y0.copy()
    t = 0.0
    liftoff[:] = -1.0
    toe_at[:] = -1.0
    arc_limit[:] = -1.0
    if not settle_modes(C, y, mode, xref, warm, out, work[0], t, liftoff):
        return 0, OUT_OF_REACH, -1
    t_rec[0] = t
    y_rec[0, :] = y
    leg_rec[0, :, :] = out
    n = 1
    maxrec = t_rec.shape[0]
    while mode[:, MODE_CONTACT].sum() > 0.0:
        if t >= t_max:
            return n, NO_LIFTOFF, -1
        if n >= maxrec:
            return n, TOO_MANY_EVENTS, -1
        guards(C, out, mode, g0)
        # a full step can carry a sliding leg's hip beyond its reach before the guard that
        # ends its contact fires: shorten the step until it can be taken
        hs = h
        while not _trial_step(C, y, hs, mode, xref, warm, wtry, out, work, ynew):
            hs *= 0.25
            if hs < 1e-7:
                break
        if hs < 1e-7:
            # a sliding leg's massless arc has reached its kinematic limit (gamma_dot -> inf
            # as d(contact z)/d gamma -> 0): it cannot keep its contact and leaves here
            stance_rhs(C, y, mode, xref, warm, out, work[0])
            worst = -1
            for i in range(3):
                if mode[i, MODE_CONTACT] != 0.0 and mode[i, MODE_SLIP] != 0.0:
                    if worst < 0 or out[i, OUT_ARC_MARGIN] < out[worst, OUT_ARC_MARGIN]:
                        worst = i
            if worst < 0:
                return n, OUT_OF_REACH, -1
            arc_limit[worst] = t
            _leave(y, mode, out, worst)
            liftoff[worst] = t
            if not settle_modes(C, y, mode, xref, warm, out, work[0], t, liftoff):
                return n, OUT_OF_REACH, -1
            continue
        guards(C, out, mode, gend)  # guards at the end of the full step, kept apart
        s_best, ev_leg, ev_kind = locate_event(C, y, hs, mode, xref, warm, wtry, out, work,
                                               ytry, g0, gend, g1)
        if ev_leg >= 0 or s_best != hs:
            _trial_step(C, y, s_best, mode, xref, warm, wtry, out, work, ynew)
        y[:] = ynew
        warm[:, :] = wtry
        work[0, :] = work[5]  # the derivative at the new state starts the next step
        t += s_best
        t_rec[n] = t
        y_rec[n, :] = y
        leg_rec[n, :, :] = out  # forces just before the event at this instant
        n += 1
        if ev_leg >= 0:
            apply_event(C, y, mode, xref, warm, out, ev_leg, ev_kind, t, liftoff, toe_at,
                        arc_limit)
        # after an event (or round-off at zero load right after one) the modes settle
        if ev_leg >= 0 or _needs_settling(out, mode):
            clip_ev = ev_kind == GUARD_CLIP_ON or ev_kind == GUARD_CLIP_OFF
            if not settle_modes(C, y, mode, xref, warm, out, work[0], t, liftoff,
                                ev_leg if clip_ev else -1):
                return n, OUT_OF_REACH, -1
        for i in range(3):
            if mode[i, MODE_CONTACT] != 0.0 and -out[i, OUT_GAMMA] > math.pi:
                return n, OFF_ARC, i
        if (abs(y[VX]) > DIVERGED_SPEED or abs(y[VZ]) > DIVERGED_SPEED
                or abs(y[PITCH_RATE]) > DIVERGED_SPEED or not math.isfinite(y[Z])):
            return n, DIVERGED, -1
    return n, OK, -1


@njit(cache=True)
def _needs_settling(out, mode):
    for i in range(3):
        if mode[i, MODE_CONTACT] != 0.0 and out[i, OUT_N] <= 0.0:
            return True
    return False


MAX_PITCH_DEG = 60.0
"""Largest |body pitch| [deg] at touch-down that is still a leap posture."""
MAX_PITCH_RATE_DEG_S = 2000.0
"""Largest |pitch rate| [deg/s] at touch-down that is still a leap's."""
MAX_LEG_RATE = 100.0
"""Largest |leg swing rate| [rad/s] at touch-down."""


def _touchdown_number(name: str, value: float, what: str, **bounds) -> float:
    """A touch-down value within its bounds, else a one-line error saying what it must be."""
    try:
        return float(check_number(name, value, **bounds))
    except HexleapError as exc:
        raise HexleapError(f"{exc} ({what})") from None


def touchdown_state(z0: float, pitch_deg: float, vx: float, vz: float,
                    pitch_rate_deg_s: float = 0.0, leg_rate: float | None = None) -> TouchdownState:
    """A touch-down state from user units (degrees), validated."""
    _touchdown_number("z0", z0, "the COM above the ground", lo=0.0, lo_open=True, unit="m")
    _touchdown_number("pitch_deg", pitch_deg, "a leap posture", lo=-MAX_PITCH_DEG,
                      hi=MAX_PITCH_DEG, lo_open=True, hi_open=True, unit="deg")
    for name, v in (("vx", vx), ("vz", vz)):
        _touchdown_number(name, v, "what this robot runs at", lo=-MAX_VX, hi=MAX_VX,
                          unit="m/s")
    _touchdown_number("pitch_rate_deg_s", pitch_rate_deg_s, "a leap's pitch rate",
                      lo=-MAX_PITCH_RATE_DEG_S, hi=MAX_PITCH_RATE_DEG_S, unit="deg/s")
    if leg_rate is not None:
        _touchdown_number("leg_rate", leg_rate, "a leg's swing rate", lo=-MAX_LEG_RATE,
                          hi=MAX_LEG_RATE, unit="rad/s")
    return TouchdownState(z=z0, pitch=math.radians(pitch_deg), vx=vx, vz=vz,
                          pitch_rate=math.radians(pitch_rate_deg_s), leg_rate=leg_rate)


def check_mode(mode: str) -> str:
    from hexleap.model.stance_dynamics import MODES
    if mode not in MODES:
        raise HexleapError(f"model mode {mode!r} is unknown; known: {', '.join(MODES)}")
    return mode


_BUFFERS = threading.local()


def record_buffers(nmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stance record buffers (t, y, leg outputs) for ``nmax`` records, reused from call to
    call in each thread: allocating (and page-faulting) 3 MB afresh cost more than a short
    leap's whole Python part. The kernel writes the records it returns before anyone reads
    them, and results copy them out."""
    buf = getattr(_BUFFERS, "records", None)
    if buf is None or buf[0].shape[0] < nmax:
        buf = (np.zeros(nmax), np.zeros((nmax, N_STATE)), np.zeros((nmax, 3, N_OUT)))
        _BUFFERS.records = buf
    return buf[0][:nmax], buf[1][:nmax], buf[2][:nmax]  # nmax: the kernel's record limit


def simulate_leap(params: RobotParams, td: TouchdownState, *, step: int = 1,
                  voltage: float | None = None, h: float = DEFAULT_STEP,
                  t_max: float = STANCE_TIME_LIMIT, mode: str = DEFAULT_MODE) -> LeapResult:
    """Run one leap from touch-down to landing. ``step`` 1: one motor per model leg (tripod);
    2: two (all six legs thrusting, the second step of the paper's two-step leap).
    ``mode``: "physical" (default) or "paper" (:data:`hexleap.model.stance_dynamics.MODES`)."""
    check_mode(mode)
    if step not in (1, 2):
        raise HexleapError(f"step = {step} must be 1 or 2")
    if voltage is not None and not (0.0 <= voltage <= params.motor.voltage):
        raise HexleapError(f"voltage = {voltage} V must be within 0 .. {params.motor.voltage} V "
                           "(the supply)")
    if not (0.0 < h <= 1e-3):
        raise HexleapError(f"integration step h = {h} s must be in (0, 1e-3]")
    warm, xref = touchdown_legs(params, td)
    C = ModelConstants(params, legs_per_model_leg=step, voltage=voltage, mode=mode).array()
    y0 = td.array()
    mode0, impact = touchdown_modes(C, td, y0, xref, warm)
    if impact["energy_lost_j"] < 0.0:
        raise HexleapError(f"touch-down {td}: {NO_CONSISTENT_IMPACT}")
    t_rec, y_rec, leg_rec = record_buffers(int(t_max / h) + 4096)
    lo = np.zeros(3)
    toe_at = np.zeros(3)
    arc = np.zeros(3)
    n, status, leg = integrate_stance(C, y0, mode0, xref, warm, h, t_max, t_rec, y_rec,
                                      leg_rec, lo, toe_at, arc)
    res = leap_result(params, C, td, mode, n, status, leg, t_rec, y_rec, leg_rec, lo, toe_at,
                      t_max)
    res.arc_limit_s = {name: (float(v) if v >= 0 else float("nan"))
                       for name, v in zip(LEG_NAMES, arc)}
    res.touchdown_impact = impact
    return res


def leap_result(params, C, td, mode, n, status, leg, t_rec, y_rec, leg_rec, lo, toe_at,
                t_max) -> LeapResult:
    """A :class:`LeapResult` from the compiled integrator's records."""
    res = LeapResult(ok=False, reason="", t=t_rec[:n].copy(), y=y_rec[:n].copy(),
                     legs=leg_rec[:n].copy(), touchdown=td, mode=mode, constants=C,
                     liftoff_s={name: (float(v) if v >= 0 else float("nan"))
                                for name, v in zip(LEG_NAMES, lo)},
                     on_toe_s={name: (float(v) if v >= 0 else float("nan"))
                               for name, v in zip(LEG_NAMES, toe_at)})
    stance_lowest = _contact_summary(params, C, res)
    reason = stance_failure(status, leg, lo, t_max, float(res.t[-1]) if n else 0.0)
    if reason:
        res.reason = reason
        return res
    _finish_flight(params, res, stance_lowest)
    return res


# columns of record_summary's output
(RS_PEAK_RATIO, RS_PEAK_RATIO_LOADED, RS_LOWEST_Z) = range(3)
RS_SLIP_T, RS_JAM_T, RS_PEAK_TAU, RS_FIRST_SLIP = 3, 6, 9, 12
RS_EXTREME_PITCH = 15   # the stance's pitch of largest |pitch| [rad], signed
N_RS = 16


@njit(cache=True)
def record_summary(t_rec, y_rec, leg_rec, n, half_len, half_thick, min_load, slip_mu, summary):
    """What a leap's stance records add up to, in one pass (the single leap and the batch
    share it): peak |f/N| over the whole contact (N > 0) and while N > ``min_load`` (NaN if
    never), the lowest point of the body shell (a box of half length/thickness on the COM),
    the pitch of largest magnitude (signed), per leg the time spent sliding and jammed (record k holds the mode of the step that
    ended there), the peak |tau|, and the first record at which the leg slid (``slip_mu``
    NaN), or needed more than ``slip_mu`` N (paper mode); -1: never."""
    ratio = -1.0
    ratio_loaded = -1.0
    lowest = np.inf
    extreme = 0.0
    for i in range(3):
        summary[RS_SLIP_T + i] = 0.0
        summary[RS_JAM_T + i] = 0.0
        summary[RS_PEAK_TAU + i] = 0.0
        summary[RS_FIRST_SLIP + i] = -1.0
    for k in range(n):
        th = y_rec[k, PITCH]
        if abs(th) > abs(extreme):
            extreme = th
        c = math.cos(th)
        sn = math.sin(th)
        for bx in (-half_len, half_len):
            for bz in (-half_thick, half_thick):
                z = y_rec[k, Z] - sn * bx + c * bz
                if z < lowest:
                    lowest = z
        for i in range(3):
            nn = leg_rec[k, i, OUT_N]
            f = leg_rec[k, i, OUT_F]
            if nn > 0.0:
                r = abs(f / nn)
                if r > ratio:
                    ratio = r
                if nn > min_load and r > ratio_loaded:
                    ratio_loaded = r
            tau = abs(leg_rec[k, i, OUT_TAU])
            if tau > summary[RS_PEAK_TAU + i]:
                summary[RS_PEAK_TAU + i] = tau
            if summary[RS_FIRST_SLIP + i] < 0.0:
                if (leg_rec[k, i, OUT_SLIP] != 0.0 if math.isnan(slip_mu)
                        else abs(f) > slip_mu * nn):
                    summary[RS_FIRST_SLIP + i] = k
            if k > 0:
                dt = t_rec[k] - t_rec[k - 1]
                if leg_rec[k, i, OUT_SLIP] != 0.0:
                    summary[RS_SLIP_T + i] += dt
                if leg_rec[k, i, OUT_JAM] != 0.0:
                    summary[RS_JAM_T + i] += dt
    summary[RS_PEAK_RATIO] = ratio if ratio >= 0.0 else np.nan
    summary[RS_PEAK_RATIO_LOADED] = ratio_loaded if ratio_loaded >= 0.0 else np.nan
    summary[RS_LOWEST_Z] = lowest
    summary[RS_EXTREME_PITCH] = extreme


def _contact_summary(params: RobotParams, C: np.ndarray, res: LeapResult) -> float:
    """Per-leg slip time, friction work, peak current; friction ratios over the contact.
    Returns the lowest point of the body shell in stance."""
    s = np.zeros(N_RS)
    weight = C[0] * C[2]
    mu = C[K_FRICTION]
    # when the leg first slid (physical mode) or first needed more than mu N (paper mode)
    record_summary(res.t, res.y, res.legs, len(res.t), params.body.length / 2,
                   params.body.thickness / 2, FRICTION_RATIO_MIN_LOAD * weight,
                   math.nan if math.isfinite(mu) else params.ground.friction, s)
    res.peak_friction_ratio = float(s[RS_PEAK_RATIO])
    res.peak_friction_ratio_loaded = float(s[RS_PEAK_RATIO_LOADED])
    for i, name in enumerate(LEG_NAMES):
        res.slip_time_s[name] = float(s[RS_SLIP_T + i])
        res.jam_time_s[name] = float(s[RS_JAM_T + i])
        res.friction_work_j[name] = float(res.y[-1, FRICTION_WORK + i]) if len(res.y) else 0.0
        res.peak_current_a[name] = float(s[RS_PEAK_TAU + i] / C[K_TORQUE_PER_AMP])
        k = int(s[RS_FIRST_SLIP + i])
        res.slip_s[name] = float(res.t[max(k - 1, 0)]) if k >= 0 else float("nan")
    return float(s[RS_LOWEST_Z])


def ballistic_flight(y, t_to: float, touchdown: TouchdownState) -> dict[str, Any]:
    """The take-off state ``y`` at ``t_to`` and its ballistic flight (eq. 14) back to the
    touch-down height: the result fields a :class:`LeapResult` and a batch summary share.
    ``reason`` is set when the COM never comes back up to its touch-down height."""
    vz = y[VZ]
    apex = float(y[Z] + max(vz, 0.0) ** 2 / (2 * GRAVITY))
    out: dict[str, Any] = {
        "takeoff": {"t": t_to, "x": float(y[X]), "z": float(y[Z]), "vx": float(y[VX]),
                    "vz": float(y[VZ]), "pitch_deg": math.degrees(y[PITCH]),
                    "pitch_rate_deg_s": math.degrees(y[PITCH_RATE])},
        "motor_work_j": float(y[MOTOR_WORK]), "apex_z": apex}
    disc = vz * vz + 2 * GRAVITY * (y[Z] - touchdown.z)
    if apex < touchdown.z or disc < 0:
        out["reason"] = (f"the COM never came back up to its touch-down height "
                         f"({touchdown.z:.4f} m): apex {apex:.4f} m")
        return out
    tf = (vz + math.sqrt(disc)) / GRAVITY
    out.update(flight_time=tf, flight_distance=float(y[VX] * tf),
               step_distance=float(y[X] + y[VX] * tf - touchdown.x),
               landing_pitch_deg=math.degrees(y[PITCH] + y[PITCH_RATE] * tf))
    return out


FLIGHT_SAMPLES = 200
"""Instants of the flight (take-off to landing, evenly) at which a leap's body shell is
checked against the ground, in the single and the batch path alike."""


def _finish_flight(params: RobotParams, res: LeapResult, stance_lowest: float) -> None:
    res.lowest_body_z = stance_lowest
    for key, value in ballistic_flight(res.y[-1], float(res.t[-1]), res.touchdown).items():
        setattr(res, key, value)
    if res.reason:
        return
    _, yf = res.flight(FLIGHT_SAMPLES)
    res.lowest_body_z = min(res.lowest_body_z, float(body_lowest_z(params, yf).min()))
    pitch = np.concatenate([res.y[:, PITCH], yf[:, PITCH]])
    if np.abs(pitch).max() >= math.pi / 2:
        res.reason = (f"the body turns over (pitch reaches "
                      f"{math.degrees(pitch[np.argmax(np.abs(pitch))]):.0f} deg)")
        return
    if res.lowest_body_z < 0.0:
        res.reason = (f"the body hits the ground (its shell reaches z = "
                      f"{res.lowest_body_z:.4f} m)")
        return
    res.ok = True
