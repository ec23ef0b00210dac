"""The three-leg model's leap: energy balance, exact flight, fast vs reference path, the
paper's qualitative trends, and bad input."""

import json
import math

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.model.energy_balance import ENERGY_BALANCE_TOL_J
from hexleap.model.leap import simulate_leap
from hexleap.model.touchdown import touchdown_state
from hexleap.model.reference import reference_leap
from hexleap.model.two_step import first_step, two_step_leap
from hexleap.model.stance_dynamics import (K_GEOM, K_SPRING, K_TAU0, K_DAMP, MOTOR_WORK,
                                           LEG_NAMES, OUT_BETADOT, OUT_DELTA, OUT_F, OUT_N, OUT_SLIP,
                                           OUT_SLIP_SPEED, OUT_TAU, ModelConstants,
                                           stance_energy)
from pathlib import Path

from hexleap.params import G, load_params

REFIT = Path(__file__).resolve().parents[2] / "experiments" / "params" / "refit_physical.toml"
P = load_params(REFIT)
S5 = load_params(Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml")
"""The rolling-touch-down refit, fitted with the implied touch-down (tests/data explains)."""
# Numerics and physics checks use the package default before calibration, whose leaps cover
# every phase (rolling, on the toe, lift-off) at these touch-downs; the trends of the paper are
# checked on the model refit to the paper's numbers (experiments/params/refit_physical.toml:
# the package default is the robot's set, whose leap is designed by search, docs/leap.md)
# through the two-step protocol.
PT = P.with_overrides({
    "body": {"hip_spacing": 0.17, "com_ahead_of_mid_hip": 0.01, "com_below_hips": 0.0},
    "leg": {"hip_offset": 0.0, "spring_stiffness": 4.2},
    "motor": {"back_emf_constant": 0.0234, "torque_constant": 0.0234, "gear_ratio": 33.0,
              "resistance": 2.32, "rotor_inertia": 1.13e-6, "current_limit": 15.0},
    "running": {"forward_speed": 1.2, "vertical_speed": -0.3}})
VX, VZ = PT.running.forward_speed, PT.running.vertical_speed
NOMINAL2 = dict(z0=0.095, pitch_deg=-10.0)


def _passive(params=None):
    """Motors off and no back-EMF: a purely conservative leg (spring + gravity)."""
    return params.with_overrides({"motor": {"resistance": 1e12}})


def _energy(C, res, k):
    """Kinetic (body, legs, rotors) + potential + spring energy at sample k."""
    return stance_energy(C, res.y[k], res.legs[k])


SLIDING = dict(params={"ground": {"friction": 0.4}}, step=1,
               td=dict(z0=0.095, pitch_deg=-12.0, vx=2.0, vz=-0.5, leg_rate=-10.0))
"""A touch-down whose legs arrive turning slower than rolling needs: the middle leg meets the
ground with an impact and rolls, the front slides in without one for 9 ms, sticks and rolls
until it leaves; the middle slides for its last 2 ms; the hind leaves at once (a leap that
sticks, slips and leaves, away from any arc limit)."""
SLIDING_LEG = 2
"""The leg that slides longest there (front)."""


@pytest.mark.parametrize("mode", ["paper", "physical"])
@pytest.mark.parametrize("step", [1, 2])
def test_energy_is_conserved_through_stance_with_motors_off(step, mode):
    """Motors off, no slip (paper: pure rolling; physical: friction at the parameter bound,
    where legs that would slide are rolling or jammed, both without slip): body, leg and
    rotor kinetic energy + gravity + springs stay constant until the first lift-off."""
    p = _passive(PT).with_overrides({"ground": {"friction": 3.0}})
    td = touchdown_state(0.10, -4.0, 0.9, -0.6, 20.0)
    res = simulate_leap(p, td, step=step, t_max=0.3, h=5e-5, mode=mode)
    C = ModelConstants(p, legs_per_model_leg=step, mode=mode).array()
    e0 = _energy(C, res, 0)
    first = np.nanmin(list(res.liftoff_s.values()) + [res.t[-1]])
    k = np.searchsorted(res.t, first) - 1
    assert k > 20  # the check really covers part of the stance
    for j in range(1, k + 1):
        assert _energy(C, res, j) == pytest.approx(e0, rel=1e-8)
    assert np.all(res.legs[:k, :, OUT_SLIP] == 0)
    assert abs(res.y[k, MOTOR_WORK]) < 1e-9  # and the motors did no work


@pytest.mark.parametrize("mode", ["paper", "physical"])
@pytest.mark.parametrize("step,z0,pitch", [(1, 0.11, 0.0), (2, 0.095, -10.0), (2, 0.095, -12.0)])
def test_motor_work_equals_mechanical_energy_gain(step, z0, pitch, mode):
    """Work-energy theorem with motors on: until the first lift-off the integrated motor
    power equals the change in kinetic (body, legs, rotors) + potential + spring energy."""
    td = touchdown_state(z0, pitch, VX, VZ)
    res = simulate_leap(PT, td, step=step, h=5e-5, mode=mode)
    C = ModelConstants(PT, legs_per_model_leg=step, mode=mode).array()
    first = np.nanmin(list(res.liftoff_s.values()))
    k = np.searchsorted(res.t, first) - 1
    assert res.y[k, MOTOR_WORK] > 0.5
    assert _energy(C, res, k) - _energy(C, res, 0) == pytest.approx(res.y[k, MOTOR_WORK],
                                                                   rel=1e-6)


def test_with_slip_the_energy_lost_is_the_friction_work():
    """Sliding legs dissipate mu N |v_slip|: over the whole stance from just after the
    touch-down impact, energy gained = motor work - friction work - the spring energy of
    the legs that left before the end (the massless rim drops it at lift-off; read here
    from the record just before each lift-off), and friction work > 0."""
    p = PT.with_overrides(SLIDING["params"])
    res = simulate_leap(p, touchdown_state(**SLIDING["td"]), step=SLIDING["step"], h=5e-5)
    C = ModelConstants(p, legs_per_model_leg=SLIDING["step"]).array()
    assert res.slip_time_s["front"] > 2e-3
    wf = sum(res.friction_work_j.values())
    assert wf > 1e-3 and all(v >= -1e-12 for v in res.friction_work_j.values())
    k = len(res.t) - 1
    dropped = 0.0
    for i, leg in enumerate(LEG_NAMES):
        lo = res.liftoff_s[leg]
        if lo < res.t[-1]:
            j = int(np.searchsorted(res.t, lo, side="right")) - 1
            dropped += 0.5 * C[K_SPRING] * res.legs[j, i, OUT_DELTA] ** 2
    gain = _energy(C, res, k) - _energy(C, res, 0)
    assert gain == pytest.approx(res.y[k, MOTOR_WORK] - wf - dropped,
                                 abs=1e-5 * (1 + abs(gain)))


def test_kinetic_friction_is_mu_n_against_the_slip():
    p = PT.with_overrides(SLIDING["params"])
    res = simulate_leap(p, touchdown_state(**SLIDING["td"]), step=SLIDING["step"])
    sl = res.legs[:, SLIDING_LEG, OUT_SLIP] != 0
    assert sl.sum() > 10
    f, n, vs = (res.legs[sl, SLIDING_LEG, c] for c in (OUT_F, OUT_N, OUT_SLIP_SPEED))
    assert np.abs(f) == pytest.approx(SLIDING["params"]["ground"]["friction"] * n, rel=1e-12)
    assert np.all(f * vs <= 1e-12)  # against the slip (round-off where N -> 0)


def test_current_limit_caps_the_motor_torque():
    """The driver clips |i| at I_max: no recorded torque exceeds k_t N_g E_g I_max per motor,
    and the limit is reached (the back-driven motor at touch-down wants more)."""
    from hexleap.model.motor import torque_limit
    res = simulate_leap(PT, touchdown_state(0.095, -10.0, VX, VZ), step=2)
    lim = 2 * torque_limit(PT)
    assert np.abs(res.legs[:, :, OUT_TAU]).max() <= lim * (1 + 1e-12)
    assert max(res.peak_current_a.values()) == pytest.approx(PT.motor.current_limit, rel=1e-9)
    paper = simulate_leap(PT, touchdown_state(0.095, -10.0, VX, VZ), step=2, mode="paper")
    assert max(paper.peak_current_a.values()) > PT.motor.current_limit


def test_flight_is_exactly_ballistic():
    res = simulate_leap(PT, touchdown_state(**NOMINAL2, vx=VX, vz=VZ), step=2, mode="paper")
    assert res.ok, res.reason
    to = res.takeoff
    t, y = res.flight(50)
    tt = t - t[0]
    assert y[:, 1] == pytest.approx(to["z"] + to["vz"] * tt - 0.5 * G * tt ** 2, abs=1e-12)
    assert y[:, 0] == pytest.approx(to["x"] + to["vx"] * tt, abs=1e-12)
    # landing: COM back at its touch-down height; apex from v^2 = 2 g h
    assert y[-1, 1] == pytest.approx(NOMINAL2["z0"], abs=1e-9)
    assert res.state.z[-1] == to["z"] and res.state.pitch_rate[-1] == pytest.approx(
        math.radians(to["pitch_rate_deg_s"]))
    assert res.apex_z == pytest.approx(to["z"] + to["vz"] ** 2 / (2 * G), rel=1e-12)
    assert res.step_distance == pytest.approx(to["x"] + res.flight_distance, rel=1e-12)


@pytest.mark.parametrize("step,z0,pitch,mode", [
    (1, 0.10, 0.0, "paper"), (2, 0.095, -10.0, "paper"), (2, 0.10, -8.0, "paper"),
    (2, 0.095, -10.5, "paper"), (1, 0.10, 0.0, "physical"), (2, 0.095, -10.0, "physical"),
    (2, 0.10, -8.0, "physical"), (2, 0.095, -12.0, "physical")])
def test_fast_path_agrees_with_tight_solve_ivp_reference(step, z0, pitch, mode):
    td = touchdown_state(z0, pitch, VX, VZ)
    fast = simulate_leap(PT, td, step=step, mode=mode)
    ref = reference_leap(PT, td, step=step, mode=mode)
    assert fast.ok and ref.ok
    for leg in ("front", "middle", "hind"):
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-6)
        assert fast.jam_time_s[leg] == pytest.approx(ref.jam_time_s[leg], abs=1e-7)
        assert fast.slip_time_s[leg] == pytest.approx(ref.slip_time_s[leg], abs=1e-7)
    for key in ("x", "z", "vx", "vz", "pitch_deg", "pitch_rate_deg_s"):
        assert fast.takeoff[key] == pytest.approx(ref.takeoff[key], rel=1e-6, abs=1e-9)
    assert fast.landing_pitch_deg == pytest.approx(ref.landing_pitch_deg, rel=1e-6)


