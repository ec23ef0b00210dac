"""The leap's events read from a tick record (hexleap.sim.leap_analysis.analyse)."""

import math
from types import SimpleNamespace

import pytest

from hexleap.control.leap_controller import FIRST_STEP
from hexleap.planning.leap_sequence import LeapSequence
from hexleap.sim.leap_analysis import LeapTrialResult, TickRecord, analyse

DT = 0.002


def _record(on_ground) -> TickRecord:
    """A robot moving at 1 m/s, level and upright; ``on_ground(t)`` says whether the tick
    touched the ground (contacts at the COM's x)."""
    rec = TickRecord()
    for k in range(400):
        t = k * DT
        x = 1.0 + t
        on = on_ground(t)
        for name, v in (("t", t), ("x", x), ("z", 0.12), ("vx", 1.0), ("vz", 0.0),
                        ("pitch", 0.0), ("rate", 0.0), ("up", 1.0), ("front", x + 0.235),
                        ("y", 0.0), ("yaw", 0.0)):
            getattr(rec, name).append(v)
        rec.ground_lo.append(x if on else math.nan)
        rec.ground_hi.append(x if on else math.nan)
        rec.ground_first.append(t if on else math.nan)
        rec.ground_first_x.append(x if on else math.nan)
        rec.ground_last.append(t + DT / 2 if on else math.nan)
        rec.last_contact.append((x, 0.12, 1.0, 0.0, 0.0, 0.0) if on else None)
        rec.shell_first.append(math.nan)
    return rec


def _analysed(on_ground) -> LeapTrialResult:
    seq = LeapSequence.load("experiments/sequences/hurdle.json")
    ctl = SimpleNamespace(transitions=[{"state": FIRST_STEP, "t": 0.0}])
    res = LeapTrialResult()
    analyse(res, _record(on_ground), ctl, seq, near=1.3, far=1.32, nominal_speed=0.6)
    return res


def _stance_ticks(t: float) -> bool:
    """Trigger stance to 0.08 s, first flight to 0.17 s, second stance to 0.25 s, second
    flight to 0.5 s, then on the ground."""
    return t < 0.08 - 1e-9 or 0.17 - 1e-9 < t < 0.25 - 1e-9 or t > 0.5 - 1e-9


def test_a_bounce_before_the_second_lift_off_is_not_the_second_touch_down():
    """A stance can leave the floor for a tick (shorter than a flight) and touch once more
    before it lifts off: the second touch-down is still the first contact after the first
    flight, and the step lengths are measured from it."""
    plain = _analysed(_stance_ticks)
    bounce = _analysed(lambda t: _stance_ticks(t) and not abs(t - 0.244) < 1e-6)
    assert plain.second_touchdown_s == pytest.approx(0.17, abs=DT)
    for res in (plain, bounce):
        assert res.second_touchdown_s == pytest.approx(plain.second_touchdown_s)
        assert res.second_takeoff_s == pytest.approx(0.248 + DT / 2)
        assert res.first_step_distance == pytest.approx(plain.first_step_distance)
        assert res.second_step_distance == pytest.approx(0.33, abs=DT)
