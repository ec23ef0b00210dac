"""The leap's feedback (``[leap] feedback``) on scripted IMU readings (no physics): off, or
without readings, the references are the open-loop sequence's to the bit; the landing swing
moves with the measured flight; the pitch feedback shifts the front / hind releases the
argued way, clipped; an implausible or missing measurement leaves the open loop."""

import math
from pathlib import Path

import numpy as np
import pytest

from hexleap.control import leap_controller as lc
from hexleap.control.buehler_clock import GaitParams
from hexleap.control.leap_feedback import (
    MAX_RELEASE_SHIFT_DEG,
    FeedbackSettings,
    ImuReading,
    LeapFeedback,
)
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import LEG_NAMES, LeapSequence

REPO = Path(__file__).resolve().parents[2]
SEQ = LeapSequence.load(REPO / "experiments" / "sequences" / "hurdle.json")
GAIT = GaitParams(period=0.35, slow_duration=0.19, slow_angle_deg=60.0, offset_deg=-10.0,
                  kp=100.0, kd=3.0)
G = 9.80665
DT = 0.002
FRONT = [i for i, leg in enumerate(LEG_NAMES) if leg.startswith("front")]
MIDDLE = [i for i, leg in enumerate(LEG_NAMES) if leg.startswith("middle")]
HIND = [i for i, leg in enumerate(LEG_NAMES) if leg.startswith("hind")]
TD2 = 0.155  # the scripted second touch-down [s from the trigger] (between ticks, as 0.233)


def _imu(tt: float, takeoff: float = 0.233, vz: float = 1.1, pitch: float = 0.0,
         rate: float = 0.0) -> ImuReading:
    """A scripted leap: standing to 0.091 s, a first flight to TD2, a stance whose push gives
    ``vz`` at ``takeoff``, then free fall."""
    if tt < 0.091:
        f = G
    elif tt < TD2 or tt >= takeoff:
        f = 0.0
    else:
        f = G + (vz + G * (TD2 - 0.091)) / (takeoff - TD2)
    return ImuReading(pitch, rate, (0.0, 0.0, f))


def _fed(settings: FeedbackSettings, **script) -> LeapFeedback:
    fb = LeapFeedback(settings, SEQ.knots, SEQ.resume_time, SEQ.rate)
    for k in range(int(SEQ.resume_time / DT)):
        fb.observe(k * DT, _imu(k * DT, **script))
    return fb


def _nominal_apex() -> float:
    return _fed(FeedbackSettings("landing", apex2=0.34)).apex2


def _controller(feedback=None) -> lc.LeapController:
    return lc.LeapController(GAIT, SEQ, 24.0, trigger_time=0.5, feedback=feedback)


def _references(ctl: lc.LeapController, imu_of=None, t_end: float = 2.0) -> np.ndarray:
    """The voltages at every tick (the robot held at zero: the PD of the references)."""
    zeros = np.zeros(6)
    out = []
    for k in range(int(t_end / DT)):
        t = k * DT
        tt = t - ctl._leap_t0 if ctl._leap_t0 is not None else None
        imu = imu_of(tt) if imu_of is not None and tt is not None else None
        out.append(ctl.step(t, zeros, zeros, None, False, 0.0, None, imu).copy())
    return np.array(out)


def test_off_or_without_readings_the_references_are_the_open_loops_exactly():
    open_loop = _references(_controller())
    off = {lead: FeedbackSettings("none") for lead in "AB"}
    assert np.array_equal(_references(_controller(off), _imu), open_loop)
    both = {lead: FeedbackSettings("both", apex2=0.34, pitch2=0.0) for lead in "AB"}
    ctl = _controller(both)
    assert np.array_equal(_references(ctl), open_loop)  # no IMU: nothing measured
    assert not [tr for tr in ctl.transitions if "feedback" in tr]
    # gains 0: everything measured and logged, nothing changed
    zero = {lead: FeedbackSettings("both", apex2=0.30, pitch2=-5.0, landing_gain=0.0,
                                   pitch_gain=0.0) for lead in "AB"}
    ctl = _controller(zero)
    assert np.array_equal(_references(ctl, _imu), open_loop)
    assert [tr["feedback"] for tr in ctl.transitions if "feedback" in tr] == [
        "touchdown2", "takeoff2"]