def test_fast_path_agrees_with_reference_on_a_leap_that_sticks_slips_and_leaves():
    p = PT.with_overrides(SLIDING["params"])
    td = touchdown_state(**SLIDING["td"])
    fast = simulate_leap(p, td, step=SLIDING["step"])
    ref = reference_leap(p, td, step=SLIDING["step"])
    assert fast.slip_time_s["front"] > 2e-3 and fast.slip_time_s["middle"] > 1e-3
    for leg in ("front", "middle", "hind"):
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-6, abs=1e-9)
        assert fast.slip_time_s[leg] == pytest.approx(ref.slip_time_s[leg], abs=1e-7)
        # a few mJ: agreement to 1e-8 J
        assert fast.friction_work_j[leg] == pytest.approx(ref.friction_work_j[leg], abs=1e-8)
    assert fast.y[-1, :6] == pytest.approx(ref.y[-1, :6], rel=1e-6, abs=1e-9)


def test_a_leg_that_reaches_its_toe_pivots_on_it_and_still_lifts_off():
    """From -11 deg (paper mode) the hind leg rolls to the end of its half circle before it
    unloads: it then stands on its toe tip (pinned) and lifts off later. (This leap then
    lands nose-down: its shell reaches the ground, so it is not a clean leap.)"""
    res = simulate_leap(PT, touchdown_state(0.095, -11.0, VX, VZ), step=2, mode="paper")
    assert res.on_toe_s["hind"] < res.liftoff_s["hind"]
    assert "hits the ground" in res.reason
    k = np.searchsorted(res.t, res.on_toe_s["hind"])
    # standing on the toe, the contact rim angle (-gamma) stays at or past the toe
    assert np.all(-res.legs[k + 1:-1, 0, 6] <= 1e-9)


