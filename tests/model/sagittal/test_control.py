"""The model's hips are driven as the robot's: PDVoltage's law to the last bit, the
LeapController's references at every tick (tripod B's mirrored, the resumed clock after the
sequence), and a PD-held leg settles at its reference."""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.control.buehler_clock import GaitParams, PDVoltage
from hexleap.control.leap_controller import LeapController, sequence_from_knots
from hexleap.model.sagittal import (HipReferences, SagittalState, Stop, leap_control, simulate,
                                    table_control)
from hexleap.model.sagittal.control import pd_voltages
from hexleap.planning.leap_sequence import SequenceKnots
from hexleap.robot.constants import LEGS

GAIT = GaitParams()
DT = 0.002


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_pd_law_is_pdvoltage(model, seed):
    rng = np.random.default_rng(seed)
    kp, kd, supply = rng.uniform(20, 200), rng.uniform(0, 5), 24.0
    q_ref, w_ref = rng.uniform(-3, 3, 6), rng.uniform(-50, 50, 6)
    q, qd = np.zeros(model.nv), np.zeros(model.nv)
    q[model.hip_dofs], qd[model.hip_dofs] = rng.uniform(-3, 3, 6), rng.uniform(-50, 50, 6)
    volt = np.zeros(6)
    pd_voltages(kp, kd, supply, q_ref, w_ref, q, qd, model.leg_i, volt)
    expected = PDVoltage(kp, kd, supply)(q_ref, w_ref, q[model.hip_dofs], qd[model.hip_dofs])
    assert np.array_equal(volt, expected)  # the same arithmetic: equal to the last bit
    assert (np.abs(expected) == supply).any() or seed  # the clip is exercised


@pytest.mark.parametrize("lead", ["A", "B"])
def test_the_references_are_the_leap_controllers_at_every_tick(model, lead):
    """A leap on the default knots (B's own sequence for a B lead: the controller mirrors
    it): from the trigger to past the sequence's resume time, the PD on the tabulated
    references gives the controller's voltages."""
    seq_a = sequence_from_knots(SequenceKnots(), GAIT)
    seq_b = sequence_from_knots(SequenceKnots(a_release1=50.0), GAIT)
    ctl = LeapController(GAIT, seq_a, 24.0, trigger_time=0.3, sequence_b=seq_b)
    rng = np.random.default_rng(1)
    k = 0  # ticks at k DT, as the table's (the robot's clock sums its steps: 1e-15 s apart)
    if lead == "A":  # the time trigger: tripod A's first touch-down after 0.3 s
        while ctl.leap_reference is None:
            ctl.step(k * DT, np.zeros(6), np.zeros(6), None)
            k += 1
    else:  # the regulation's trigger on a B touch-down, as the controller starts it
        ctl._start_leap(0.0, "B")
        k += 1
    ref = ctl.leap_reference
    assert ctl.lead_tripod == lead
    t_end = ref.t_trigger + ref.sequence.resume_time + 0.2
    refs = HipReferences.of_leap(ref, k * DT, t_end, DT)
    q, qd = np.zeros(model.nv), np.zeros(model.nv)
    volt = np.zeros(6)
    while k * DT < t_end - 1e-9:
        qh, wh = rng.uniform(-1, 1, 6), rng.uniform(-10, 10, 6)
        expected = ctl.step(k * DT, qh, wh, None).copy()
        q[model.hip_dofs], qd[model.hip_dofs] = qh, wh
        j = k - refs.first_tick
        pd_voltages(GAIT.kp, GAIT.kd, 24.0, refs.q[j], refs.w[j], q, qd, model.leg_i, volt)
        assert np.array_equal(volt, expected), k
        k += 1
    assert ctl.state == "running"  # the resumed clock was reached
    mirrored = seq_b.mirrored().q if lead == "B" else seq_a.q
    assert np.allclose(np.remainder(refs.q[0] - mirrored[1], 2 * np.pi), 0.0, atol=1e-9) \
        or np.allclose(np.remainder(refs.q[0] - mirrored[1], 2 * np.pi), 2 * np.pi, atol=1e-9)


def test_a_pd_held_leg_settles_at_its_reference(model, params):
    """In the air, each hip PD-held at its own angle: every leg gets there and stops."""
    target = np.array([0.4, -0.3, 0.2, -0.5, 0.1, 0.6])
    control = table_control(HipReferences.hold(target, 0.0, 0.4, DT), GAIT)
    run = simulate(model, SagittalState.at_rest(model, z=3.0), 0.0, control, Stop(0.4))
    tr = run.trajectory
    last = tr.t >= tr.t[-1] - 0.02
    # the robot's 500 Hz PD on the rotor chatters at half the tick rate (as the robot's): the
    # angle sits at the reference, the rate averages out
    assert np.abs(tr.hip[last] - target).max() < 2e-3
    assert np.abs(tr.hip_rate[last].mean(axis=0)).max() < 0.5
    early = run.trajectory.voltage[1]
    assert np.abs(early).max() == pytest.approx(params.motor.voltage)  # the supply's clip


def test_a_run_between_ticks_holds_the_voltage_in_progress(model, params):
    """Started mid-tick with a given voltage, the model holds it until the next tick."""
    ref = HipReferences.hold(0.0, 0.0, 0.1, DT)
    state = SagittalState.at_rest(model, z=3.0)
    run = simulate(model, state, 0.001, table_control(ref, GAIT), Stop(0.01),
                   voltage0=np.full(6, 12.0))
    tr = run.trajectory
    assert tr.t[0] == pytest.approx(0.001) and tr.t[1] == pytest.approx(0.002)
    assert tr.voltage[0] == pytest.approx(np.full(6, 12.0))
    assert np.abs(tr.voltage[1]).max() < 12.0


def test_leap_control_tabulates_the_robot_legs_in_order(model):
    seq = sequence_from_knots(SequenceKnots(), GAIT)
    ctl = LeapController(GAIT, seq, 24.0, trigger_time=0.0)
    t = 0.0
    while ctl.leap_reference is None:
        ctl.step(t, np.zeros(6), np.zeros(6), None)
        t += DT
    c = leap_control(ctl.leap_reference, GAIT, t, t + 0.1, DT)
    assert c.references.q.shape[1] == len(LEGS)
    assert c.kp == GAIT.kp and c.kd == GAIT.kd
