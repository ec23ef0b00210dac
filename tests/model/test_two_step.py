"""The two-step chain: the second stance starts where the first flight's COM falls to the
second touch-down height, with the state ballistic flight gives there."""

import math

import pytest

from hexleap.errors import HexleapError
from hexleap.model.two_step import SECOND_Z0, first_step, second_touchdown_state
from hexleap.params import G, default_params


@pytest.fixture(scope="module")
def first():
    r = first_step(default_params())
    assert r.ok, r.reason
    return r


@pytest.mark.parametrize("z0", [SECOND_Z0, 0.085, 0.105])
def test_flight_conserves_energy_from_first_takeoff_to_second_touchdown(first, z0):
    p = default_params()
    m = p.body.mass
    to = first.takeoff
    td = second_touchdown_state(first, z0)
    e_takeoff = 0.5 * m * (to["vx"] ** 2 + to["vz"] ** 2) + m * G * to["z"]
    e_touchdown = 0.5 * m * (td.vx ** 2 + td.vz ** 2) + m * G * td.z
    assert e_touchdown == pytest.approx(e_takeoff, rel=1e-12)
    assert td.vz < 0  # it arrives falling
    # no torque in flight (eq. 14): the pitch rate is carried over
    assert math.degrees(td.pitch_rate) == pytest.approx(to["pitch_rate_deg_s"], rel=1e-12)


def test_lower_touchdown_means_faster_fall(first):
    assert second_touchdown_state(first, 0.085).vz < second_touchdown_state(first, 0.105).vz


def test_touchdown_above_the_apex_is_an_error(first):
    with pytest.raises(HexleapError, match="apex"):
        second_touchdown_state(first, first.apex_z + 0.01)
