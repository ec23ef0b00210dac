"""The model's CLI (two-step, bench, bad input), the batch entry point and the motor law."""

import json

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.model.leap_batch import LeapSpec, simulate_batch
from hexleap.model.leap import simulate_leap
from hexleap.model.touchdown import touchdown_state
from hexleap.model.motor import motor_current, motor_torque, torque_limit
from hexleap.params import default_params

P = default_params()


def test_two_step_json_reports_both_steps(capsys):
    assert main(["model", "two-step", "--mode", "paper", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mode"] == "paper" and out["second_z0"] == 0.095
    for step in ("first", "second"):
        s = out[step]
        assert set(s["liftoff_s"]) == {"front", "middle", "hind"}
        for key in ("step_distance", "landing_pitch_deg", "slip_time_s", "friction_work_j",
                    "peak_current_a", "peak_friction_ratio", "hurdle_clearance", "rise"):
            assert key in s
    # the chain: the second touch-down is where the first flight comes down to 0.095 m
    to = out["first"]["takeoff"]
    td = out["second"]["touchdown"]
    assert td["vx"] == pytest.approx(to["vx"])
    assert 0.5 * td["vz"] ** 2 + 9.81 * 0.095 == pytest.approx(0.5 * to["vz"] ** 2
                                                              + 9.81 * to["z"], rel=1e-12)


@pytest.mark.parametrize("json_flag", [["--json"], []])
def test_two_step_that_is_not_clean_exits_1(capsys, json_flag):
    """As ``sim run`` for a trial that did not clear: the output says why, the status too."""
    code = main(["model", "two-step", "--mode", "paper", "--second-z0", "0.06", *json_flag])
    out = capsys.readouterr().out
    assert code == 1
    if json_flag:
        assert json.loads(out)["ok"] is False
    else:
        assert "NOT clean" in out.splitlines()[0]


def test_bench_json_has_its_keys(capsys):
    assert main(["model", "bench", "--n", "4", "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert b["single_ms"] > 0 and b["batch_ms"] > 0
    assert 0.0 <= b["outside_kernel_share"] <= 1.0
    assert b["cores"] >= 1 and b["cpu"]


@pytest.mark.parametrize("argv,needle", [
    (["leap", "--step", "2", "--z0", "0.095", "--pitch-deg", "0", "--vx", "100"], "vx"),
    (["energy", "--step-distance", "0.4", "--rise", "0.1", "--stance-time", "0.08",
      "--motors", "100000"], "motors"),
    (["energy", "--step-distance", "0.4", "--rise", "0.1", "--stance-time", "0.08",
      "--motors", "3", "--run-in-speed", "-3"], "run-in-speed"),
    (["bench", "--n", "0"], "--n"),
    # a leg rate is a physical-mode touch-down: the paper mode's massless legs would ignore it
    (["two-step", "--mode", "paper", "--second-leg-rate", "0"], "--second-leg-rate 0"),
    (["leap", "--step", "2", "--z0", "0.095", "--pitch-deg", "-10", "--mode", "paper",
      "--leg-rate", "5"], "--leg-rate 5"),
    (["leap", "--step", "2", "--z0", "0.095", "--pitch-deg", "-10", "--leg-rate", "500"],
     "leg_rate"),
])
def test_bad_model_input_is_a_one_line_error(capsys, argv, needle):
    assert main(["model", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_unknown_study_key_is_an_error(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('[study]\nkind = "leap_sweep"\nstpe = 2\n[study.base]\nz0 = 0.1\n'
                   '[study.vary]\npitch_deg = [0.0]\n')
    assert main(["model", "study", str(cfg), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "stpe" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("mode", ["paper", "physical"])
def test_a_leap_into_the_ground_is_not_ok(mode):
    """The issue's case: from z0 0.05 m the body ends on the ground (or its legs cannot
    carry it, or a hip is out of the legs' reach: a one-line error), never a clean leap."""
    from hexleap.errors import HexleapError
    for pitch in (-10.0, 0.0):
        try:
            r = simulate_leap(P, touchdown_state(0.05, pitch, P.running.forward_speed,
                                                 P.running.vertical_speed), step=2, mode=mode)
        except HexleapError as exc:
            assert "out of reach" in str(exc)
            continue
        assert not r.ok


@pytest.mark.parametrize("mode", ["paper", "physical"])
def test_batch_gives_what_single_calls_give(mode):
    tds = [touchdown_state(0.095, a, 1.5, -0.8) for a in (-9.0, -8.0)]
    tds.append(touchdown_state(0.3, 0.0, 1.0, 0.0))  # out of reach: a failed summary
    batch = simulate_batch([LeapSpec(P, td, 2, None, mode) for td in tds])
    for td, b in zip(tds[:2], batch):
        s = simulate_leap(P, td, step=2, mode=mode)
        assert b.ok == s.ok
        assert b.liftoff_s == pytest.approx(s.liftoff_s, nan_ok=True, rel=0, abs=0)
        if s.ok:
            assert b.step_distance == s.step_distance
            assert b.landing_pitch_deg == s.landing_pitch_deg
            assert b.jam_time_s == pytest.approx(s.jam_time_s, abs=1e-15)
    assert not batch[2].ok and "out of reach" in batch[2].reason


def test_batch_gives_what_single_calls_give_on_leaps_that_slide():
    """Legs arriving slower than rolling needs slide at touch-down (the touch-down modes and
    the record sums are compiled once for both paths): the same slip times, friction work,
    peak currents and lift-offs, to the last bit."""
    p = P.with_overrides({"ground": {"friction": 0.5}})
    tds = [touchdown_state(0.095, -8.0, 1.5, -0.2, leg_rate=r) for r in (-10.0, -4.0)]
    batch = simulate_batch([LeapSpec(p, td, 1) for td in tds])
    slid = 0.0
    for td, b in zip(tds, batch):
        s = simulate_leap(p, td, step=1)
        for key in ("liftoff_s", "slip_time_s", "jam_time_s", "friction_work_j",
                    "peak_current_a"):
            assert getattr(b, key) == pytest.approx(getattr(s, key), nan_ok=True, rel=0, abs=0)
        assert b.peak_friction_ratio == s.peak_friction_ratio
        slid += sum(s.slip_time_s.values())
    assert slid > 1e-3  # the comparison covers sliding


def test_motor_torque_is_eq8_clipped_at_the_current_limit():
    m = P.motor
    gain = m.torque_constant * m.gear_ratio * m.gear_efficiency
    w = np.array([0.0, P.no_load_speed, -50.0, 0.5 * P.no_load_speed])
    free = gain * (m.voltage - m.back_emf_constant * m.gear_ratio * w) / m.resistance
    tau = motor_torque(P, m.voltage, w)
    assert tau == pytest.approx(np.clip(free, -torque_limit(P), torque_limit(P)))
    assert tau[1] == pytest.approx(0.0, abs=1e-12)            # no-load speed
    assert abs(motor_current(P, m.voltage, 0.0)) == m.current_limit  # stall would exceed it
    assert motor_torque(P, m.voltage, w, limit=False) == pytest.approx(free)


def test_batch_checks_the_stance_for_a_turned_over_body_as_the_single_path_does():
    """The single path looks for |pitch| >= 90 deg over the stance records and the flight;
    the batch keeps the stance's extreme pitch (RS_EXTREME_PITCH) for the same check. A
    clean leap's summary row with that column set beyond 90 deg is a turned-over leap."""
    import math

    from hexleap.model import leap_batch as B
    td = touchdown_state(0.095, -10.0, 1.3, -1.09, -50.6, leg_rate=0.0)
    spec = LeapSpec(P, td, 2)
    single = simulate_leap(P, td, step=2)
    assert single.ok
    stance_max = float(max(single.y[:, 2], key=abs))
    Cs, y0s, mode0s, xrefs, warms, errors, lost = B._pack([spec])
    nmax = int(B.STANCE_TIME_LIMIT / B.DEFAULT_STEP) + 4096
    summary = np.zeros((1, B.N_SUMMARY))
    B.run_batch(Cs, y0s, mode0s, xrefs, warms, P.body.length / 2, P.body.thickness / 2,
                B.DEFAULT_STEP, B.STANCE_TIME_LIMIT, np.zeros(nmax), np.zeros((nmax, B.N_STATE)),
                np.zeros((nmax, 3, B.N_OUT)), summary)
    assert summary[0, B.S_EXTREME_PITCH] == stance_max
    assert B._finish(spec, Cs[0], summary[0], None, B.STANCE_TIME_LIMIT).ok
    summary[0, B.S_EXTREME_PITCH] = math.radians(-115.0)
    res = B._finish(spec, Cs[0], summary[0], None, B.STANCE_TIME_LIMIT)
    assert not res.ok and res.reason == "the body turns over (pitch reaches -115 deg)"
