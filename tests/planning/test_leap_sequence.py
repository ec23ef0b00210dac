"""The leap sequence as data: files round-trip, mirroring, unwrapping, and the nominal clock
arithmetic agrees with the Buehler clock."""

import math

import numpy as np
import pytest

from hexleap.control.buehler_clock import BuehlerClock, GaitParams
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import (LeapSequence, SequenceKnots, nominal_tripod_angles,
                                            sequence_for_gait)

GAITS = [GaitParams(period=0.35, slow_duration=0.19, slow_angle_deg=60.0, offset_deg=-10.0),
         GaitParams(period=0.35, slow_duration=0.1425, slow_angle_deg=60.0, offset_deg=-10.0)]
G = GAITS[0]


def _seq():
    return sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                             G.offset_deg)


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_save_load_round_trip(tmp_path, suffix):
    s = _seq()
    back = LeapSequence.load(s.save(tmp_path / f"seq{suffix}"))
    assert np.allclose(back.q, s.q, atol=1e-6) and back.rate == s.rate
    assert back.resume_time == pytest.approx(s.resume_time) and back.legs == s.legs


def test_bad_files_and_shapes_are_one_line_errors(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    with pytest.raises(HexleapError):
        LeapSequence.load(bad)
    with pytest.raises(HexleapError):
        LeapSequence(np.zeros((5, 4)))


@pytest.mark.parametrize("name, content, message", [
    ("latin1.json", b'{"note": "\xe9lan"}', "is not UTF-8 text (byte 0xe9 at offset 10)"),
    ("latin1.toml", b'note = "\xe9lan"\n', "is not UTF-8 text (byte 0xe9 at offset 8)"),
    ("bom16.json", b"\xff\xfe{", "is not UTF-8 text (byte 0xff at offset 0)"),
    ("empty.json", b"", "is empty"),
    ("blank.toml", b"  \n", "is empty"),
    ("broken.json", b"{q: 1", "is not valid JSON"),
    ("broken.toml", b"q = [", "is not valid TOML"),
    ("list.json", b"[1, 2]", "no 'q'"),
    ("noq.json", b'{"rate": 500}', "no 'q'"),
    ("text.json", b'{"q": "abc"}', "is not a leap sequence"),
    (None, None, "is a directory, not a file"),
    ("missing.json", None, "sequence file not found"),
])
def test_unreadable_sequence_files_are_one_line_errors_naming_the_file(tmp_path, name, content,
                                                                        message):
    path = tmp_path / (name or "dir.json")
    if name is None:
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(HexleapError) as exc:
        LeapSequence.load(path)
    text = str(exc.value)
    assert message in text and str(path) in text and "\n" not in text, text


def test_mirror_twice_is_identity_and_swaps_tripods():
    s = _seq()
    m = s.mirrored()
    assert np.array_equal(m.mirrored().q, s.q)
    fl, fr = s.legs.index("front_left"), s.legs.index("front_right")
    assert np.array_equal(m.q[:, fl], s.q[:, fr])


def test_unwrap_shifts_whole_turns_only():
    s = _seq()
    q = s.unwrapped_to(s.q[0] + 2 * math.pi * np.array([3, -1, 0, 2, 5, 1]) + 0.1)
    k = (q - s.q) / (2 * math.pi)
    assert np.allclose(k, np.round(k)) and np.allclose(q[0] - s.q[0] - 0.0, np.round(k[0]) * 2 * math.pi)


@pytest.mark.parametrize("G", GAITS, ids=["overlapping stances", "flight phase"])
def test_nominal_angles_match_the_buehler_clock(G):
    c = BuehlerClock(G)
    t = c.a.t0 + G.period  # a steady-state tripod-A touch-down
    c.a.reference(t - 1e-9)
    qa, _ = c.a.reference(t)
    qb, wb = c.b.reference(t)
    a, b, w = nominal_tripod_angles(G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    wrap = lambda x: (x + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
    assert wrap(qa - a) == pytest.approx(0, abs=1e-9)
    assert wrap(qb - b) == pytest.approx(0, abs=1e-9) and wb == pytest.approx(w)


def test_sequence_starts_at_the_legs_and_recirculates_forward():
    s = _seq()
    a, b, _ = nominal_tripod_angles(G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    fl, fr = s.legs.index("front_left"), s.legs.index("front_right")
    assert s.q[0, fl] == pytest.approx(a) and s.q[0, fr] == pytest.approx(b)
    # legs never turn backward (no reversal through the ground)
    assert (np.diff(s.q, axis=0) >= -1e-12).all()


LANDING = SequenceKnots(t_release2=0.22, hold2=0.01, t_land=0.5, land_angle=-40.0,
                        t_resume=0.675, b_start=0.05, release2_front=15.0, release2_hind=-10.0)


def _pairs(s):
    return [(s.legs.index(f"{p}_left"), s.legs.index(f"{p}_right"))
            for p in ("front", "middle", "hind")]


def test_six_leg_landing_moves_left_and_right_alike_in_the_flight():
    # from the end of the hold to the landing every left leg moves exactly as its right
    # partner (same angle modulo whole turns, same speed): no left-right difference of leg
    # motion to exchange yaw or roll momentum with the body, and all six land together
    s = sequence_for_gait(LANDING, G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    t = s.t
    flight = (t >= LANDING.t_release2 + LANDING.hold2) & (t <= LANDING.t_land)
    for i, j in _pairs(s):
        turns = (s.q[flight, i] - s.q[flight, j]) / (2 * math.pi)
        assert np.allclose(turns, np.round(turns[0]), atol=1e-9)
    at_land = int(round(LANDING.t_land * s.rate))
    turns = (s.q[at_land] - math.radians(LANDING.land_angle)) / (2 * math.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-9)
    # before the landing the tripods do differ (B starts late): the test can fail
    early = t < LANDING.t_release2
    assert any(not np.allclose(np.diff(s.q[early, i] - s.q[early, j]), 0) for i, j in _pairs(s))


def test_six_leg_landing_resumes_the_clock_forward_only():
    s = sequence_for_gait(LANDING, G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    a, b, _ = nominal_tripod_angles(G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    wrap = lambda x: (x + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
    fl, fr = s.legs.index("front_left"), s.legs.index("front_right")
    at_land = int(round(LANDING.t_land * s.rate))
    assert wrap(s.q[-1, fl] - a) == pytest.approx(0, abs=1e-9)
    assert wrap(s.q[-1, fr] - b) == pytest.approx(0, abs=1e-9)
    # A goes a whole turn round over the top, B on in its stance (the clock's slow swing)
    assert s.q[-1, fl] - s.q[at_land, fl] == pytest.approx(2 * math.pi, abs=1e-9)
    assert 0 < s.q[-1, fr] - s.q[at_land, fr] < math.pi
    assert (np.diff(s.q, axis=0) >= -1e-12).all()


def test_landing_time_outside_release_and_resume_is_an_error():
    with pytest.raises(HexleapError, match="t_land"):
        sequence_for_gait(SequenceKnots(t_release2=0.22, t_land=0.2, t_resume=0.6),
                          G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)


BACKSWING = SequenceKnots(t_release2=0.22, hold2=0.06, t_land=0.36, land_angle=-10.0,
                          release2=100.0, t_resume=0.7, b_start=0.05, release2_front=25.0,
                          release2_hind=8.0, land_backward=2.0, land_stagger=0.07)


def test_backward_landing_swings_front_and_middle_under_the_body_hind_over_the_top():
    # land_backward = 2: the front and middle pairs go back from their release to the landing
    # angle (through "down"), the hind pair forward over the top; each pair leaves its hold
    # and arrives land_stagger after the pair ahead of it; left and right alike
    k = BACKSWING
    s = sequence_for_gait(k, G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    t, r = s.t, math.radians
    for n, (i, j) in enumerate(_pairs(s)):
        t0 = k.t_release2 + k.hold2 + n * k.land_stagger
        t1 = k.t_land + n * k.land_stagger
        swing = (t >= t0) & (t <= t1)
        i0, i1 = int(round(t0 * s.rate)), int(round(t1 * s.rate))
        for leg in (i, j):
            d = s.q[i1, leg] - s.q[i0, leg]
            rel = k.release2 + (k.release2_front, 0.0, k.release2_hind)[n]
            if n < 2:  # back through down: rel -> land_angle the short way back
                assert d == pytest.approx(r(k.land_angle - rel), abs=1e-9)
                assert (np.diff(s.q[swing, leg]) <= 1e-12).all()
            else:      # on over the top
                assert d == pytest.approx(r(k.land_angle - rel + 360.0), abs=1e-9)
                assert (np.diff(s.q[swing, leg]) >= -1e-12).all()
            # held before its own swing (a later pair waits longer)
            assert s.q[i0, leg] == pytest.approx(s.q[int(round((k.t_release2 + 0.002)
                                                                * s.rate)), leg], abs=1e-9)
        turns = (s.q[swing, i] - s.q[swing, j]) / (2 * math.pi)
        assert np.allclose(turns, np.round(turns[0]), atol=1e-9)


def test_backward_landing_still_resumes_the_clock():
    s = sequence_for_gait(BACKSWING, G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    a, b, _ = nominal_tripod_angles(G.period, G.slow_duration, G.slow_angle_deg, G.offset_deg)
    wrap = lambda x: (x + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
    for leg in s.legs:
        j = s.legs.index(leg)
        want = a if leg in ("front_left", "middle_right", "hind_left") else b
        assert wrap(s.q[-1, j] - want) == pytest.approx(0, abs=1e-9)
        # after its landing arrival every leg only goes forward (the clock's direction)
        n = ("front", "middle", "hind").index(leg.split("_")[0])
        after = s.t >= BACKSWING.t_land + n * BACKSWING.land_stagger
        assert (np.diff(s.q[after, j]) >= -1e-12).all()


@pytest.mark.parametrize("change, match", [
    ({"land_backward": 4.0}, "land_backward"),
    ({"land_stagger": -0.01}, "land_stagger"),
    ({"land_stagger": 0.2}, "hind legs"),
    ({"t_land": 0.0, "land_stagger": 0.05}, "land_stagger"),
])
def test_bad_landing_knots_are_errors(change, match):
    from dataclasses import replace
    with pytest.raises(HexleapError, match=match):
        replace(BACKSWING, **change).check()


@pytest.mark.parametrize("rounding", [-3e-13, 0.0, 3e-13])
def test_tick_table_reads_what_the_robot_reads_whatever_the_trigger_rounding(rounding):
    """The robot reads its references at its accumulated clock; the sagittal model tabulates
    them at tick x dt. A trigger time a rounding error off a tick must not shift the model's
    speeds (the PD law's damping term) by a segment."""
    from hexleap.control.leap_controller import LeapReference
    from hexleap.model.sagittal.control import HipReferences
    s = _seq()
    dt = 1.0 / s.rate
    t = 0.0
    for _ in range(2317):  # the robot's clock, accumulated tick by tick to its trigger
        t += dt
    t_trigger = t + rounding
    ref = LeapReference.start(s, s, "A", t_trigger, s.q[0], G)
    n = int(0.8 * s.resume_time * s.rate)
    table = HipReferences.of_leap(ref, 2317 * dt, (2317 + n) * dt, dt)
    robot_t = t_trigger
    for j in range(n):
        q, w = ref.reference(robot_t + 1e-12)  # the robot's reads, a hair after each node
        assert np.allclose(table.q[j], q, atol=1e-9) and np.allclose(table.w[j], w, atol=1e-6)
        robot_t += dt
    # just before a node reads the node's segment, just after it too
    k = 37
    assert np.array_equal(s.reference(k / s.rate - 1e-13)[1], s.reference(k / s.rate + 1e-13)[1])
