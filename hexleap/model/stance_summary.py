"""What a stance record adds up to, in one compiled pass shared by the single leap and the
batch (:func:`record_summary`): friction ratios, the body shell's lowest point, each leg's
sliding and jammed time, peak torque and first slip."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hexleap.model.leap_result import FRICTION_RATIO_MIN_LOAD, LeapResult
from hexleap.model.stance_dynamics import (
    FRICTION_WORK,
    K_FRICTION,
    K_TORQUE_PER_AMP,
    LEG_NAMES,
    OUT_F,
    OUT_JAM,
    OUT_N,
    OUT_SLIP,
    OUT_TAU,
    PITCH,
    Z,
)
from hexleap.params import RobotParams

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


def contact_summary(params: RobotParams, C: np.ndarray, res: LeapResult) -> float:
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
