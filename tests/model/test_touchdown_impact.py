"""The physical mode's touch-down impact (hexleap.model.touchdown_impact), checked against
the mechanics it stands for, computed here independently of the kernel's own rows:

* Kelvin's theorem: a plastic impact takes out exactly 1/2 dq^T M dq, and never adds energy;
* each leg's impulse acts along its strut from the contact C to the spring pivot S
  (the massless arc passes no moment) and pushes (>= 0): the body's linear momentum changes
  by sum lambda_i n_i, and the angular momentum about the origin by the moments of those
  impulses taken at the contacts;
* after it, a leg that took an impulse rolls: its pivot moves across its strut only; a
  leg without one does not move into the ground along its strut;
* legs that arrive turning as rolling needs take no impulse at all.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hexleap.model.leap_batch import LeapSpec, simulate_batch
from hexleap.model.leap import simulate_leap
from hexleap.model.touchdown import touchdown_legs, touchdown_modes, touchdown_state
from hexleap.model.leg import LegGeometry, rotate
from hexleap.model.motor import leg_inertia_about_hip, reflected_rotor_inertia
from hexleap.model.reference import reference_leap
from hexleap.model.stance_dynamics import (LEG_NAMES, LEG_RATE, N_OUT, N_STATE, PITCH_RATE,
                                           VX, VZ, ModelConstants, stance_rhs)
from hexleap.model.touchdown_impact import touchdown_impact
from hexleap.model.two_step import first_step, second_touchdown_state
from hexleap.params import load_params

REFIT = load_params(Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml")
"""The rolling-touch-down refit (tests/data): its chained second touch-down has the hind hip near
its kinematic singularity, the case the impact is for."""
STEP = 2


def _second_touchdown(params, leg_rate):
    return second_touchdown_state(first_step(params), leg_rate=leg_rate)


def _before_and_after(params, td, step=STEP):
    """(pre-impact y, post-impact y, impulses, energy lost, leg angles) at touch-down ``td``."""
    C = ModelConstants(params, legs_per_model_leg=step).array()
    warm, xref = touchdown_legs(params, td)
    y = td.array()
    out = np.zeros((3, N_OUT))
    mode = np.zeros((3, 5))
    mode[:, 0] = 1.0
    stance_rhs(C, y, mode, xref, warm.copy(), out, np.zeros(N_STATE))
    before = y.copy()
    for i in range(3):
        before[LEG_RATE + i] = y[PITCH_RATE] + td.leg_rate
    after = before.copy()
    impulse = np.zeros(3)
    lost = touchdown_impact(C, after, out, impulse)
    return before, after, impulse, lost, warm[:, 0].copy()


def _kinetic(params, y, n_legs):
    """1/2 m v^2 + 1/2 I w^2 + per model leg 1/2 J_l b^2 + 1/2 J_m (b - w)^2 (n real legs)."""
    m, inertia = params.body.mass, params.body.pitch_inertia
    jl, jm = n_legs * leg_inertia_about_hip(params), n_legs * reflected_rotor_inertia(params)
    w = y[PITCH_RATE]
    e = 0.5 * m * (y[VX] ** 2 + y[VZ] ** 2) + 0.5 * inertia * w ** 2
    for i in range(3):
        b = y[LEG_RATE + i]
        e += 0.5 * jl * b ** 2 + 0.5 * jm * (b - w) ** 2
    return e


def _struts(params, td, betas):
    """Per leg: hip offset from the COM, pivot S - hip, unit strut n = (S - C)/|S - C| and
    the contact C (world), from the leg geometry (spring at rest: the arc turns with beta,
    the contact below the arc centre on the ground)."""
    geom = LegGeometry.from_params(params)
    lh, lc = params.body.hip_spacing, params.body.com_ahead_of_mid_hip
    rows = []
    for i, bx in enumerate((-lh - lc, -lc, lh - lc)):
        hip = np.array(rotate(td.pitch, bx, params.body.com_below_hips))
        s_h = np.array(rotate(betas[i], *geom.spring_point))
        o_h = np.array(rotate(betas[i], 0.0, -geom.hip_to_centre))
        world_hip = np.array([td.x, td.z]) + hip
        contact = world_hip + o_h + np.array([0.0, -geom.radius])
        strut = world_hip + s_h - contact
        rows.append((hip, s_h, strut / np.linalg.norm(strut), contact))
    return rows


def _pivot_velocity(y, i, row):
    """v_S = v + w (r_z, -r_x) for the hip offset r, plus beta_dot the same for S - H (a
    positive angle turns an offset r at the velocity (r_z, -r_x) per rad/s)."""
    hip, s_h, _, _ = row
    return (np.array([y[VX], y[VZ]]) + y[PITCH_RATE] * np.array([hip[1], -hip[0]])
            + y[LEG_RATE + i] * np.array([s_h[1], -s_h[0]]))


@pytest.mark.parametrize("params,leg_rate", [(REFIT, 0.0), (REFIT, 20.0), (REFIT, -20.0),
                                             ("default", 0.0), ("refit", 0.0)])
def test_the_impact_obeys_kelvin_and_the_impulse_momentum_laws(params, leg_rate):
    if params == "default":
        params = load_params()
    elif params == "refit":
        params = load_params(Path(__file__).resolve().parents[2] / "experiments" / "params"
                             / "refit_physical.toml")
    td = _second_touchdown(params, leg_rate)
    before, after, lam, lost, betas = _before_and_after(params, td)
    assert np.any(lam > 0.0) and np.all(lam >= 0.0)
    # Kelvin: the loss is 1/2 dq^T M dq = T(before) - T(after) > 0 for a plastic impact
    loss = _kinetic(params, before, STEP) - _kinetic(params, after, STEP)
    assert lost == pytest.approx(loss, rel=1e-9) and lost > 0.0
    rows = _struts(params, td, betas)
    impulse = sum(lam[i] * rows[i][2] for i in range(3))
    m = params.body.mass
    assert m * (after[VX] - before[VX]) == pytest.approx(impulse[0], rel=1e-9, abs=1e-12)
    assert m * (after[VZ] - before[VZ]) == pytest.approx(impulse[1], rel=1e-9, abs=1e-12)

    # angular momentum about the origin, in the pitch sign (head-down positive): body
    # m (vx z - vz x) + I w, each leg J_l beta_dot (the rotors' terms cancel); the impulse
    # lambda n at C has the moment lambda (n_x C_z - n_z C_x)
    def ang(y):
        jl = STEP * leg_inertia_about_hip(params)
        return (m * (y[VX] * td.z - y[VZ] * td.x) + params.body.pitch_inertia * y[PITCH_RATE]
                + jl * sum(y[LEG_RATE + i] for i in range(3)))
    moment = sum(lam[i] * (rows[i][2][0] * rows[i][3][1] - rows[i][2][1] * rows[i][3][0])
                 for i in range(3))
    assert ang(after) - ang(before) == pytest.approx(moment, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("leg_rate", [0.0, 20.0])
def test_after_the_impact_struck_legs_roll_and_the_others_do_not_press_in(leg_rate):
    td = _second_touchdown(REFIT, leg_rate)
    before, after, lam, _, betas = _before_and_after(REFIT, td)
    for i, row in enumerate(_struts(REFIT, td, betas)):
        assert abs(row[3][1]) < 1e-9                     # the contact is on the ground
        speed = float(row[2] @ _pivot_velocity(after, i, row))
        if lam[i] > 0.0:
            assert abs(speed) < 1e-9, LEG_NAMES[i]
            assert float(row[2] @ _pivot_velocity(before, i, row)) < 0.0  # it approached
        else:
            assert speed > -1e-9, LEG_NAMES[i]
    # the stance starts from the impact's state: its rolling legs' rates are the impact's
    C = ModelConstants(REFIT, legs_per_model_leg=STEP).array()
    warm, xref = touchdown_legs(REFIT, td)
    y = td.array()
    mode, impact = touchdown_modes(C, td, y, xref, warm)
    for i in range(3):
        if lam[i] > 0.0:
            assert y[LEG_RATE + i] == pytest.approx(after[LEG_RATE + i], rel=1e-9, abs=1e-9)
    assert impact["energy_lost_j"] == pytest.approx(_kinetic(REFIT, before, STEP)
                                                    - _kinetic(REFIT, after, STEP), rel=1e-9)


def test_legs_arriving_at_their_rolling_rates_take_no_impulse():
    td = _second_touchdown(REFIT, None)
    C = ModelConstants(REFIT, legs_per_model_leg=STEP).array()
    warm, xref = touchdown_legs(REFIT, td)
    y = td.array()
    mode, impact = touchdown_modes(C, td, y, xref, warm)   # rates as rolling needs
    out = np.zeros((3, N_OUT))
    stance_rhs(C, y, mode, xref, warm.copy(), out, np.zeros(N_STATE))
    y2 = y.copy()
    impulse = np.ones(3)
    assert touchdown_impact(C, y2, out, impulse) == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.abs(impulse) < 1e-9)
    assert np.allclose(y2, y, rtol=0, atol=1e-9)
    assert impact["energy_lost_j"] == 0.0


def test_a_strut_outside_the_friction_cone_takes_no_impulse():
    """mu = 0.1 is below every leg's |n_x / n_z| at the refit's second touch-down: no leg
    can stick, so none takes an impulse (they slide in on their springs)."""
    low = REFIT.with_overrides({"ground": {"friction": 0.1}})
    _, _, lam, lost, _ = _before_and_after(low, _second_touchdown(low, 0.0))
    assert np.all(lam == 0.0) and lost == 0.0
    mid = REFIT.with_overrides({"ground": {"friction": 0.5}})   # between 0.35 and 0.78
    _, _, lam, _, _ = _before_and_after(mid, _second_touchdown(mid, 0.0))
    assert lam[0] == 0.0 and lam[1] + lam[2] > 0.0   # the hind strut leans most: outside


def test_the_refit_second_step_is_physics_with_the_impact():
    """The touch-down the planner gives (legs placed, held still relative to the body): the
    impact replaces the energy that the implied rolling rate put into the hind rotor (667 J
    vanishing within 0.4 ms on this set), and the whole stance balances its energy; the
    single, batch and reference paths agree."""
    td = _second_touchdown(REFIT, 0.0)
    implied = simulate_leap(REFIT, _second_touchdown(REFIT, None), step=STEP)
    assert not implied.energy_balance()["consistent"]           # the transient it replaces
    fast = simulate_leap(REFIT, td, step=STEP)
    assert fast.ok and fast.energy_balance()["consistent"]
    assert fast.touchdown_impact["energy_lost_j"] > 0.0
    batch = simulate_batch([LeapSpec(REFIT, td, STEP)])[0]
    assert batch.touchdown_impact_j == fast.touchdown_impact["energy_lost_j"]
    for leg in LEG_NAMES:
        assert batch.liftoff_s[leg] == fast.liftoff_s[leg]
    ref = reference_leap(REFIT, td, step=STEP)
    assert ref.touchdown_impact == fast.touchdown_impact
    for leg in LEG_NAMES:
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-6)
    for key in ("vx", "vz"):
        assert fast.takeoff[key] == pytest.approx(ref.takeoff[key], rel=1e-6)
    # a small rate (-4 deg/s, the difference of large ones): 1e-6 rad/s
    assert fast.takeoff["pitch_rate_deg_s"] == pytest.approx(ref.takeoff["pitch_rate_deg_s"],
                                                             abs=math.degrees(1e-6))
    assert math.isfinite(fast.landing_pitch_deg)


def test_over_random_touchdowns_the_impact_never_adds_energy_and_is_complementary():
    """300 touch-downs drawn over what leaps start from (COM 0.09-0.11 m, pitch -12..+5 deg,
    vx 0.3-1.5 m/s, vz -1.5..-0.2 m/s, pitch rate +-100 deg/s, leg rates -30..+60 rad/s,
    mu 0.3 and 1, both steps, three parameter sets): a consistent set of impacting legs is
    always found, it takes energy out (never puts it in), every impulse pushes, a struck leg's
    pivot stops approaching along its strut and no other leg approaches."""
    from hexleap.model.touchdown_impact import APPROACH_TOL
    rng = np.random.default_rng(7)
    sets = [REFIT, load_params(), load_params(Path(__file__).resolve().parents[2]
                                              / "experiments" / "params" / "refit_physical.toml")]
    done = 0
    for _ in range(300):
        p = sets[rng.integers(3)].with_overrides(
            {"ground": {"friction": float(rng.choice([0.3, 1.0]))}})
        step = int(rng.integers(1, 3))
        td = touchdown_state(rng.uniform(0.09, 0.11), rng.uniform(-12, 5), rng.uniform(0.3, 1.5),
                             rng.uniform(-1.5, -0.2), rng.uniform(-100, 100),
                             leg_rate=rng.uniform(-30, 60))
        try:
            before, after, lam, lost, betas = _before_and_after(p, td, step)
        except Exception:   # a hip out of reach: not a touch-down
            continue
        done += 1
        assert lost >= -1e-9 and np.all(lam >= 0.0)
        assert lost == pytest.approx(_kinetic(p, before, step) - _kinetic(p, after, step),
                                     abs=1e-9)
        for i, row in enumerate(_struts(p, td, betas)):
            speed = float(row[2] @ _pivot_velocity(after, i, row))
            if lam[i] > 0.0:
                assert abs(speed) < 1e-8
            elif abs(row[2][0]) <= p.ground.friction * row[2][1]:   # could have stuck
                assert speed > -APPROACH_TOL - 1e-9
    assert done > 200
