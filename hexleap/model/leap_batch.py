"""Many leaps in one compiled call: the batch entry point of sweeps and calibration.

(run_batch has leap.py's kernels compiled in; hexleap/model/kernel_cache.py drops its cached
copy when any kernel module changes.)

:func:`simulate_batch` takes a list of :class:`LeapSpec` (parameter set, touch-down, step,
voltage, mode), packs them into arrays, runs every stance in one numba call that keeps only
what a summary needs (no per-step records leave the kernel), and finishes the flights in
closed form, vectorised. Each result is a :class:`LeapSummary` with the fields of
:meth:`hexleap.model.leap_result.LeapResult.summary` a sweep uses.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from hexleap.errors import HexleapError
from hexleap.model.flight import FLIGHT_SAMPLES, ballistic_flight
from hexleap.model.leap import check_mode
from hexleap.model.modes import DEFAULT_MODE
from hexleap.model.stance_dynamics import (
    FRICTION_WORK,
    K_TORQUE_PER_AMP,
    LEG_NAMES,
    N_MODE,
    N_OUT,
    N_STATE,
    PITCH,
    PITCH_RATE,
    VX,
    VZ,
    ModelConstants,
    X,
    Z,
)
from hexleap.model.stance_integrator import (
    DEFAULT_STEP,
    STANCE_TIME_LIMIT,
    integrate_stance,
    stance_failure,
)
from hexleap.model.stance_summary import (
    N_RS,
    RS_EXTREME_PITCH,
    RS_JAM_T,
    RS_LOWEST_Z,
    RS_PEAK_RATIO,
    RS_PEAK_TAU,
    RS_SLIP_T,
    record_summary,
)
from hexleap.model.touchdown import (
    NO_CONSISTENT_IMPACT,
    TouchdownState,
    touchdown_legs_kernel,
    touchdown_modes_kernel,
    touchdown_reach_error,
)
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams


@dataclass(frozen=True)
class LeapSpec:
    """One leap to run: what :func:`hexleap.model.leap.simulate_leap` takes."""

    params: RobotParams
    touchdown: TouchdownState
    step: int = 1
    voltage: float | None = None
    mode: str = DEFAULT_MODE


@dataclass
class LeapSummary:
    ok: bool
    reason: str
    mode: str
    touchdown: TouchdownState
    liftoff_s: dict[str, float]
    on_toe_s: dict[str, float]
    slip_time_s: dict[str, float]
    jam_time_s: dict[str, float]
    friction_work_j: dict[str, float]
    peak_current_a: dict[str, float]
    takeoff: dict[str, float] = field(default_factory=dict)
    apex_z: float = math.nan
    flight_time: float = math.nan
    flight_distance: float = math.nan
    step_distance: float = math.nan
    landing_pitch_deg: float = math.nan
    motor_work_j: float = math.nan
    peak_friction_ratio: float = math.nan
    lowest_body_z: float = math.nan
    in_reach: bool = True
    """False: the touch-down puts a hip out of its leg's reach (or has no consistent
    impact), so no stance was run (the single path raises HexleapError there; ``reason`` is
    its message)."""
    touchdown_impact_j: float = math.nan
    """Energy the touch-down impact took out [J] (``touchdown_impact.energy_lost_j``)."""


# columns of the per-leap summary the kernel writes
S_STATUS, S_LEG, S_N = 0, 1, 2
S_LIFTOFF, S_TOE, S_SLIP_T, S_JAM_T, S_PEAK_TAU = 3, 6, 9, 12, 15
S_PEAK_RATIO = 18
S_LOWEST = 19
S_EXTREME_PITCH = 20    # the stance's pitch of largest |pitch| [rad]
S_Y = 21                # final stance state, N_STATE entries
N_SUMMARY = S_Y + N_STATE


@njit(cache=True)
def run_batch(Cs, y0s, mode0s, xrefs, warms, half_len, half_thick, h, t_max, t_rec, y_rec,
              leg_rec, summary):
    """Integrate every stance; ``summary[j]`` gets leap j's S_* columns. The record buffers
    are reused from leap to leap."""
    lo = np.zeros(3)
    toe_at = np.zeros(3)
    arc = np.zeros(3)
    rs = np.zeros(N_RS)
    for j in range(Cs.shape[0]):
        n, status, leg = integrate_stance(Cs[j], y0s[j], mode0s[j], xrefs[j], warms[j], h,
                                          t_max, t_rec, y_rec, leg_rec, lo, toe_at, arc)
        s = summary[j]
        s[S_STATUS] = status
        s[S_LEG] = leg
        record_summary(t_rec, y_rec, leg_rec, n, half_len, half_thick, np.inf, np.nan, rs)
        for i in range(3):
            s[S_LIFTOFF + i] = lo[i]
            s[S_TOE + i] = toe_at[i]
            s[S_SLIP_T + i] = rs[RS_SLIP_T + i]
            s[S_JAM_T + i] = rs[RS_JAM_T + i]
            s[S_PEAK_TAU + i] = rs[RS_PEAK_TAU + i]
        # NaN without a pressing sample, as the single path says
        s[S_PEAK_RATIO] = rs[RS_PEAK_RATIO]
        s[S_LOWEST] = rs[RS_LOWEST_Z]
        s[S_EXTREME_PITCH] = rs[RS_EXTREME_PITCH]
        if n > 0:
            s[S_Y:S_Y + N_STATE] = y_rec[n - 1]
        s[S_N] = t_rec[n - 1] if n > 0 else 0.0  # take-off time


@njit(cache=True)
def flight_shell(z, vz, pitch, rate, tf, half_len, half_thick, n_samples):
    """The ballistic flight's (eq. 14) lowest shell point over ``n_samples`` instants from
    take-off to landing (as np.linspace spaces them), and the pitch at landing."""
    step = tf / (n_samples - 1)
    low = np.inf
    th = pitch
    for k in range(n_samples):
        t = k * step if k < n_samples - 1 else tf
        th = pitch + rate * t
        zc = z + vz * t - 0.5 * GRAVITY * t ** 2
        c = math.cos(th)
        sn = math.sin(th)
        for bx in (-half_len, half_len):
            for bz in (-half_thick, half_thick):
                zz = zc - sn * bx + c * bz
                if zz < low:
                    low = zz
    return low, th


@dataclass
class BatchTiming:
    total_s: float = 0.0
    kernel_s: float = 0.0

    @property
    def outside_kernel_share(self) -> float:
        return 0.0 if self.total_s == 0 else (self.total_s - self.kernel_s) / self.total_s


LAST_TIMING = BatchTiming()
"""Wall time of the last :func:`simulate_batch` call and the part spent in the kernel."""


@njit(cache=True)
def touchdown_batch(Cs, es, y0s, leg_rates, mode0s, xrefs, warms, bad, impulses, lost):
    """Every leap's touch-down (leg angles, rolling constants, contact modes, impact) in one
    call; ``bad[j]`` the leg out of reach (-1: none), whose leap then has no leg in contact;
    ``lost[j]`` the impact's energy (-1: no consistent impact, no contact either)."""
    for j in range(Cs.shape[0]):
        y = y0s[j]
        bad[j] = touchdown_legs_kernel(Cs[j], es[j], y[Z], y[PITCH], y[X], warms[j], xrefs[j])
        if bad[j] >= 0:
            mode0s[j, :, :] = 0.0  # no contact: the kernel returns at once
            continue
        lost[j] = touchdown_modes_kernel(Cs[j], y, leg_rates[j], xrefs[j], warms[j],
                                         mode0s[j], impulses[j])
        if lost[j] < 0.0:
            mode0s[j, :, :] = 0.0