def test_standing_still_with_motors_off_is_an_equilibrium_only_near_the_static_sag():
    """Dropped onto its legs from rest with the motors off, the body neither takes off nor
    sinks through: it bounces on its springs (no leg lifts off within 0.15 s)."""
    p = _passive(PT)
    res = simulate_leap(p, touchdown_state(0.125, 0.0, 0.0, 0.0), step=1, t_max=0.15)
    assert not res.ok and "never lifted off" in res.reason
    z = res.y[:, 1]
    assert z.min() > 0.10 and z.max() <= 0.125 + 1e-9


def test_mirror_symmetry_of_a_level_leap_without_offsets():
    """With the COM midway between the outer hips and no pitch, the front and hind legs are
    mirror images only when the motors are off and the body has no forward speed. (Paper
    mode: with leg and rotor inertia all legs, turning the same way, push the body's pitch
    the same way, so the physical mode has no such symmetry.)"""
    p = _passive(PT.with_overrides({"body": {"com_ahead_of_mid_hip": 0.0,
                                             "com_below_hips": 0.0}}))
    res = simulate_leap(p, touchdown_state(0.12, 0.0, 0.0, -0.3), step=1, t_max=0.05,
                        mode="paper")
    assert np.abs(np.degrees(res.y[:, 2])).max() < 1e-9  # no pitching at all


