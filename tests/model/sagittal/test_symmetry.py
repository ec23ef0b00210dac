"""Symmetries the model must keep: a state and its tripod mirror (left and right legs
exchanged) give mirrored runs, and three lumped pairs are the six-leg model when both legs of
every pair move alike."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hexleap.control.buehler_clock import GaitParams
from hexleap.model.sagittal import (HipReferences, SagittalState, Stop, build_model, simulate,
                                    table_control)
from hexleap.model.sagittal.bench import standing_leap

GAIT = GaitParams()
RUN_S = 0.4
MIRROR = [3, 4, 5, 0, 1, 2]


@pytest.fixture(scope="module")
def leap(model, params):
    state, control = standing_leap(params, model, GAIT)
    rng = np.random.default_rng(5)  # unequal legs: every pair differs
    state = replace(state, hip=state.hip + rng.normal(0, 0.05, 6),
                    rim=rng.normal(0, 0.01, (6, 5)), hip_rate=rng.normal(0, 2.0, 6))
    return state, control


def _same(a, b):
    ta, tb = a.trajectory, b.trajectory
    return max(np.abs(getattr(ta, k) - getattr(tb, k)).max()
               for k in ("x", "z", "vx", "vz", "pitch", "pitch_rate"))


def test_a_state_and_its_mirror_give_mirrored_runs(model, leap):
    """Left and right exchanged, the roll reversed: the same run in the plane, the roll
    mirrored."""
    state, control = leap
    state = replace(state, roll=0.02, roll_rate=0.5)
    refs = control.references
    mirrored = HipReferences(refs.first_tick, refs.q[:, MIRROR], refs.w[:, MIRROR],
                             refs.control_dt)
    a = simulate(model, state, 0.0, control, Stop(RUN_S))
    b = simulate(model, state.mirrored(), 0.0, table_control(mirrored, GAIT), Stop(RUN_S))
    assert len(a.flights) >= 2  # it leaves the ground: contacts, slips and flights
    assert _same(a, b) < 1e-7
    assert np.abs(a.trajectory.hip - b.trajectory.hip[:, MIRROR]).max() < 1e-7
    assert np.abs(a.trajectory.fn - b.trajectory.fn[:, MIRROR]).max() < 1e-3
    assert [f.liftoff for f in a.flights] == pytest.approx([f.liftoff for f in b.flights])
    assert a.trajectory.roll.min() < -0.03 and a.trajectory.roll.max() > 0.03  # both ways
    assert np.abs(a.trajectory.roll + b.trajectory.roll).max() < 1e-9
    assert np.abs(a.trajectory.roll_rate + b.trajectory.roll_rate).max() < 1e-7


def test_lumped_pairs_are_the_six_leg_model_when_the_pairs_move_alike(model, params, leap):
    state, control = leap
    pair = [0, 1, 2, 0, 1, 2]  # each right leg as its left one
    state = replace(state, hip=state.hip[pair], rim=state.rim[pair],
                    hip_rate=state.hip_rate[pair], rim_rate=state.rim_rate[pair])
    refs = control.references
    alike = HipReferences(refs.first_tick, refs.q[:, pair], refs.w[:, pair], refs.control_dt)
    lumped = model.with_settings(lumped_pairs=True)
    six = simulate(model, state, 0.0, table_control(alike, GAIT), Stop(RUN_S))
    three_state = SagittalState(state.x, state.z, state.pitch, state.hip[:3], state.rim[:3],
                                hip_rate=state.hip_rate[:3], rim_rate=state.rim_rate[:3])
    three = simulate(lumped, three_state, 0.0, table_control(alike, GAIT), Stop(RUN_S))
    assert len(six.flights) >= 2
    assert _same(six, three) < 1e-7
    assert np.abs(six.trajectory.hip[:, :3] - three.trajectory.hip).max() < 1e-7
    # the pair's two legs carry what the lumped leg carries
    tr6, tr3 = six.trajectory, three.trajectory
    assert np.abs(tr6.fn[:, :3] + tr6.fn[:, 3:] - tr3.fn).max() < 1e-4


def test_lumping_is_exact_for_rigid_legs_too(params):
    from hexleap.robot.config import ModelConfig
    six = build_model(params, ModelConfig(leg_variant="rigid"))
    three = six.with_settings(lumped_pairs=True)
    state, control = standing_leap(params, six, GAIT)
    pair = [0, 1, 2, 0, 1, 2]
    refs = control.references
    alike = HipReferences(refs.first_tick, refs.q[:, pair], refs.w[:, pair], refs.control_dt)
    s6 = replace(state, hip=state.hip[pair])
    s3 = SagittalState(s6.x, s6.z, s6.pitch, s6.hip[:3], np.zeros((3, 0)))
    a = simulate(six, s6, 0.0, table_control(alike, GAIT), Stop(RUN_S))
    b = simulate(three, s3, 0.0, table_control(alike, GAIT), Stop(RUN_S))
    assert _same(a, b) < 1e-7
