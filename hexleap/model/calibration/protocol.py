"""The two-step protocol the calibration targets are measured on, and what it observes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexleap.config_tables import check_fields, setting
from hexleap.errors import HexleapError
from hexleap.model.leap_batch import LeapSpec, simulate_batch
from hexleap.model.stance_dynamics import MODES
from hexleap.model.stance_integrator import STANCE_TIME_LIMIT
from hexleap.model.touchdown import MAX_PITCH_DEG, touchdown_state
from hexleap.model.two_step import (
    SECOND_PITCH_DEG,
    SECOND_Z0,
    hurdle_clearance,
    second_touchdown_state,
)
from hexleap.params import RobotParams

T_MAX = STANCE_TIME_LIMIT
"""Stance time limit during calibration [s]: the same as everywhere else."""

OBSERVABLES = {
    "first_liftoff_hind": "first step: hind (last) lift-off time [s]",
    "first_step_distance": "first step: touch-down to landing [m] (paper P_A->P_C 0.43)",
    "first_apex_rise": "first step: flight apex above the touch-down COM height [m]",
    "first_landing_pitch_deg": "first step: pitch at landing = second step's start [deg]",
    "first_speedup": "first step: take-off minus touch-down forward speed [m/s]",
    "first_pitch_rate_deg_s": "first step: pitch rate at take-off [deg/s] (< 0: head-up)",
    "first_pitch_rate_max_deg_s": "first step: largest take-off pitch rate over the touch-down "
                                  "height sweep [deg/s] (< 0: head-up from every height)",
    "voltage_pitch_gap_deg_s": "first step: pitch rate at low voltage minus at full [deg/s]",
    "voltage_distance_gap": "first step: step distance at full minus at low voltage [m]",
    "second_liftoff_front": "second step: front lift-off [s] (paper 0.037)",
    "second_liftoff_middle": "second step: middle lift-off [s] (paper 0.055)",
    "second_liftoff_hind": "second step: hind lift-off [s] (paper 0.067)",
    "second_step_distance": "second step: touch-down to landing [m] (paper P_C->P_E 0.74)",
    "second_apex_rise": "second step: flight apex above the touch-down COM height [m]",
    "second_landing_pitch_deg": "second step: landing pitch [deg] (paper: near level)",
    "second_speedup": "second step: take-off minus touch-down forward speed [m/s]",
    "landing_span_pitch_deg": "second step: landing-pitch change over the pitch sweep [deg] "
                              "(leaps whose legs all roll; a toe vault does not count)",
    "landing_span_height_deg": "second step: landing-pitch change over the height sweep [deg] "
                               "(likewise)",
    "peak_friction_ratio": "largest |f/N| any leap needs over the whole contact",
    "jam_time_s": "time legs roll on |f| > mu N because sliding is inconsistent (both steps, "
                  "all legs) [s]",
    "second_hurdle_clearance": "second flight: lowest point of the body and tucked legs "
                               "above a 0.095 m hurdle at the flight's best instant [m]",
}


@dataclass(frozen=True)
class Protocol:
    """The two-step leap the targets are measured on; the first touch-down height is the
    parameter set's ``[running] touchdown_height``."""

    second_z0: float = setting(SECOND_Z0, "Second step's touch-down COM height.", unit="m",
                               lo=0.0, lo_open=True)
    second_pitch_deg: float = setting(SECOND_PITCH_DEG, "Second step's touch-down pitch.",
                                      unit="deg", lo=-MAX_PITCH_DEG, hi=MAX_PITCH_DEG,
                                      lo_open=True, hi_open=True)
    low_voltage: float = setting(18.0, "The low motor voltage of the voltage gap targets.",
                                 unit="V", lo=0.0, lo_open=True)
    first_height_sweep: tuple[float, float] = setting(
        (0.09, 0.12), "First touch-down heights swept (first_pitch_rate_max_deg_s).",
        unit="m", lo=0.0, lo_open=True)
    pitch_sweep_deg: tuple[float, float] = setting(
        (-7.0, -12.0), "Second touch-down pitches swept (landing_span_pitch_deg).", unit="deg",
        lo=-MAX_PITCH_DEG, hi=MAX_PITCH_DEG, lo_open=True, hi_open=True)
    height_sweep: tuple[float, float] = setting(
        (0.085, 0.105), "Second touch-down heights swept (landing_span_height_deg).",
        unit="m", lo=0.0, lo_open=True)
    mode: str = setting("physical", "Model mode.", choices=MODES)

    def __post_init__(self):
        check_fields(self, "protocol")


