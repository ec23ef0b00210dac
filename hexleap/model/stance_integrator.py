"""The stance phase of a leap, compiled (numba): a fixed-step classical Runge-Kutta scheme over
:func:`hexleap.model.stance_dynamics.stance_rhs`, with one guard per (leg, event kind) --
lift-off, toe on/off, slip, stick, current limit on/off, the arc limit -- each event located
to round-off by re-taking the step with a shorter length (a root of the guard over the step
length, Illinois regula falsi), and each event's reset map (:func:`apply_event`).
:func:`integrate_stance` runs a stance from touch-down to the last lift-off and records it."""

from __future__ import annotations

import math
import threading

import numpy as np
from numba import njit

from hexleap.model.stance_dynamics import (
    INNER_LOOP,
    K_FRICTION,
    K_GEOM,
    K_TORQUE_LIMIT,
    LEG_ANGLE,
    LEG_NAMES,
    LEG_RATE,
    MODE_CLIP,
    MODE_CONTACT,
    MODE_JAM,
    MODE_SLIP,
    MODE_TOE,
    N_OUT,
    N_STATE,
    OUT_ARC_MARGIN,
    OUT_BETA,
    OUT_BETADOT,
    OUT_CONTACT_X,
    OUT_DELTA,
    OUT_F,
    OUT_GAMMA,
    OUT_N,
    OUT_NRISE,
    OUT_SLIP_SPEED,
    OUT_TAU_FREE,
    PITCH_RATE,
    VX,
    VZ,
    Z,
    sliding_is_consistent,
    stance_rhs,
)

DEFAULT_STEP = 2e-4
"""RK4 step [s]; the tests show it agrees with a 1e-11-tolerance solve_ivp to < 1e-6."""
STANCE_TIME_LIMIT = 0.5
"""A leg still on the ground after this long [s] means the body never leaves the ground."""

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
