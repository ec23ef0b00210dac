"""The Buehler clock: schedule, continuity, stride-by-stride angles, synchronisation, PD."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexleap.control import BuehlerClock, GaitParams, PDVoltage
from hexleap.errors import HexleapError
from hexleap.robot.constants import LEGS, TRIPOD_A, TRIPOD_B

G = GaitParams(period=0.3, slow_duration=0.12, slow_angle_deg=50.0, offset_deg=-10.0)
DT = 0.002
IA, IB = LEGS.index(TRIPOD_A[0]), LEGS.index(TRIPOD_B[0])


def _trace(clock, t_end, hook=None):
    ts = np.arange(0.0, t_end, DT)
    q = np.zeros((len(ts), 6))
    w = np.zeros_like(q)
    for i, t in enumerate(ts):
        if hook:
            hook(clock, t)
        a, s = clock.reference(t)
        q[i], w[i] = a, s
    return ts, q, w


def test_one_revolution_per_period_and_tripods_half_a_period_apart():
    ts, q, _ = _trace(BuehlerClock(G), 3.0)
    k = round(G.period / DT)
    assert np.allclose(q[k:, IA] - q[:-k, IA], 2 * math.pi, atol=1e-9)
    h = round(G.period / 2 / DT)
    assert np.allclose(q[h:, IB], q[:-h, IA], atol=1e-9)
    assert np.allclose(q[:, [LEGS.index(x) for x in TRIPOD_A]], q[:, [IA]])


def test_slow_swing_is_centred_on_the_offset_at_the_slow_speed():
    clock = BuehlerClock(G)
    a, w = clock.reference(0.0)
    assert a[IA] == pytest.approx(G.offset)  # t = 0 is the middle of tripod A's slow swing
    assert w[IA] == pytest.approx(G.slow_angle / G.slow_duration)
    assert w[IB] == pytest.approx((2 * math.pi - G.slow_angle) / (G.period - G.slow_duration))


def test_reference_is_continuous_through_angle_changes_and_synchronisation():
    def hook(clock, t):
        if abs(t - 0.5) < DT / 2:
            clock.queue_slow_angles([60.0, 70.0, 40.0], first_tripod="A")
        if abs(t - 1.5) < DT / 2:
            clock.synchronise()
        if abs(t - 2.5) < DT / 2:
            clock.alternate()
    ts, q, w = _trace(BuehlerClock(G), 3.5, hook)
    fastest = 2 * math.pi / (G.period - G.slow_duration) * 2.5  # an alignment may hurry
    assert np.abs(np.diff(q, axis=0)).max() <= fastest * DT + 1e-9
    assert np.all(w > 0)


def test_queued_slow_angles_are_swept_stride_by_stride():
    clock = BuehlerClock(G)
    clock.reference(0.01)
    clock.queue_slow_angles([60.0, 70.0, 40.0, 44.0], first_tripod="B")
    swept = {}
    tb, ta = clock.tripod("B"), clock.tripod("A")
    seen = []
    for t in np.arange(0.01, 1.5, 1e-3):
        clock.reference(t)
        for name, tc in (("A", ta), ("B", tb)):
            key = (name, tc.cycles)
            if key not in swept:
                swept[key] = math.degrees(tc.phi)
                seen.append((tc.t0, name, round(math.degrees(tc.phi), 6)))
    seen.sort()
    new = [ang for t0, name, ang in seen if t0 > 0.01]
    assert new[:4] == [60.0, 70.0, 40.0, 44.0]
    assert new[4:6] == [40.0, 44.0]  # and each tripod keeps its last angle


def test_synchronise_puts_both_tripods_in_phase():
    clock = BuehlerClock(G)
    clock.reference(0.0)
    clock.synchronise()
    for t in np.arange(0.0, 1.0, DT):
        a, _ = clock.reference(t)
    assert a[IA] == pytest.approx(a[IB] + 2 * math.pi * round((a[IA] - a[IB]) / (2 * math.pi)))
    clock.alternate()
    for t in np.arange(1.0, 2.0, DT):
        a, _ = clock.reference(t)
    d = (a[IA] - a[IB]) % (2 * math.pi)
    assert min(d, 2 * math.pi - d) > 1.0


def test_pd_voltage_is_clipped_to_the_supply():
    pd = PDVoltage(150.0, 1.5, 24.0)
    v = pd(np.full(6, 1.0), np.zeros(6), np.zeros(6), np.zeros(6))
    assert np.all(v == 24.0)
    v = pd(np.full(6, 0.01), np.zeros(6), np.zeros(6), np.full(6, 0.5))
    assert v == pytest.approx(np.full(6, 150 * 0.01 - 1.5 * 0.5))


@pytest.mark.parametrize("bad", [dict(period=0.0), dict(slow_duration=0.5),
                                 dict(slow_angle_deg=400.0), dict(kd=-1.0)])
def test_bad_gait_parameters_are_rejected(bad):
    with pytest.raises(HexleapError):
        GaitParams(**{**dict(period=0.3, slow_duration=0.12), **bad})


def _sweep(clock, leg: str, t0: float, t1: float) -> float:
    """The reference's travel of ``leg`` from t0 to t1 [rad]."""
    from hexleap.robot.constants import LEGS
    i = LEGS.index(leg)
    return float(clock.reference(t1)[0][i] - clock.reference(t0)[0][i])


