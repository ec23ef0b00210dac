"""Legs that touch down at a given rate (``leg_rate``) and slide at once: the
lift-off rule at N = 0 with the spring at rest, and where sliding cannot start."""

from pathlib import Path

import numpy as np
import pytest

from hexleap.model.leap import simulate_leap
from hexleap.model.touchdown import touchdown_legs, touchdown_modes, touchdown_state
from hexleap.model.reference import reference_leap
from hexleap.model.stance_dynamics import (LEG_NAMES, MODE_SLIP, N_OUT, N_STATE, OUT_DELTA,
                                           OUT_N, OUT_NRISE, OUT_SLIP, ModelConstants,
                                           hip_state, stance_rhs)
from hexleap.params import load_params

REFIT = Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml"
"""The rolling-touch-down refit (tests/data): the touch-down these tests study is its second one."""
P = load_params(REFIT)
SECOND = dict(z0=0.095, pitch_deg=-10.0, vx=1.3009685291940674, vz=-1.0899084583379335,
              pitch_rate_deg_s=-50.592497830047904)
"""The refit's chained second-step touch-down (``hexleap model two-step``): every hip moving
down at 0.96..1.26 m/s."""
LOW_MU = P.with_overrides({"ground": {"friction": 0.1}})
"""mu below every leg's |(C - S)_x / (C - S)_z| at that touch-down (0.11, 0.35, 0.78 front to
hind): sliding with the hip coming down loads each spring, N rises."""


def _at_touchdown(params, td, step=2):
    C = ModelConstants(params, legs_per_model_leg=step).array()
    warm, xref = touchdown_legs(params, td)
    y = td.array()
    mode, _ = touchdown_modes(C, td, y, xref, warm)
    out = np.zeros((3, N_OUT))
    stance_rhs(C, y, mode, xref, warm.copy(), out, np.zeros(N_STATE))
    return C, y, mode, out


def test_a_leg_touching_down_sliding_with_its_hip_coming_down_stays_on_the_ground():
    """At touch-down the spring is at rest, so a sliding leg's N = K delta / lever is zero
    (to round-off, of either sign) and rising. It is in contact: N > 0 after the first step
    until it lifts off. (Before the fix the legs whose round-off N was negative, hind and
    middle here, left at t = 0 and the body fell through.)"""
    td = touchdown_state(**SECOND, leg_rate=0.0)
    C, y, mode, out = _at_touchdown(LOW_MU, td)
    assert np.all(mode[:, MODE_SLIP] != 0.0)
    for i in range(3):
        assert hip_state(C, y, i)[3] < -0.5            # the hip comes down
        assert abs(out[i, OUT_DELTA]) < 1e-12 and abs(out[i, OUT_N]) < 1e-9
        assert out[i, OUT_NRISE] > 1e3                 # dN/dt > 0 [N/s]
    assert np.any(out[:, OUT_N] < 0.0)                 # the case that used to leave at t = 0
    res = simulate_leap(LOW_MU, td, step=2)
    for i, leg in enumerate(LEG_NAMES):
        lo = res.liftoff_s[leg]
        assert lo > 0.01, leg
        inside = (res.t > 0.0) & (res.t < lo)
        assert inside.sum() > 20 and np.all(res.legs[inside, i, OUT_N] > 0.0), leg
        assert res.slip_time_s[leg] > 0.01


def test_the_touchdown_sliding_leap_balances_its_energy_and_agrees_with_the_reference():
    td = touchdown_state(**SECOND, leg_rate=0.0)
    fast = simulate_leap(LOW_MU, td, step=2, h=5e-5)
    ref = reference_leap(LOW_MU, td, step=2)
    assert sum(fast.friction_work_j.values()) > 1.0
    for res in (fast, ref):
        eb = res.summary()["energy_balance"]
        assert eb["consistent"] is True and abs(eb["unexplained_j"]) < 1e-5
    for leg in LEG_NAMES:
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-6)
        assert fast.slip_time_s[leg] == pytest.approx(ref.slip_time_s[leg], abs=1e-7)
        assert fast.friction_work_j[leg] == pytest.approx(ref.friction_work_j[leg], rel=1e-6)
    for key in ("x", "z", "vx", "vz", "pitch_deg", "pitch_rate_deg_s"):
        assert fast.takeoff[key] == pytest.approx(ref.takeoff[key], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("leg_rate", [0.0, 10.0, 20.0])
def test_at_mu_1_the_refit_second_step_meets_the_ground_with_an_impact(leg_rate):
    """On the refit (mu = 1) every leg's strut C -> S lies inside the friction cone
    (|(C - S)_x / (C - S)_z| = 0.11, 0.35, 0.78 < mu): sliding in would unload each spring
    (N falls from 0, a Painleve-type inconsistency of the massless arc), so the legs meet the
    ground with the plastic impact of hexleap.model.touchdown_impact instead: every leg takes
    an impulse and rolls, and the stance that follows presses, balances its energy and
    agrees with the reference (before the impact law every leg left at touch-down)."""
    td = touchdown_state(**SECOND, leg_rate=leg_rate)
    C, y, mode, out = _at_touchdown(P, td)
    assert np.all(mode[:, MODE_SLIP] == 0.0)
    fast = simulate_leap(P, td, step=2)
    ref = reference_leap(P, td, step=2)
    for res in (fast, ref):
        imp = res.touchdown_impact
        assert imp["energy_lost_j"] > 1.0
        assert all(v > 0.1 for v in imp["impulse_ns"].values())
        assert all(v > 5e-3 for v in res.liftoff_s.values())
        eb = res.energy_balance()
        assert eb["consistent"] is True, eb
    for leg in LEG_NAMES:
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-5)


def test_at_a_re_stick_where_rolling_would_lift_the_leg_the_slip_reverses():
    """mu = 0.1 on the refit's second touch-down: 25 ms in, the middle leg's slip speed
    crosses zero while it presses with ~400 N. Rolling there gives N < 0 (the massless arc's
    rolling statics differ from its sliding ones), and leaving would drop its loaded spring;
    Coulomb's other option, sliding the other way, presses and is consistent, so the leg
    slides on: N stays positive through the reversal, the slip sign flips, and the whole
    stance balances its energy."""
    res = simulate_leap(LOW_MU, touchdown_state(**SECOND, leg_rate=0.0), step=2)
    i = LEG_NAMES.index("middle")
    slip = res.legs[:, i, OUT_SLIP]
    flips = np.flatnonzero(slip[1:] * slip[:-1] < 0.0)
    assert len(flips) >= 1
    k = flips[0]
    assert 0.02 < res.t[k] < res.liftoff_s["middle"] - 0.005
    assert res.legs[k, i, OUT_N] > 100.0 and res.legs[k + 1, i, OUT_N] > 100.0
    inside = (res.t > 0.0) & (res.t < res.liftoff_s["middle"])
    assert np.all(res.legs[inside, i, OUT_N] > 0.0)
    assert res.energy_balance()["consistent"]