def test_first_step_lands_head_up_from_every_height():
    """Paper, Sec. III / Fig. 3(c): whatever the initial COM height, the body pitches head-up
    (calibrated default, running touch-down speeds). From 0.09 m the calibrated body's shell
    grazes the ground (by 0.6 mm: not a clean leap), so cleanliness is asserted from 0.10 m."""
    r = P.running
    for z0 in (0.09, 0.10, 0.11, 0.12):
        res = simulate_leap(P, touchdown_state(z0, 0.0, r.forward_speed, r.vertical_speed),
                            step=1)
        assert res.ok or z0 < 0.10, res.reason
        assert res.takeoff, res.reason
        tf = (res.takeoff["vz"] + math.sqrt(res.takeoff["vz"] ** 2 + 2 * G * (
            res.takeoff["z"] - z0))) / G
        landing = res.takeoff["pitch_deg"] + res.takeoff["pitch_rate_deg_s"] * tf
        assert res.takeoff["pitch_rate_deg_s"] < 0 and landing < 0


@pytest.mark.xfail(strict=True, reason=(
    "the shipped refit (gear 14) runs its first step at the 15 A limit through the whole "
    "stance at 20 and 24 V alike (-18.4 deg/s, 0.177 m at both; 12 and 16 V: -11.3, -14.8 "
    "deg/s, 0.135, 0.160 m): the trend holds up to 20 V and saturates above; "
    "docs/calibration/calibration.md"))
