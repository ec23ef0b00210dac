"""A slow, plain reference path for the leap: ``solve_ivp`` with event location, and hip forces
from virtual work instead of the moment balances used by the fast path.

For a massless leg with generalised coordinates (beta, gamma), the hip force F it puts on the
body satisfies ``J^T F = [tau + K delta, -K delta]`` (J: d hip / d(beta, gamma) under rolling),
which is the principle of virtual work; the fast path gets F from the moment balances of the
paper's Fig. 2(c). Agreement of the two paths checks the statics, the integrator and the
event location at once.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from hexleap.model.leap import (STANCE_TIME_LIMIT, LeapResult, TouchdownState, _finish_flight,
                                touchdown_legs)
from hexleap.model.leg import hip_jacobian, leg_rates, solve_leg
from hexleap.model.stance_dynamics import LEG_NAMES, N_OUT, ModelConstants, hip_state
from hexleap.params import RobotParams


def hip_force_virtual_work(G, beta, gamma, tau, k, toe=0.0):
    """Hip force from J^T F = [tau + k delta, -k delta]."""
    j11, j12, j21, j22 = hip_jacobian(G, beta, gamma, toe)
    delta = gamma - beta
    q1, q2 = tau + k * delta, -k * delta
    # solve [[j11, j21], [j12, j22]] F = [q1, q2]
    det = j11 * j22 - j21 * j12
    fx = (q1 * j22 - j21 * q2) / det
    fz = (j11 * q2 - j12 * q1) / det
    return fx, fz


class _Stance:
    def __init__(self, C, xref, warm):
        self.C, self.xref, self.warm = C, xref, warm.copy()
        self.contact = np.ones(3, dtype=bool)
        self.toe = np.zeros(3)

    def legs(self, y):
        C = self.C
        G = C[3:9]
        out = np.zeros((3, N_OUT))
        for i in range(3):
            if not self.contact[i]:
                continue
            hx, hz, vx, vz, px, pz = hip_state(C, y, i)
            toe = self.toe[i]
            beta, gamma, ok = solve_leg.py_func(G, hx, hz, self.xref[i], *self.warm[i], toe)
            if not ok:
                raise RuntimeError("leg out of reach")
            self.warm[i] = beta, gamma
            bdot, _ = leg_rates(G, beta, gamma, vx, vz, toe)
            phidot = bdot - y[5]
            tau = C[10] - C[11] * phidot
            f, n = hip_force_virtual_work(G, beta, gamma, tau, C[9], toe)
            out[i] = f, n, tau, phidot, gamma - beta, beta, gamma, toe
        return out

    def rhs(self, t, y):
        C = self.C
        out = self.legs(y)
        dy = np.zeros(7)
        dy[0:3] = y[3:6]
        moment, power = 0.0, 0.0
        for i in range(3):
            if not self.contact[i]:
                continue
            _, _, _, _, px, pz = hip_state(C, y, i)
            f, n, tau, phidot = out[i, :4]
            moment += pz * f - px * n - tau
            power += tau * phidot
        dy[3] = out[:, 0].sum() / C[0]
        dy[4] = out[:, 1].sum() / C[0] - C[2]
        dy[5] = moment / C[1]
        dy[6] = power
        return dy


def reference_leap(params: RobotParams, td: TouchdownState, *, step: int = 1,
                   voltage: float | None = None, rtol: float = 1e-11,
                   t_max: float = STANCE_TIME_LIMIT) -> LeapResult:
    """The same leap as :func:`hexleap.model.leap.simulate_leap`, slowly and independently."""
    warm, xref = touchdown_legs(params, td)
    C = ModelConstants(params, legs_per_model_leg=step, voltage=voltage).array()
    st = _Stance(C, xref, warm)
    y = td.array()
    t = 0.0
    liftoff = {0: math.nan, 1: math.nan, 2: math.nan}
    out0 = st.legs(y)
    for i in range(3):
        if out0[i, 1] <= 0:
            st.contact[i] = False
            liftoff[i] = 0.0
    ts, ys = [np.array([t])], [y[None, :]]
    while st.contact.any():
        events = []
        for i in range(3):
            if not st.contact[i]:
                continue
            # lift-off: N falls to 0; toe: -gamma (rolling) or gamma (on the toe) falls to 0
            col, sign = (6, -1.0) if st.toe[i] == 0.0 else (6, 1.0)
            for kind, (c, sg) in (("liftoff", (1, 1.0)), ("toe", (col, sign))):
                def ev(tt, yy, i=i, c=c, sg=sg):
                    return sg * st.legs(yy)[i, c]
                ev.terminal = True
                ev.direction = -1
                events.append((i, kind, ev))
        sol = solve_ivp(st.rhs, (t, t_max), y, method="DOP853", rtol=rtol, atol=1e-13,
                        events=[e for _, _, e in events], dense_output=False, max_step=2e-3)
        ts.append(sol.t[1:])
        ys.append(sol.y.T[1:])
        if sol.status != 1:
            break
        # the earliest terminal event
        k = min((j for j in range(len(events)) if len(sol.t_events[j])),
                key=lambda j: sol.t_events[j][0])
        i, kind = events[k][0], events[k][1]
        t = float(sol.t_events[k][0])
        y = sol.y_events[k][0]
        ts.append(np.array([t]))
        ys.append(y[None, :])
        if kind == "liftoff":
            st.contact[i] = False
            liftoff[i] = t
        else:
            st.toe[i] = 1.0 - st.toe[i]
    tt = np.concatenate(ts)
    yy = np.vstack(ys)
    res = LeapResult(ok=False, reason="", liftoff_s={LEG_NAMES[i]: liftoff[i] for i in range(3)},
                     t=tt, y=yy, legs=np.zeros((len(tt), 3, N_OUT)), touchdown=td)
    if st.contact.any():
        res.reason = "reference: a leg never lifted off"
        return res
    _finish_flight(params, res)
    return res
