"""The three-leg model's leap: energy balance, exact flight, fast vs reference path, the
paper's qualitative trends, and bad input."""

import json
import math

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.model.leap import simulate_leap, touchdown_legs, touchdown_state
from hexleap.model.reference import reference_leap
from hexleap.model.two_step import first_step, two_step_leap
from hexleap.model.stance_dynamics import OUT_N, OUT_TOE, ModelConstants, stance_energy
from hexleap.params import G, default_params

P = default_params()
# Numerics and physics checks use the package default before calibration, whose leaps cover
# every phase (rolling, on the toe, lift-off) at these touch-downs; the trends of the paper are
# checked on the calibrated default P through the two-step protocol.
PT = P.with_overrides({
    "body": {"hip_spacing": 0.17, "com_ahead_of_mid_hip": 0.01, "com_below_hips": 0.0},
    "leg": {"hip_offset": 0.0, "spring_stiffness": 4.2},
    "motor": {"back_emf_constant": 0.0234, "torque_constant": 0.0234, "gear_ratio": 33.0,
              "resistance": 2.32},
    "running": {"forward_speed": 1.2, "vertical_speed": -0.3}})
VX, VZ = PT.running.forward_speed, PT.running.vertical_speed
NOMINAL2 = dict(z0=0.095, pitch_deg=-10.0)


def _passive(params=None):
    """Motors off and no back-EMF: a purely conservative leg (spring + gravity)."""
    return params.with_overrides({"motor": {"resistance": 1e12}})


@pytest.mark.parametrize("step", [1, 2])
def test_energy_is_conserved_through_stance_with_motors_off(step):
    p = _passive(PT)
    td = touchdown_state(0.10, -4.0, 0.9, -0.6, 20.0)
    res = simulate_leap(p, td, step=step, t_max=0.3, h=5e-5)
    C = ModelConstants(p, legs_per_model_leg=step).array()
    warm, xref = touchdown_legs(p, td)
    e0 = stance_energy(C, res.y[0], np.ones(3), np.zeros(3), xref, warm)
    # compare while all three legs still roll on the ground (no lift-off, no toe yet)
    events = [*res.liftoff_s.values(), *res.on_toe_s.values(), res.t[-1]]
    first = min(v for v in events if np.isfinite(v))
    for k in range(1, len(res.t)):
        if res.t[k] >= first:
            break
        e = stance_energy(C, res.y[k], np.ones(3), np.zeros(3), xref, warm)
        assert e == pytest.approx(e0, rel=1e-8)
    assert k > 20  # the check really covered part of the stance
    assert abs(res.y[k - 1, 6]) < 1e-9  # and the motors did no work


def _energy_at(C, res, k, xref, warm):
    """Energy with the contact set and contact modes recorded at sample k."""
    contact = (res.legs[k, :, OUT_N] != 0).astype(float)
    return stance_energy(C, res.y[k], contact, res.legs[k, :, OUT_TOE].copy(), xref, warm)


@pytest.mark.parametrize("step,z0,pitch", [(1, 0.11, 0.0), (2, 0.095, -10.0), (2, 0.095, -12.0)])
def test_motor_work_equals_mechanical_energy_gain(step, z0, pitch):
    """Work-energy theorem with motors on: between lift-offs (rolling or on the toe) the
    integrated motor power equals the change in kinetic + potential + spring energy; nothing
    else does work on a rolling or pinned contact."""
    td = touchdown_state(z0, pitch, VX, VZ)
    res = simulate_leap(PT, td, step=step, h=5e-5)
    C = ModelConstants(PT, legs_per_model_leg=step).array()
    warm, xref = touchdown_legs(PT, td)
    first = np.nanmin(list(res.liftoff_s.values()))
    k = np.searchsorted(res.t, first) - 1
    e0 = _energy_at(C, res, 0, xref, warm)
    e1 = _energy_at(C, res, k, xref, warm)
    assert res.y[k, 6] > 0.5
    assert e1 - e0 == pytest.approx(res.y[k, 6], rel=1e-6)


def test_flight_is_exactly_ballistic():
    res = simulate_leap(PT, touchdown_state(**NOMINAL2, vx=VX, vz=VZ), step=2)
    assert res.ok, res.reason
    to = res.takeoff
    t, y = res.flight(50)
    tt = t - t[0]
    assert y[:, 1] == pytest.approx(to["z"] + to["vz"] * tt - 0.5 * G * tt ** 2, abs=1e-12)
    assert y[:, 0] == pytest.approx(to["x"] + to["vx"] * tt, abs=1e-12)
    # landing: COM back at its touch-down height; apex from v^2 = 2 g h
    assert y[-1, 1] == pytest.approx(NOMINAL2["z0"], abs=1e-9)
    assert res.apex_z == pytest.approx(to["z"] + to["vz"] ** 2 / (2 * G), rel=1e-12)
    assert res.step_distance == pytest.approx(to["x"] + res.flight_distance, rel=1e-12)