def test_less_voltage_gives_less_pitch_up_and_a_shorter_step():
    """Paper, Fig. 3(f)-(g), on the refit's first step."""
    rs = [first_step(P, voltage=v) for v in (16.0, 20.0, 24.0)]
    assert all(r.ok for r in rs)
    pitch = [r.takeoff["pitch_rate_deg_s"] for r in rs]
    dist = [r.step_distance for r in rs]
    assert pitch[0] > pitch[1] > pitch[2]
    assert dist[0] < dist[1] < dist[2]


def test_second_step_legs_lift_off_front_then_middle_then_hind():
    """Paper, Sec. III: in the two-step leap, front, middle and hind legs take off in sequence."""
    leap = two_step_leap(P)
    assert leap.ok
    lo = leap.second.liftoff_s
    assert lo["front"] < lo["middle"] < lo["hind"]


def test_second_step_pitches_the_body_toward_level():
    """Paper, Fig. 12(c): from its head-up start the pitch rises toward level: the body
    leaves turning head-down and lands nearer level than it touched down."""
    leap = two_step_leap(P)
    assert leap.second.takeoff["pitch_rate_deg_s"] > 0
    assert -10.0 < leap.second.landing_pitch_deg < 10.0


def test_two_legs_in_parallel_push_twice_as_hard_at_the_same_pose():
    """A model leg standing for two real legs (second step) has twice the motor torque, the
    back-EMF damping and the spring stiffness, so at any pose and leg speed the statics give
    exactly twice the ground force (the statics are linear in torque and spring torque)."""
    from hexleap.model.leg import ground_force
    c1, c2 = ModelConstants(PT, 1).array(), ModelConstants(PT, 2).array()
    g = c1[K_GEOM:K_GEOM + 6]
    for beta, delta, phidot in ((-1.0, 0.1, 5.0), (-0.4, -0.2, 20.0), (-0.1, 0.3, 0.0)):
        f1 = ground_force(g, beta, beta + delta, c1[K_TAU0] - c1[K_DAMP] * phidot,
                          c1[K_SPRING], 0.0)
        f2 = ground_force(g, beta, beta + delta, c2[K_TAU0] - c2[K_DAMP] * phidot,
                          c2[K_SPRING], 0.0)
        assert f2 == pytest.approx((2 * f1[0], 2 * f1[1]), rel=1e-12)


def test_unreachable_initial_condition_is_a_bad_argument():
    with pytest.raises(HexleapError, match="front hip out of reach"):
        simulate_leap(P, touchdown_state(0.125, -12.0, VX, VZ), step=2)
    with pytest.raises(HexleapError, match="hind hip out of reach"):
        simulate_leap(P, touchdown_state(0.03, -30.0, VX, VZ), step=1)


@pytest.mark.parametrize("kwargs,match", [
    (dict(z0=-0.1, pitch_deg=0.0, vx=1.0, vz=0.0), "z0"),
    (dict(z0=0.1, pitch_deg=float("nan"), vx=1.0, vz=0.0), "pitch_deg"),
    (dict(z0=0.1, pitch_deg=80.0, vx=1.0, vz=0.0), "pitch_deg"),
])
def test_bad_touchdown_values_name_the_value(kwargs, match):
    with pytest.raises(HexleapError, match=match):
        touchdown_state(**kwargs)


