"""The floor read at the start: the spread of the IMU's vertical specific force over a window
of the run from rest, against two thresholds, read once; a grippy floor's leap runs its own
sequence to its own target, a slippery floor's the nominal sequence to its own target."""

import math

import numpy as np
import pytest

from hexleap.control import leap_controller as lc
from hexleap.control.floor_sensing import FloorReader
from hexleap.control.leap_feedback import ImuReading
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import SequenceKnots
from tests.control.test_leap_controller import D_J, G, MAP, _sparse_readings


def _read(reader: FloorReader, accel, dt=0.002, t_end=1.2):
    closed = []
    for k, t in enumerate(np.arange(0.0, t_end, dt)):
        if reader.update(float(t), accel(float(t), k)):
            closed.append(float(t))
    return closed


def test_the_reader_gives_the_windows_standard_deviation_once():
    """A sine of amplitude A has std A / sqrt(2); samples outside the window are not read,
    and the floor is read at the first tick past the window, once."""
    amp, mean = 3.0, 9.81
    reader = FloorReader((0.35, 1.05), threshold=2.5)
    outside = lambda t: 0.0 if 0.35 <= t <= 1.05 else 1e3  # noqa: E731
    closed = _read(reader, lambda t, k: mean + amp * math.sin(2 * math.pi * 20 * t)
                   + outside(t))
    assert len(closed) == 1 and 1.05 < closed[0] <= 1.052
    assert reader.spread == pytest.approx(amp / math.sqrt(2), rel=0.01)
    assert reader.grippy is True  # 2.12 < 2.5
    assert FloorReader((0.35, 1.05), threshold=2.0).grippy is None  # not read yet


def test_a_spread_above_the_threshold_reads_not_grippy():
    reader = FloorReader((0.1, 0.5), threshold=1.0)
    rng = np.random.default_rng(3)
    _read(reader, lambda t, k: 9.81 + rng.normal(0.0, 2.0))
    assert reader.spread == pytest.approx(2.0, rel=0.15)
    assert reader.grippy is False


@pytest.mark.parametrize("window, threshold, word", [((0.5, 0.4), 1.0, "0.5"),
                                                      ((-0.1, 0.4), 1.0, "-0.1"),
                                                      ((0.1, 0.5), 0.0, "0.0")])
def test_a_bad_floor_reader_is_one_line_naming_the_value(window, threshold, word):
    with pytest.raises(HexleapError, match=word.replace(".", r"\.")):
        FloorReader(window, threshold)


def test_a_floor_window_too_short_to_read_is_refused_in_the_settings():
    with pytest.raises(HexleapError, match="floor_window_s"):
        lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.0, 0.10,
                              grippy_accel_std=8.0, floor_window_s=(0.30, 0.32))


SPREADS = {"grippy": 1.0, "nominal": 3.0, "slippery": 5.0}
"""The IMU's vertical specific force spread [m/s^2] on each kind of floor; the grippy floor
reads below 2, the slippery one above 4."""
TARGETS = {"grippy": D_J - 0.04, "nominal": D_J, "slippery": D_J - 0.03}


def _controller(floor: str):
    """A kinematic approach (test_leap_controller's robot) whose IMU reads a vertical
    specific force of the floor's spread (:data:`SPREADS`)."""
    from hexleap.planning.leap_sequence import sequence_for_gait
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    grippy_seq = sequence_for_gait(SequenceKnots(touchdown2=-40.0), G.period,
                                   G.slow_duration, G.slow_angle_deg, G.offset_deg)
    reg = lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.137, 0.264,
                                grippy_accel_std=2.0, grippy_d_j=TARGETS["grippy"],
                                slippery_accel_std=4.0, slippery_d_j=TARGETS["slippery"])
    ctl = lc.LeapController(G, seq, 24.0, reg, sequence_grippy=grippy_seq)
    return ctl, seq, grippy_seq, SPREADS[floor]


@pytest.mark.parametrize("floor", ["grippy", "nominal", "slippery"])
def test_a_floor_read_at_the_start_plans_to_its_target_and_runs_its_sequence(floor):
    """Grippy: the grippy sequence to the grippy target; slippery: the nominal sequence to
    the slippery target; nominal: the nominal sequence to d_j. The front at the trigger is
    within the regulation's tolerance of the floor's target, and every log entry after the
    reading names the floor."""
    ctl, seq, grippy_seq, amp = _controller(floor)
    x_front, t, start = 0.0, 0.0, 2.5
    zeros = np.zeros(6)
    rng = np.random.default_rng(0)
    front_at = None
    while t < 6.0 and front_at is None:
        front = start - x_front
        r = _sparse_readings(front, t, rng)
        az = 9.81 + amp * math.sqrt(2) * math.sin(2 * math.pi * 13 * t)
        ctl.step(t, zeros, zeros, r, r is not None, imu=ImuReading(0.0, 0.0, (0.0, 0.0, az)))
        if ctl.state == lc.FIRST_STEP:
            front_at = front
        c = ctl.clock
        stance = c.a if c.a.t0 >= c.b.t0 else c.b
        x_front += MAP.stride(math.degrees(stance.phi)) / (G.period / 2) * 0.002
        t += 0.002
    assert ctl.grippy is (floor == "grippy") and ctl.floor_reading == floor
    plan = next(tr for tr in ctl.transitions if tr["state"] == lc.REGULATE)
    assert plan["floor"] == floor
    assert plan["d_j"] == TARGETS[floor]
    assert front_at is not None and abs(front_at - TARGETS[floor]) <= 0.02
    written = ctl.written_sequence(ctl.lead_tripod)
    assert written is (grippy_seq if floor == "grippy" else seq)
    expected = written if ctl.lead_tripod == "A" else written.mirrored()
    np.testing.assert_array_equal(ctl.leap_sequence.q, expected.q)
    assert ctl.transitions[-1]["floor"] == floor