def test_steering_lengthens_one_sides_slow_swing_and_keeps_the_period():
    """set_steer(d): from each tripod's next touch-down its left legs sweep d/2 more in the
    slow swing and its right legs d/2 less, recovered in the fast swing (the period and the
    tripods' timing unchanged); the reference stays continuous."""
    import math

    import numpy as np

    from hexleap.control.buehler_clock import BuehlerClock, GaitParams
    g = GaitParams()
    plain, steered = BuehlerClock(g), BuehlerClock(g)
    d = math.radians(8.0)
    steered.set_steer(d)
    # tripod A is mid-slow-swing at the start: it touches down at k periods - slow/2
    t_td = 2 * g.period - g.slow_duration / 2
    t_lo = t_td + g.slow_duration
    for clock in (plain, steered):
        clock.reference(t_td - 0.01)
    for leg, side in (("front_left", 1.0), ("middle_right", -1.0), ("hind_left", 1.0)):
        extra = _sweep(steered, leg, t_td, t_lo) - _sweep(plain, leg, t_td, t_lo)
        assert extra == pytest.approx(side * d / 2, abs=1e-9), leg
    # continuous, and each tripod back on the plain clock at each of its touch-downs: the
    # steering only redistributes a cycle's sweep, period and timing are kept
    a, b = BuehlerClock(g), BuehlerClock(g)
    b.set_steer(d)
    ts = np.arange(0.0, 3 * g.period, 0.002)
    qb = np.array([b.reference(t)[0].copy() for t in ts])
    assert np.abs(np.diff(qb, axis=0)).max() < 0.2  # no jump where a new steer is latched
    from hexleap.robot.constants import LEGS, TRIPOD_A
    ia = [LEGS.index(leg) for leg in TRIPOD_A]
    a, b = BuehlerClock(g), BuehlerClock(g)
    b.set_steer(d)
    for k in (1, 2, 3):
        t = k * g.period - g.slow_duration / 2  # tripod A's touch-downs
        assert np.allclose(a.reference(t)[0][ia], b.reference(t)[0][ia], atol=1e-12)


def test_the_heading_hold_steers_against_a_scripted_yaw():
    """A controller fed a yaw rate turns its heading estimate into a steer on its clock: a
    robot turned left (heading > 0) makes the left legs sweep more (it turns right), in
    proportion to the error, clipped at the limit; no gain, no steering."""
    import math

    import numpy as np

    from hexleap.control.buehler_clock import GaitParams
    from hexleap.control.leap_controller import LeapController, sequence_from_knots
    from hexleap.planning.leap_sequence import SequenceKnots
    g = GaitParams(steer_gain=2.0, steer_rate_gain=0.0, steer_limit_deg=20.0)
    seq = sequence_from_knots(SequenceKnots(), g)
    ctl = LeapController(g, seq, 24.0, trigger_time=100.0)
    zeros = np.zeros(6)
    rate = math.radians(3.0)  # 3 deg/s to the left for 1 s
    for k in range(501):
        ctl.step(k * 0.002, zeros, zeros, None, False, yaw_rate=rate)
    assert ctl.heading == pytest.approx(math.radians(3.0), rel=1e-9)
    assert ctl.clock.a.steer_next == pytest.approx(2.0 * math.radians(3.0), rel=1e-9)
    for k in range(501, 5001):  # heading 30 deg: the steer stays at its limit
        ctl.step(k * 0.002, zeros, zeros, None, False, yaw_rate=math.radians(3.0))
    assert ctl.clock.a.steer_next == pytest.approx(math.radians(20.0))
    off = LeapController(GaitParams(), seq, 24.0, trigger_time=100.0)
    for k in range(100):
        off.step(k * 0.002, zeros, zeros, None, False, yaw_rate=rate)
    assert off.clock.a.steer_next == 0.0


def test_after_the_landing_the_heading_hold_steers_with_its_run_out_gain():
    """``runout_steer_gain``: while running on after a leap the resumed clock steers with that
    gain, before the leap the running clock with ``steer_gain``; unset, the run-out steers
    with ``steer_gain`` too."""
    import math

    import numpy as np

    from hexleap.control.buehler_clock import GaitParams
    from hexleap.control.leap_controller import LeapController, sequence_from_knots
    from hexleap.planning.leap_sequence import SequenceKnots
    zeros, rate, dt = np.zeros(6), math.radians(2.0), 0.002

    def steers(gait):
        """(steer over heading before the leap, the same on the resumed clock)."""
        ctl = LeapController(gait, sequence_from_knots(SequenceKnots(), gait), 24.0,
                             trigger_time=0.4)
        before = after = None
        for k in range(1500):
            ctl.step(k * dt, zeros, zeros, None, False, yaw_rate=rate)
            ref = ctl.leap_reference
            if ref is None:
                before = ctl.clock.a.steer_next / ctl.heading if ctl.heading else None
            elif ref.resumed:
                after = ref.clock.a.steer_next / ctl.heading
        return before, after

    g = GaitParams(steer_gain=2.0, steer_rate_gain=0.0, steer_limit_deg=40.0)
    before, after = steers(g)
    assert before == pytest.approx(2.0) and after == pytest.approx(2.0)
    before, after = steers(GaitParams(steer_gain=2.0, steer_rate_gain=0.0,
                                      steer_limit_deg=40.0, runout_steer_gain=5.0))
    assert before == pytest.approx(2.0) and after == pytest.approx(5.0)