def _pack(specs: list[LeapSpec]):
    n = len(specs)
    Cs, es, y0s = None, np.zeros(n), np.zeros((n, N_STATE))
    leg_rates = np.full(n, np.nan)
    cache: dict = {}
    for j, sp in enumerate(specs):
        check_mode(sp.mode)
        if sp.step not in (1, 2):
            raise HexleapError(f"step = {sp.step} must be 1 or 2")
        key = (id(sp.params), sp.step, sp.voltage, sp.mode)
        c = cache.get(key)
        if c is None:
            if sp.voltage is not None and not (0.0 <= sp.voltage <= sp.params.motor.voltage):
                raise HexleapError(f"voltage = {sp.voltage} V must be within 0 .. "
                                   f"{sp.params.motor.voltage} V (the supply)")
            c = ModelConstants(sp.params, sp.step, sp.voltage, sp.mode).array()
            cache[key] = c
        if Cs is None:
            Cs = np.zeros((n, c.size))
        Cs[j] = c
        es[j] = sp.params.hip_to_centre
        td = sp.touchdown
        y0s[j, X], y0s[j, Z], y0s[j, PITCH] = td.x, td.z, td.pitch
        y0s[j, VX], y0s[j, VZ], y0s[j, PITCH_RATE] = td.vx, td.vz, td.pitch_rate
        if td.leg_rate is not None:
            leg_rates[j] = td.leg_rate
    mode0s = np.zeros((n, 3, N_MODE))
    xrefs, warms = np.zeros((n, 3)), np.zeros((n, 3, 2))
    bad = np.zeros(n, dtype=np.int64)
    impulses, lost = np.zeros((n, 3)), np.zeros(n)
    touchdown_batch(Cs, es, y0s, leg_rates, mode0s, xrefs, warms, bad, impulses, lost)
    errors: list[str | None] = [None] * n
    for j in np.flatnonzero(bad >= 0):
        errors[j] = touchdown_reach_error(specs[j].params, specs[j].touchdown, int(bad[j]))
    for j in np.flatnonzero((bad < 0) & (lost < 0.0)):
        errors[j] = f"touch-down {specs[j].touchdown}: {NO_CONSISTENT_IMPACT}"
    return Cs, y0s, mode0s, xrefs, warms, errors, lost