@pytest.mark.parametrize("delay", [-0.012, 0.008, 0.016])
def test_the_landing_swing_moves_with_a_scripted_take_off(delay):
    apex = _nominal_apex()
    fb = _fed(FeedbackSettings("landing", apex2=apex, landing_gain=1.0), takeoff=0.233 + delay)
    # same take-off speed, later take-off: the apex, so the touch-down, moves with it
    assert fb.landing_shift == pytest.approx(2 * delay, abs=0.003)
    half = _fed(FeedbackSettings("landing", apex2=apex, landing_gain=0.5),
                takeoff=0.233 + delay)
    assert half.landing_shift == pytest.approx(delay, abs=0.002)
    # the front legs reach the landing angle the shift later: the sequence's t_land then
    t_land = SEQ.knots["t_land"]
    assert fb.warp(t_land + fb.landing_shift)[0] == pytest.approx(t_land, abs=1e-12)
    assert fb.warp(SEQ.resume_time)[0] == pytest.approx(SEQ.resume_time, abs=1e-12)


def test_a_faster_take_off_lands_later_and_the_controller_runs_it():
    apex = _nominal_apex()
    one = FeedbackSettings("landing", apex2=apex, landing_gain=1.0)
    fb = _fed(one, vz=1.2)
    assert fb.landing_shift == pytest.approx(2 * 0.1 / G, abs=0.003)
    ctl = _controller({lead: one for lead in "AB"})
    _references(ctl, lambda tt: _imu(tt, vz=1.2), t_end=1.0)
    ref = ctl.leap_reference
    t0, t_land = ref.t_trigger, SEQ.knots["t_land"]
    t_hold = SEQ.knots["t_release2"] + SEQ.knots["hold2"]
    # the front legs reach the open loop's landing angle the shift later
    front_at = ref.reference(t0 + t_land + fb.landing_shift)[0][FRONT]
    assert np.allclose(front_at, ref.sequence.reference(t_land, ref.q)[0][FRONT])
    # the open loop's swing has started where the closed loop still holds the release
    held = ref.sequence.reference(t_hold - 0.002, ref.q)[0][FRONT]
    assert np.allclose(ref.reference(t0 + t_hold + 0.004)[0][FRONT], held, atol=1e-3)
    assert not np.allclose(ref.sequence.reference(t_hold + 0.004, ref.q)[0][FRONT], held,
                           atol=1e-3)


def test_an_implausible_or_missing_take_off_leaves_the_open_loop():
    far = _fed(FeedbackSettings("landing", apex2=_nominal_apex() + 0.1))
    assert far.landing_shift == 0.0 and far.warp(0.4) == (0.4, 1.0)
    assert far.events[-1]["fallback"] == "implausible"
    # the legs never leave the ground: no take-off within the window
    stuck = _fed(FeedbackSettings("landing", apex2=0.34), takeoff=10.0)
    assert stuck.takeoff2 is None and stuck.warp(0.4) == (0.4, 1.0)
    assert stuck.events[-1]["feedback"] == "no second take-off seen"


@pytest.mark.parametrize("error_deg, gain, shift", [
    (-4.0, 0.5, 2.0), (3.0, 1.0, -3.0), (-14.0, 2.0, MAX_RELEASE_SHIFT_DEG),
    (12.0, 3.0, -MAX_RELEASE_SHIFT_DEG)])
def test_the_pitch_feedback_shifts_the_releases_the_argued_way_clipped(error_deg, gain, shift):
    nominal = -5.0
    fb = _fed(FeedbackSettings("pitch", pitch2=nominal, pitch_gain=gain),
              pitch=math.radians(nominal + error_deg))
    # head up at the touch-down (error < 0): front legs release later, hind legs earlier
    assert fb.release_shift_deg == pytest.approx(shift)
    q, _ = fb.offset(SEQ.knots["t_release2"])
    assert np.allclose(np.degrees(q[FRONT]), shift)
    assert np.allclose(np.degrees(q[HIND]), -shift)
    assert np.allclose(q[MIDDLE], 0.0)
    before, _ = fb.offset(TD2 - 0.01)
    after, _ = fb.offset(SEQ.knots["t_land"] + 2 * SEQ.knots["land_stagger"] + 0.001)
    assert not before.any() and not after.any()


def test_an_implausible_or_missing_pitch_leaves_the_open_loop():
    fb = _fed(FeedbackSettings("pitch", pitch2=0.0, pitch_gain=1.0), pitch=math.radians(30))
    assert fb.release_shift_deg == 0.0 and not fb.offset(0.25)[0].any()
    assert [e.get("fallback") for e in fb.events if e["feedback"] == "touchdown2"] == [
        "implausible"]
    no_nominal = _fed(FeedbackSettings("pitch", pitch_gain=1.0), pitch=-0.1)
    assert no_nominal.release_shift_deg == 0.0


def test_a_bad_feedback_mode_is_one_line_naming_the_value():
    with pytest.raises(HexleapError, match="'closed'") as err:
        FeedbackSettings("closed")
    assert "\n" not in str(err.value)
