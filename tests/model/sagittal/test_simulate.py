"""The public run: its record at the control ticks, its flights and contact intervals, and
its stops (a time, some time after a take-off, the landing)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexleap.control.buehler_clock import GaitParams
from hexleap.errors import HexleapError
from hexleap.model.flight import MIN_FLIGHT_S
from hexleap.model.sagittal import Stop, constant_voltage, simulate
from hexleap.model.sagittal.bench import LEAP_S, standing_leap

GAIT = GaitParams()


@pytest.fixture(scope="module")
def leap(model, params):
    state, control = standing_leap(params, model, GAIT)
    return state, control, simulate(model, state, 0.0, control, Stop(LEAP_S))


def test_the_record_is_at_the_500_hz_ticks(leap, model):
    _, _, run = leap
    tr = run.trajectory
    assert np.diff(tr.t) == pytest.approx(0.002)
    assert len(tr.t) == round(LEAP_S / 0.002)
    assert tr.hip.shape == tr.voltage.shape == tr.fn.shape == (len(tr.t), model.nlegs)
    assert np.abs(tr.voltage).max() <= model.params.motor.voltage
    assert run.stop == "time" and run.t_end == pytest.approx(LEAP_S)


def test_flights_are_the_airborne_intervals_of_at_least_4_ms(leap):
    _, _, run = leap
    taken = [f for f in run.flights if f.takeoff is not None]
    assert len(taken) >= 2
    touch = sorted(t for iv in run.contact_intervals.values() for a, b in iv for t in (a, b))
    for f in taken:
        assert f.touchdown is None or f.touchdown - f.liftoff >= MIN_FLIGHT_S - 1e-9
        # nothing touches the floor in a flight; something did just before it
        assert not any(f.liftoff <= t < (f.touchdown or math.inf) for t in touch)
        assert f.takeoff["t"] == pytest.approx(f.liftoff - 0.00025)
        assert any(abs(t - f.takeoff["t"]) < 1e-9 for t in touch)
    assert [f.stance for f in taken] == list(range(1, len(taken) + 1))


def test_a_run_stops_after_its_takeoff_or_at_its_landing(leap, model):
    state, control, full = leap
    first = next(f for f in full.flights if f.takeoff is not None)
    after = simulate(model, state, 0.0, control, Stop(LEAP_S, after_takeoff=0.01))
    assert after.stop == "after_takeoff"
    assert after.t_end == pytest.approx(first.liftoff + 0.01, abs=0.00025)
    land = simulate(model, state, 0.0, control, Stop(LEAP_S, at_landing=True))
    assert land.stop == "landing"
    assert land.t_end == pytest.approx(first.touchdown + 0.00025)
    # the runs are the same run up to their stops
    n = len(land.trajectory.t)
    assert land.trajectory.x == pytest.approx(full.trajectory.x[:n], abs=1e-12)


def test_bad_runs_are_refused(model, leap):
    state, control, _ = leap
    with pytest.raises(HexleapError, match="step grid"):
        simulate(model, state, 0.0001, control, Stop(0.1))
    with pytest.raises(HexleapError, match="voltages"):
        simulate(model, state, 0.0, constant_voltage([1.0, 2.0]), Stop(0.1))