@pytest.mark.parametrize("step,z0,pitch", [(1, 0.10, 0.0), (2, 0.095, -10.0), (2, 0.10, -8.0),
                                            (2, 0.095, -12.0)])
def test_fast_path_agrees_with_tight_solve_ivp_reference(step, z0, pitch):
    td = touchdown_state(z0, pitch, VX, VZ)
    fast = simulate_leap(PT, td, step=step)
    ref = reference_leap(PT, td, step=step)
    assert fast.ok and ref.ok
    for leg in ("front", "middle", "hind"):
        assert fast.liftoff_s[leg] == pytest.approx(ref.liftoff_s[leg], rel=1e-6)
    for key in ("x", "z", "vx", "vz", "pitch_deg", "pitch_rate_deg_s"):
        assert fast.takeoff[key] == pytest.approx(ref.takeoff[key], rel=1e-6, abs=1e-9)
    assert fast.landing_pitch_deg == pytest.approx(ref.landing_pitch_deg, rel=1e-6)


def test_a_leg_that_reaches_its_toe_pivots_on_it_and_still_lifts_off():
    """From -12 deg the hind leg rolls to the end of its half circle before it unloads: it
    then stands on its toe tip (pinned) and lifts off later; the reference path, which
    switches contact models by its own event location, agrees (test above)."""
    res = simulate_leap(PT, touchdown_state(0.095, -12.0, VX, VZ), step=2)
    assert res.ok
    assert res.on_toe_s["hind"] < res.liftoff_s["hind"]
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
    mirror images only when the motors are off and the body has no forward speed."""
    p = _passive(P.with_overrides({"body": {"com_ahead_of_mid_hip": 0.0,
                                            "com_below_hips": 0.0}}))
    res = simulate_leap(p, touchdown_state(0.12, 0.0, 0.0, -0.3), step=1, t_max=0.05)
    assert np.abs(np.degrees(res.y[:, 2])).max() < 1e-9  # no pitching at all


def test_first_step_lands_head_up_from_every_height():
    """Paper, Sec. III / Fig. 3(c): whatever the initial COM height, the body pitches head-up
    (calibrated default, running touch-down speeds)."""
    r = P.running
    for z0 in (0.09, 0.10, 0.11, 0.12):
        res = simulate_leap(P, touchdown_state(z0, 0.0, r.forward_speed, r.vertical_speed),
                            step=1)
        assert res.ok, res.reason
        assert res.takeoff["pitch_rate_deg_s"] < 0 and res.landing_pitch_deg < 0


def test_less_voltage_gives_less_pitch_up_and_a_shorter_step():
    """Paper, Fig. 3(f)-(g), on the calibrated default's first step."""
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
    """Paper, Fig. 12(c): from its head-up start the pitch rises toward level."""
    leap = two_step_leap(P)
    assert leap.second.takeoff["pitch_deg"] > -10.0
    assert leap.second.takeoff["pitch_rate_deg_s"] > 0


def test_two_legs_in_parallel_push_twice_as_hard_at_the_same_pose():
    """A model leg standing for two real legs (second step) has twice the motor torque, the
    back-EMF damping and the spring stiffness, so at any pose and leg speed the statics give
    exactly twice the ground force (the statics are linear in torque and spring torque)."""
    from hexleap.model.leg import ground_force
    c1, c2 = ModelConstants(PT, 1).array(), ModelConstants(PT, 2).array()
    g = c1[3:9]
    for beta, delta, phidot in ((-1.0, 0.1, 5.0), (-0.4, -0.2, 20.0), (-0.1, 0.3, 0.0)):
        f1 = ground_force(g, beta, beta + delta, c1[10] - c1[11] * phidot, c1[9], 0.0)
        f2 = ground_force(g, beta, beta + delta, c2[10] - c2[11] * phidot, c2[9], 0.0)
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
    assert main(["model", "leap", "--step", "2", "--z0", "0.095", "--pitch-deg", "-10",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("liftoff_s", "takeoff", "apex_z", "flight_distance", "step_distance",
                "landing_pitch_deg", "motor_work_j", "peak_friction_ratio", "ok", "reason"):
        assert key in out
    assert set(out["liftoff_s"]) == {"front", "middle", "hind"}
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
    res = simulate_leap(P, touchdown_state(0.11, 0.0, 1.0, 5.0), step=1)
    assert not res.ok and "no leg pushes" in res.reason
    assert all(v == 0.0 for v in res.liftoff_s.values())
