"""A slow, plain reference path for the leap: ``solve_ivp`` (DOP853, tight tolerance) with its
own event location, on the same right-hand side and the same reset maps as the fast path.

Agreement of the two paths checks the fixed-step integrator and its event location (lift-off,
toe, slip/stick, current limit). The leg statics are checked independently by
:func:`hip_force_virtual_work`: for a massless leg with generalised coordinates
(beta, gamma), the hip force F satisfies ``J^T F = [tau + K delta, -K delta]`` (J: d hip /
d(beta, gamma) under rolling), the principle of virtual work, where the fast path uses the
moment balances of the paper's Fig. 2(c) (tests/model/test_leg.py).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from hexleap.model.leap import check_mode, leap_result
from hexleap.model.leap_result import LeapResult
from hexleap.model.leg import hip_jacobian
from hexleap.model.modes import DEFAULT_MODE
from hexleap.model.stance_dynamics import (
    K_GEOM,
    LEG_NAMES,
    MODE_CONTACT,
    MODE_SLIP,
    MODE_TOE,
    N_OUT,
    N_STATE,
    OUT_BETA,
    OUT_GAMMA,
    ModelConstants,
    stance_rhs,
)
from hexleap.model.stance_integrator import (
    GUARD_CLIP_OFF,
    GUARD_CLIP_ON,
    N_GUARD,
    STANCE_TIME_LIMIT,
    apply_event,
    guards,
    settle_modes,
)
from hexleap.model.touchdown import TouchdownState, touchdown_legs, touchdown_modes
from hexleap.params import RobotParams

MAX_SEGMENTS = 2000
"""Events after which the reference gives up (chatter), never hanging."""
SINGULAR_DET = 1e-5
"""[m^2] A rolling leg whose Jacobian d(hip)/d(beta, gamma) has |det| below this (about
0.5 % of its value at touch-down) is at its kinematic singularity: the upper segment and the
contact vector in line, the leg stretched to the end of its reach. Its statics share that
determinant, so its forces pass through a pole there."""


def _singular_leg(C, modes, out) -> tuple[int, float]:
    """The rolling leg nearest its kinematic singularity and its |det J| (-1: none rolls)."""
    geom = C[K_GEOM:K_GEOM + 6]
    worst, dmin = -1, np.inf
    for i in range(3):
        if modes[i, MODE_CONTACT] == 0.0 or modes[i, MODE_SLIP] != 0.0:
            continue
        j11, j12, j21, j22 = hip_jacobian(geom, out[i, OUT_BETA], out[i, OUT_GAMMA],
                                          modes[i, MODE_TOE])
        d = abs(j11 * j22 - j12 * j21)
        if d < dmin:
            worst, dmin = i, d
    return worst, dmin


def hip_force_virtual_work(geom, beta, gamma, tau, k, toe=0.0):
    """Hip force from J^T F = [tau + k delta, -k delta]."""
    j11, j12, j21, j22 = hip_jacobian(geom, beta, gamma, toe)
    delta = gamma - beta
    q1, q2 = tau + k * delta, -k * delta
    # solve [[j11, j21], [j12, j22]] F = [q1, q2]
    det = j11 * j22 - j21 * j12
    fx = (q1 * j22 - j21 * q2) / det
    fz = (j11 * q2 - j12 * q1) / det
    return fx, fz


def _event_failure(C, modes, xref, warm, last, exc) -> str:
    """Why solve_ivp could not locate an event, from the last state it evaluated."""
    out = np.zeros((3, N_OUT))
    stance_rhs(C, np.asarray(last["y"]), modes, xref, warm.copy(), out, np.zeros(N_STATE))
    leg, d = _singular_leg(C, modes, out)
    where = f"at t = {last['t']:.6f} s"
    if leg >= 0 and d < SINGULAR_DET:
        return (f"reference: the {LEG_NAMES[leg]} leg reaches its kinematic singularity "
                f"{where} (|det J| = {d:.1e} m^2: upper segment and contact in line); its "
                "forces pass through a pole there, which the adaptive integrator cannot "
                "cross and where no guard crosses zero continuously")
    return f"reference: solve_ivp could not locate an event {where} ({exc})"


def reference_leap(params: RobotParams, td: TouchdownState, *, step: int = 1,
                   voltage: float | None = None, rtol: float = 1e-11,
                   t_max: float = STANCE_TIME_LIMIT, mode: str = DEFAULT_MODE) -> LeapResult:
    """The same leap as :func:`hexleap.model.leap.simulate_leap`, by an adaptive integrator."""
    check_mode(mode)
    warm, xref = touchdown_legs(params, td)
    C = ModelConstants(params, legs_per_model_leg=step, voltage=voltage, mode=mode).array()
    y = td.array()
    modes, impact = touchdown_modes(C, td, y, xref, warm)
    out = np.zeros((3, N_OUT))
    dy = np.zeros(N_STATE)
    liftoff = -np.ones(3)
    toe_at = -np.ones(3)
    arc = -np.ones(3)
    t = 0.0
    settle_modes(C, y, modes, xref, warm, out, dy, t, liftoff)
    ts, ys, legs = [t], [y.copy()], [out.copy()]

    last = {"t": t, "y": y}

    def rhs(tt, yy):
        last["t"], last["y"] = tt, yy
        d = np.zeros(N_STATE)
        stance_rhs(C, yy, modes, xref, warm, out, d)
        return d

    def guard_fn(i, kind):
        g = np.zeros((3, N_GUARD))

        def ev(tt, yy):
            stance_rhs(C, yy, modes, xref, warm, out, dy)
            guards(C, out, modes, g)
            return g[i, kind]
        ev.terminal = True
        ev.direction = -1
        return ev

    status_ok = True
    failure = ""
    segments = 0
    while modes[:, MODE_CONTACT].sum() > 0:
        segments += 1
        if segments > MAX_SEGMENTS:
            status_ok = False
            break
        g0 = np.zeros((3, N_GUARD))
        stance_rhs(C, y, modes, xref, warm, out, dy)
        guards(C, out, modes, g0)
        # every guard the legs' modes make live (+1: cannot fire); one that sits at zero
        # right after an event only fires when it falls through zero again (direction -1)
        active = [(i, k) for i in range(3) for k in range(N_GUARD) if g0[i, k] != 1.0]
        events = [guard_fn(i, k) for i, k in active]
        try:
            sol = solve_ivp(rhs, (t, t_max), y, method="DOP853", rtol=rtol, atol=1e-13,
                            events=events, max_step=2e-3)
        except ValueError as exc:
            # brentq found no sign change where the step ends said there was one: a guard
            # that is not continuous, as at a rolling leg's kinematic singularity
            status_ok = False
            failure = _event_failure(C, modes, xref, warm, last, exc)
            break
        if len(ts) > 200000:
            status_ok = False
            break
        for tt, yy in zip(sol.t[1:], sol.y.T[1:]):
            ts.append(float(tt))
            ys.append(yy.copy())
            stance_rhs(C, yy, modes, xref, warm, out, dy)
            legs.append(out.copy())
        if sol.status != 1:
            status_ok = False
            break
        j = min((j for j in range(len(events)) if len(sol.t_events[j])),
                key=lambda j: sol.t_events[j][0])
        i, kind = active[j]
        t = float(sol.t_events[j][0])
        y = sol.y_events[j][0].copy()
        stance_rhs(C, y, modes, xref, warm, out, dy)
        ts.append(t)
        ys.append(y.copy())
        legs.append(out.copy())
        apply_event(C, y, modes, xref, warm, out, i, kind, t, liftoff, toe_at, arc)
        settle_modes(C, y, modes, xref, warm, out, dy, t, liftoff,
                     i if kind in (GUARD_CLIP_ON, GUARD_CLIP_OFF) else -1)
    n = len(ts)
    res = leap_result(params, C, td, mode, n, 0 if status_ok else 1, -1, np.array(ts),
                      np.array(ys), np.array(legs), liftoff, toe_at, t_max)
    if not status_ok:
        res.reason = (failure or ("reference: more than MAX_SEGMENTS events"
                                  if segments > MAX_SEGMENTS
                                  else f"reference: solve_ivp stopped ({sol.message})"))
    res.arc_limit_s = {n_: (float(v) if v >= 0 else float("nan"))
                       for n_, v in zip(LEG_NAMES, arc)}
    res.touchdown_impact = impact
    return res