def test_a_reader_with_one_threshold_reads_only_that_kind_of_floor():
    """Without a grippy threshold a smooth floor is nominal; without a slippery one a
    spread far above the grippy threshold is nominal too."""
    smooth, rough = [], []
    for reader, out, amp in ((FloorReader((0.1, 0.5), None, 4.0), smooth, 0.5),
                             (FloorReader((0.1, 0.5), 2.0), rough, 8.0)):
        _read(reader, lambda t, k: 9.81 + amp * math.sqrt(2) * math.sin(2 * math.pi * 13 * t))
        out.append(reader.reading)
    assert smooth == ["nominal"] and rough == ["nominal"]
    reader = FloorReader((0.1, 0.5), None, 4.0)
    _read(reader, lambda t, k: 9.81 + 5.0 * math.sqrt(2) * math.sin(2 * math.pi * 13 * t))
    assert reader.reading == "slippery" and reader.grippy is False


@pytest.mark.parametrize("grippy, slippery, word", [(None, None, "a grippy or a slippery"),
                                                    (3.0, 3.0, "above the grippy"),
                                                    (2.0, -1.0, "-1.0")])
def test_a_bad_pair_of_floor_thresholds_is_one_line_naming_the_value(grippy, slippery, word):
    with pytest.raises(HexleapError, match=word) as err:
        FloorReader((0.1, 0.5), grippy, slippery)
    assert "\n" not in str(err.value)


def test_without_the_setting_the_floor_is_not_read_and_no_imu_is_needed():
    reg = lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.137, 0.264)
    from hexleap.planning.leap_sequence import sequence_for_gait
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    ctl = lc.LeapController(G, seq, 24.0, reg)
    assert ctl.floor is None and not ctl.needs_imu and not ctl.grippy


def test_a_slippery_window_of_its_own_reads_slip_when_it_closes():
    """With its own, earlier window the slippery reading stands the tick that window closes,
    before the grippy window has; a spread that is high only early reads slippery, one high
    only late reads nominal (each window sees its own readings)."""
    early = lambda t, k: 9.81 + (5.0 if t <= 0.6 else 1.0) * math.sqrt(2) * math.sin(  # noqa: E731
        2 * math.pi * 13 * t)
    reader = FloorReader((0.35, 1.05), 2.0, 4.0, (0.2, 0.6))
    closed = _read(reader, early)
    assert len(closed) == 2 and 0.6 < closed[0] <= 0.602 and 1.05 < closed[1] <= 1.052
    assert reader.slippery_spread == pytest.approx(5.0, rel=0.05)
    assert reader.reading == "slippery" and reader.done
    partial = FloorReader((0.35, 1.05), 2.0, 4.0, (0.2, 0.6))
    _read(partial, early, t_end=0.7)
    assert partial.reading == "slippery" and partial.spread is None and not partial.done
    late = lambda t, k: 9.81 + (1.0 if t <= 0.6 else 3.0) * math.sqrt(2) * math.sin(  # noqa: E731
        2 * math.pi * 13 * t)
    quiet = FloorReader((0.35, 1.05), 2.0, 4.0, (0.2, 0.6))
    readings = []
    for k, t in enumerate(np.arange(0.0, 1.2, 0.002)):
        quiet.update(float(t), late(float(t), k))
        readings.append((float(t), quiet.reading))
    assert {r for t, r in readings if 0.61 < t < 1.05} == {None}  # not slippery, not yet read
    assert quiet.reading == "nominal" and quiet.slippery_spread == pytest.approx(1.0, rel=0.05)


def test_a_bad_slippery_window_is_one_line_naming_it():
    with pytest.raises(HexleapError, match=r"slippery window \[0\.6, 0\.2\]") as err:
        FloorReader((0.35, 1.05), 2.0, 4.0, (0.6, 0.2))
    assert "\n" not in str(err.value)
    with pytest.raises(HexleapError, match="slippery_window_s"):
        lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.0, 0.10,
                              slippery_accel_std=4.0, slippery_window_s=(0.30, 0.32))
