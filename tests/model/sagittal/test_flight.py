"""Free flight with the motors off and no damping: the robot keeps its energy and its linear
momentum, and its centre of mass falls at g, whatever its legs do."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexleap.model.sagittal import SagittalSettings, Stop, build_model, motors_off, simulate
from hexleap.model.sagittal.state import energy, outputs
from hexleap.model.sagittal.structure import D_DAMPING
from hexleap.params import G
from hexleap.robot.config import ModelConfig

FLIGHT_S = 0.3


def undamped(params, leg: str, h: float, roll: bool = True):
    m = build_model(params, ModelConfig(leg_variant=leg, timestep=h), SagittalSettings(roll=roll))
    f = m.dof_f.copy()
    f[:, D_DAMPING] = 0.0
    return dataclasses.replace(m, dof_f=f)


def fly(model, state):
    run = simulate(model, state, 0.0, motors_off(), Stop(FLIGHT_S))
    assert not run.flights or run.flights[0].takeoff is None  # never touched anything
    assert not any(run.contact_intervals.values())
    return run


def drift(model, state, run):
    e0, e1 = energy(model, state), energy(model, run.final)
    return (sum(e1.values()) - sum(e0.values())) / e0["kinetic"]


@pytest.mark.parametrize("leg, h, tol, roll, vx_tol", [
    ("rigid", 0.00025, 0.01, True, 2e-4), ("rigid", 0.00025, 0.01, False, 2e-4),
    ("flexible", 0.000125, 0.005, True, 4e-4), ("flexible", 0.000125, 0.005, False, 2e-4)])
def test_energy_momentum_and_the_fall_at_g(params, random_state, leg, h, tol, roll, vx_tol):
    """Legs spinning at up to 30 rad/s, rims ringing: the semi-implicit step keeps the
    energy to first order in h, the momentum to a few 1e-4 of the speed and the COM at -g.
    (With roll the rims' ringing also rolls the body, a stiffer coupled motion: the momentum's
    drift, first order in h, is 3.4e-4 at 0.125 ms, 1.1e-4 at 0.0625 ms.)"""
    model = undamped(params, leg, h, roll)
    state = random_state(model, params, 11, z=2.0)
    run = fly(model, state)
    assert abs(drift(model, state, run)) < tol
    o0, o1 = outputs(model, state), outputs(model, run.final)
    assert o1["vx"] == pytest.approx(o0["vx"], abs=vx_tol)
    assert (o1["vz"] - o0["vz"]) / (run.t_end - 0.0) == pytest.approx(-G, rel=2e-4)
    tr = run.trajectory
    assert 2 * np.polyfit(tr.t, tr.z, 2)[0] == pytest.approx(-G, rel=1e-4)


def test_the_energy_error_is_first_order_in_the_timestep(params, random_state):
    errs = []
    for h in (0.00025, 0.000125):
        model = undamped(params, "rigid", h)
        state = random_state(model, params, 11, z=2.0)
        errs.append(drift(model, state, fly(model, state)))
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.15)