def _rolling_leap(r) -> bool:
    """A clean leap in which no leg reached its toe."""
    return r is not None and r.ok and not any(math.isfinite(v) for v in r.on_toe_s.values())


def observe(p: RobotParams, prot: Protocol = Protocol()) -> dict[str, float]:
    """Run the two-step protocol (:mod:`hexleap.model.two_step`) for ``p`` in ``prot.mode``,
    by two batch calls (first steps, then second steps); NaN for what a non-clean leap
    cannot give. Sweeps vary the first touch-down height and the second step's pitch and
    height."""

    nan = float("nan")
    obs = {k: nan for k in OBSERVABLES}
    r = p.running
    vx0, z1 = r.forward_speed, r.touchdown_height

    def first(z, voltage=None):
        return LeapSpec(p, touchdown_state(z, 0.0, vx0, r.vertical_speed), 1, voltage,
                        prot.mode)

    try:
        specs = [first(z1), first(z1, prot.low_voltage)] + [first(z) for z in
                                                             prot.first_height_sweep]
    except HexleapError:
        return obs
    r1, low, *sweep = simulate_batch(specs, t_max=T_MAX)
    ratios, jam = [], 0.0
    if r1.takeoff:
        obs["first_pitch_rate_deg_s"] = r1.takeoff["pitch_rate_deg_s"]
        obs["first_speedup"] = r1.takeoff["vx"] - vx0
        obs["first_liftoff_hind"] = r1.liftoff_s["hind"]
        ratios.append(r1.peak_friction_ratio)
        jam += sum(r1.jam_time_s.values())
    if not r1.ok:
        return obs
    obs["first_step_distance"] = r1.step_distance
    obs["first_apex_rise"] = r1.apex_z - z1
    obs["first_landing_pitch_deg"] = r1.landing_pitch_deg
    if low.ok:
        obs["voltage_pitch_gap_deg_s"] = (low.takeoff["pitch_rate_deg_s"]
                                          - r1.takeoff["pitch_rate_deg_s"])
        obs["voltage_distance_gap"] = r1.step_distance - low.step_distance
    rates = [rz.takeoff["pitch_rate_deg_s"] if rz.takeoff else nan for rz in sweep]
    rates.append(r1.takeoff["pitch_rate_deg_s"])
    obs["first_pitch_rate_max_deg_s"] = nan if any(math.isnan(x) for x in rates) else max(rates)
    vx1 = r1.takeoff["vx"]
    cases = [(prot.second_z0, prot.second_pitch_deg)]
    cases += [(prot.second_z0, a) for a in prot.pitch_sweep_deg]
    cases += [(z, prot.second_pitch_deg) for z in prot.height_sweep]
    specs2 = []
    for z, a in cases:
        try:
            touchdown_state(z, a, 0.0, 0.0)
            specs2.append(LeapSpec(p, second_touchdown_state(r1, z, a), 2, None, prot.mode))
        except HexleapError:
            return obs
    r2, lp0, lp1, lh0, lh1 = simulate_batch(specs2, t_max=T_MAX)
    if r2.takeoff:
        for leg in ("front", "middle", "hind"):
            obs[f"second_liftoff_{leg}"] = r2.liftoff_s[leg]
        obs["second_speedup"] = r2.takeoff["vx"] - vx1
        ratios.append(r2.peak_friction_ratio)
        jam += sum(r2.jam_time_s.values())
        obs["jam_time_s"] = jam
    if r2.ok:
        obs["second_step_distance"] = r2.step_distance
        obs["second_apex_rise"] = r2.apex_z - prot.second_z0
        obs["second_landing_pitch_deg"] = r2.landing_pitch_deg
        obs["second_hurdle_clearance"] = hurdle_clearance(p, r2.takeoff)
        # the sweeps count only leaps whose legs all roll: a leg that rolls onto its toe and
        # vaults is another regime, and a jump into it is not the smooth dependence of
        # Figs. 4 and 6.
        if _rolling_leap(lp0) and _rolling_leap(lp1):
            obs["landing_span_pitch_deg"] = abs(lp0.landing_pitch_deg - lp1.landing_pitch_deg)
        if _rolling_leap(lh0) and _rolling_leap(lh1):
            obs["landing_span_height_deg"] = abs(lh0.landing_pitch_deg - lh1.landing_pitch_deg)
    finite = [x for x in ratios if math.isfinite(x)]
    if finite:
        obs["peak_friction_ratio"] = max(finite)
    return obs