def test_cli_leap_json_has_the_public_fields(capsys):
    assert main(["model", "leap", "--params", str(REFIT), "--step", "2", "--z0", "0.095",
                 "--pitch-deg", "-10", "--leg-rate", "0",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("liftoff_s", "takeoff", "apex_z", "flight_distance", "step_distance",
                "landing_pitch_deg", "motor_work_j", "peak_friction_ratio", "ok", "reason"):
        assert key in out
    assert set(out["liftoff_s"]) == {"front", "middle", "hind"}
    for key in ("slip_time_s", "jam_time_s", "friction_work_j", "peak_current_a"):
        assert set(out[key]) == {"front", "middle", "hind"}
    assert all(v >= 0 for v in out["friction_work_j"].values())
    assert out["peak_friction_ratio_loaded_filter"] and out["mode"] == "physical"
    assert set(out["takeoff"]) >= {"t", "x", "z", "vx", "vz", "pitch_deg", "pitch_rate_deg_s"}
    assert out["ok"] is True
    assert out["touchdown"]["vx"] == P.running.forward_speed  # the running state is the default


@pytest.mark.parametrize("argv,needle", [
    (["--z0", "0.3", "--pitch-deg", "0"], "out of reach"),
    (["--z0", "0.1", "--pitch-deg", "0", "--voltage", "40"], "voltage"),
    (["--z0", "abc", "--pitch-deg", "0"], "abc"),
    (["--z0", "0.1", "--pitch-deg", "0", "--params", "/nonexistent.toml"], "not found"),
])
def test_cli_bad_arguments_exit_2_with_one_line(capsys, argv, needle):
    with pytest.raises(SystemExit) if needle == "abc" else _nullcontext() as exc:
        code = main(["model", "leap", "--step", "1", *argv])
    if needle == "abc":
        code = exc.value.code
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err


class _nullcontext:
    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False


def test_a_touch_down_where_no_leg_presses_is_not_a_leap():
    """Rising fast at touch-down, every leg's normal force is already <= 0: no stance."""
    res = simulate_leap(PT, touchdown_state(0.11, 0.0, 1.0, 5.0), step=1)
    assert not res.ok and "no leg pushes" in res.reason
    assert all(v == 0.0 for v in res.liftoff_s.values())


@pytest.mark.parametrize("args, needle", [
    ((0.0, 0.0, 1.0, 0.0), "z0 = 0.0 must be > 0 m (the COM above the ground)"),
    ((0.1, 60.0, 1.0, 0.0), "pitch_deg = 60.0 must be in (-60, 60) deg"),
    ((0.1, 0.0, 5.5, 0.0), "vx = 5.5 must be in [-5, 5] m/s"),
    ((0.1, 0.0, 1.0, float("nan")), "vz = nan must be a finite number"),
])
def test_a_bad_touchdown_state_is_a_one_line_error_naming_it(args, needle):
    with pytest.raises(HexleapError) as exc:
        touchdown_state(*args)
    assert needle in str(exc.value) and "\n" not in str(exc.value)


# --- energy_balance over the whole stance ----------------------------------------------
# Motor work - friction work - (energy carried into flight - energy at touch-down) is exactly
# the spring energy the legs' massless rims drop at their lift-offs; where it is not, the leap
# says so. The leaps are this file's energy-test leaps, checked to the end of stance.

PASSIVE = _passive(PT).with_overrides({"ground": {"friction": 3.0}})
PASSIVE_TD = dict(z0=0.10, pitch_deg=-4.0, vx=0.9, vz=-0.6, pitch_rate_deg_s=20.0)

ARC_LIMIT_RK4 = pytest.mark.xfail(strict=True, reason=(
    "reported, not loosened: sliding legs that leave at their arc limit (gamma_dot -> inf, "
    "arc_limit_s) cost the fixed-step RK4 6e-5..1e-4 J of energy at h = 5e-5 s (3e-3 J at "
    "the default 2e-4 s) in the last steps before it; the tight reference on the same leap "
    "balances to 1e-10 J (test_the_arc_limit_residual_is_the_fixed_steps_error)"))
MOTORS_ON = [
    (1, 0.11, 0.0, "paper"), (2, 0.095, -10.0, "paper"), (2, 0.095, -12.0, "paper"),
    (1, 0.11, 0.0, "physical"),
    pytest.param(2, 0.095, -10.0, "physical", marks=ARC_LIMIT_RK4),
    pytest.param(2, 0.095, -12.0, "physical", marks=ARC_LIMIT_RK4)]
"""test_leap.py's motor-work leaps; the physical second steps' middle and hind legs slide
into their arc limit."""


def _springs(eb) -> float:
    return sum(eb["liftoff_spring_j"].values())


def _check_balance(eb):
    """unaccounted = the lift-off springs to 1e-6 (relative; 1e-9 J where they are 0), each
    >= 0 and every leg's known; no step of the record leaves more than that unexplained."""
    springs = eb["liftoff_spring_j"]
    assert set(springs) == set(LEG_NAMES)
    assert all(v >= 0.0 for v in springs.values()), springs
    assert eb["unaccounted_j"] == pytest.approx(_springs(eb), rel=1e-6, abs=1e-9)
    assert abs(eb["unexplained_j"]) <= 1e-6 * _springs(eb) + 1e-9
    assert abs(eb["largest_jump_j"]) <= 1e-6 * _springs(eb) + 1e-9
    assert eb["consistent"] is True


@pytest.mark.parametrize("mode", ["paper", "physical"])
@pytest.mark.parametrize("step", [1, 2])
def test_motors_off_the_whole_stance_loses_only_the_liftoff_springs(step, mode):
    res = simulate_leap(PASSIVE, touchdown_state(**PASSIVE_TD), step=step, t_max=0.3,
                        h=5e-5, mode=mode)
    eb = res.summary()["energy_balance"]
    _check_balance(eb)
    assert abs(res.y[-1, MOTOR_WORK]) < 1e-9
    if mode == "paper":
        # a massless leg without torque balances f and N about its hip: at N = 0 it leaves
        # with f = 0, so with its spring at rest
        assert _springs(eb) < 1e-12
    else:
        # with the leg's inertia it can leave (N = 0) with f != 0: its spring deflected
        assert _springs(eb) > 0.1


@pytest.mark.parametrize("step,z0,pitch,mode", MOTORS_ON)
def test_motors_on_the_whole_stance_loses_only_the_liftoff_springs(step, z0, pitch, mode):
    res = simulate_leap(PT, touchdown_state(z0, pitch, VX, VZ), step=step, h=5e-5, mode=mode)
    eb = res.summary()["energy_balance"]
    assert res.y[-1, MOTOR_WORK] > 0.5
    # the motor torque holds each leg's spring deflected as it rolls off: energy dropped
    assert all(v > 1e-3 for v in eb["liftoff_spring_j"].values())
    _check_balance(eb)


def test_the_sliding_leap_loses_only_friction_work():
    """Sliding legs leave with N = f = 0 (f = -mu N): the springs at rest, nothing dropped;
    the friction work is the only loss over the whole stance."""
    p = PT.with_overrides(SLIDING["params"])
    res = simulate_leap(p, touchdown_state(**SLIDING["td"]), step=SLIDING["step"], h=5e-5)
    assert sum(res.friction_work_j.values()) > 1e-3
    eb = res.summary()["energy_balance"]
    _check_balance(eb)
    assert _springs(eb) < 1e-12


@pytest.mark.parametrize("pitch", [-10.0, -12.0])
def test_the_arc_limit_residual_is_the_fixed_steps_error(pitch):
    """Where the fixed-step path leaves energy unexplained (the xfails above), the model does
    not: the tight reference integrator balances the same leap to the lift-off springs, the
    fixed step's residual shrinks with the step, and it stays far inside the tolerance."""
    td = touchdown_state(0.095, pitch, VX, VZ)
    ref = reference_leap(PT, td, step=2)
    assert ref.arc_limit_s["hind"] == pytest.approx(ref.liftoff_s["hind"])
    _check_balance(ref.summary()["energy_balance"])
    fine = simulate_leap(PT, td, step=2, h=5e-5).summary()["energy_balance"]
    coarse = simulate_leap(PT, td, step=2).summary()["energy_balance"]
    assert fine["liftoff_spring_j"] == pytest.approx(ref.summary()["energy_balance"][
        "liftoff_spring_j"], rel=1e-6)
    assert abs(fine["unexplained_j"]) <= abs(coarse["unexplained_j"])
    assert abs(coarse["unexplained_j"]) < ENERGY_BALANCE_TOL_J / 10
    assert coarse["consistent"] and fine["consistent"]


def test_the_refit_second_step_touchdown_transient_is_flagged():
    """The rolling-touch-down refit (tests/data). Started as the paper's model starts it (legs turning as rolling needs, leg_rate
    None), the refit's chained second step touches down with the hind leg rolling at ~-400
    rad/s (its hip near the kinematic singularity): energy that no force in the model
    removes vanishes within the first millisecond, and the balance says so. With the legs
    held (the chain's default) they meet the ground with an impact, and it adds up. The
    first step adds up either way."""
    implied = two_step_leap(S5, leg_rate=None)
    first = implied.first.summary()["energy_balance"]
    assert first["consistent"] is True
    assert first["unaccounted_j"] == pytest.approx(_springs(first), rel=1e-6)
    second = implied.second
    assert abs(second.legs[0, 0, OUT_BETADOT]) > 300.0  # hind leg's rate at touch-down
    eb = second.summary()["energy_balance"]
    assert eb["consistent"] is False
    assert abs(eb["unexplained_j"]) > 100 * ENERGY_BALANCE_TOL_J
    assert abs(eb["largest_jump_j"]) > 100 * ENERGY_BALANCE_TOL_J
    assert 0.0 < eb["at_s"] < 1e-3
    assert second.ok  # `ok` does not look at it (other numbers depend on it)
    held = two_step_leap(S5).second
    assert held.touchdown.leg_rate == 0.0
    assert abs(held.legs[0, 0, OUT_BETADOT]) < 50.0
    assert held.summary()["energy_balance"]["consistent"] is True


def test_cli_reports_the_energy_balance(capsys):
    main(["model", "two-step", "--params", str(REFIT), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["first"]["energy_balance"]["consistent"] is True
    eb = out["second"]["energy_balance"]
    assert eb["consistent"] is True and out["second_leg_rate"] == 0.0
    assert set(eb) >= {"unaccounted_j", "liftoff_spring_j", "largest_jump_j", "at_s",
                       "consistent"}
    assert out["second"]["touchdown_impact"]["energy_lost_j"] > 0.0
    main(["model", "two-step", "--params", str(REFIT)])
    text = capsys.readouterr().out
    assert "energy balance:" not in text
    assert text.index("touch-down impact:") > text.index("second step from")
    # the implied touch-down (legs turning as rolling needs) of the same second step
    s5 = str(Path(__file__).resolve().parents[1] / "data" / "refit_rolling_touchdown.toml")
    td = two_step_leap(S5).second.touchdown
    main(["model", "leap", "--params", s5, "--step", "2", "--z0", f"{td.z}",
          "--pitch-deg", "-10", "--vx", f"{td.vx!r}", "--vz", f"{td.vz!r}",
          "--pitch-rate-deg", f"{math.degrees(td.pitch_rate)!r}"])
    text = capsys.readouterr().out
    lines = [ln for ln in text.splitlines() if "energy balance:" in ln]
    assert len(lines) == 1 and "docs/three_leg_model.md" in lines[0]
    assert "touch-down impact" not in text
    main(["model", "leap", "--params", str(REFIT), "--step", "1", "--z0", "0.1172",
          "--pitch-deg", "0"])
    assert "energy balance" not in capsys.readouterr().out
    main(["model", "leap", "--params", str(REFIT), "--step", "1", "--z0", "0.1172",
          "--pitch-deg", "0", "--json"])
    assert json.loads(capsys.readouterr().out)["energy_balance"]["consistent"] is True
