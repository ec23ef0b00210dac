"""One leap of the three-leg model as a hybrid system.

Phases and transitions, spelled out:

* **touch-down** (initial condition): all three legs on the ground with their springs at rest;
  :func:`~hexleap.model.touchdown.touchdown_state` maps the body state (COM height, pitch, velocities) to leg angles.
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

:func:`simulate_leap` runs it and returns a :class:`~hexleap.model.leap_result.LeapResult`.
The pieces, one module each: :mod:`~hexleap.model.touchdown` (the initial condition and its
reset map), :mod:`~hexleap.model.stance_integrator` (the compiled stance with its guards and
events), :mod:`~hexleap.model.stance_summary`, :mod:`~hexleap.model.flight`,
:mod:`~hexleap.model.energy_balance`, :mod:`~hexleap.model.leap_result`.
"""

from __future__ import annotations

import math

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.flight import FLIGHT_SAMPLES, ballistic_flight, body_lowest_z
from hexleap.model.leap_result import LeapResult
from hexleap.model.modes import MODES
from hexleap.model.stance_dynamics import DEFAULT_MODE, LEG_NAMES, PITCH, ModelConstants
from hexleap.model.stance_integrator import (
    DEFAULT_STEP,
    STANCE_TIME_LIMIT,
    integrate_stance,
    record_buffers,
    stance_failure,
)
from hexleap.model.stance_summary import contact_summary
from hexleap.model.touchdown import (
    NO_CONSISTENT_IMPACT,
    TouchdownState,
    touchdown_legs,
    touchdown_modes,
)
from hexleap.params import RobotParams


def check_mode(mode: str) -> str:
    if mode not in MODES:
        raise HexleapError(f"model mode {mode!r} is unknown; known: {', '.join(MODES)}")
    return mode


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
    stance_lowest = contact_summary(params, C, res)
    reason = stance_failure(status, leg, lo, t_max, float(res.t[-1]) if n else 0.0)
    if reason:
        res.reason = reason
        return res
    _finish_flight(params, res, stance_lowest)
    return res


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