def simulate_batch(specs: list[LeapSpec], *, h: float = DEFAULT_STEP,
                   t_max: float = STANCE_TIME_LIMIT) -> list[LeapSummary]:
    """Run every leap of ``specs`` in one compiled call. A touch-down out of the legs' reach
    gives a summary that is not ok, with the reason (no exception)."""
    if not specs:
        return []
    t0 = time.perf_counter()
    Cs, y0s, mode0s, xrefs, warms, errors, lost = _pack(specs)
    p0 = specs[0].params
    nmax = int(t_max / h) + 4096
    t_rec, y_rec = np.zeros(nmax), np.zeros((nmax, N_STATE))
    leg_rec = np.zeros((nmax, 3, N_OUT))
    summary = np.zeros((len(specs), N_SUMMARY))
    t1 = time.perf_counter()
    run_batch(Cs, y0s, mode0s, xrefs, warms, p0.body.length / 2, p0.body.thickness / 2, h,
              t_max, t_rec, y_rec, leg_rec, summary)
    t2 = time.perf_counter()
    out = [_finish(sp, Cs[j], summary[j], errors[j], t_max) for j, sp in enumerate(specs)]
    for j, res in enumerate(out):
        res.touchdown_impact_j = float(lost[j]) if res.in_reach else math.nan
    LAST_TIMING.total_s = time.perf_counter() - t0
    LAST_TIMING.kernel_s = t2 - t1
    return out


def _legs(v) -> dict[str, float]:
    return {name: float(x) for name, x in zip(LEG_NAMES, v)}


def _finish(sp: LeapSpec, C, s, error, t_max) -> LeapSummary:
    nan = math.nan
    lo = s[S_LIFTOFF:S_LIFTOFF + 3]
    toe = s[S_TOE:S_TOE + 3]
    res = LeapSummary(
        ok=False, reason=error or "", mode=sp.mode, touchdown=sp.touchdown,
        liftoff_s={k: (v if v >= 0 else nan) for k, v in _legs(lo).items()},
        on_toe_s={k: (v if v >= 0 else nan) for k, v in _legs(toe).items()},
        slip_time_s=_legs(s[S_SLIP_T:S_SLIP_T + 3]), jam_time_s=_legs(s[S_JAM_T:S_JAM_T + 3]),
        friction_work_j=_legs(s[S_Y + FRICTION_WORK:S_Y + FRICTION_WORK + 3]),
        peak_current_a=_legs(s[S_PEAK_TAU:S_PEAK_TAU + 3] / C[K_TORQUE_PER_AMP]),
        peak_friction_ratio=float(s[S_PEAK_RATIO]), lowest_body_z=float(s[S_LOWEST]))
    if error:
        res.lowest_body_z = nan  # no stance: the touch-down is out of the legs' reach
        res.in_reach = False
        return res
    y = s[S_Y:S_Y + N_STATE]
    t_to = float(s[S_N])
    reason = stance_failure(int(s[S_STATUS]), int(s[S_LEG]), lo, t_max, t_to)
    if reason:
        res.reason = reason
        return res
    for key, value in ballistic_flight(y, t_to, sp.touchdown).items():
        setattr(res, key, value)
    if res.reason:
        return res
    # the flight's lowest shell point and largest |pitch| (eq. 14, sampled)
    low, th_land = flight_shell(y[Z], y[VZ], y[PITCH], y[PITCH_RATE], res.flight_time,
                                sp.params.body.length / 2, sp.params.body.thickness / 2,
                                FLIGHT_SAMPLES)
    res.lowest_body_z = min(res.lowest_body_z, float(low))
    # stance and flight (linear in time: its extremes are take-off and landing), as the
    # single path checks them
    extreme = max((float(s[S_EXTREME_PITCH]), float(y[PITCH]), float(th_land)), key=abs)
    if abs(extreme) >= math.pi / 2:
        res.reason = f"the body turns over (pitch reaches {math.degrees(extreme):.0f} deg)"
        return res
    if res.lowest_body_z < 0.0:
        res.reason = f"the body hits the ground (its shell reaches z = {res.lowest_body_z:.4f} m)"
        return res
    res.ok = True
    return res


__all__ = ["LeapSpec", "LeapSummary", "simulate_batch", "LAST_TIMING"]
