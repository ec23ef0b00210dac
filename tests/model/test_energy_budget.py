"""Energy budget: the demanded take-off state flies the step; the motor bound is eq. (8)'s."""

import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.model.energy_budget import energy_budget
from hexleap.params import G, default_params

P = default_params()


def test_takeoff_state_covers_the_step_and_the_rise():
    b = energy_budget(P, step_distance=0.74, rise=0.1, stance_time=0.067, motors=6)
    t_flight = 2 * b.takeoff_vz / G
    apex = b.takeoff_vz ** 2 / (2 * G)
    stance = 0.067 * (P.running.forward_speed + b.takeoff_vx) / 2
    assert apex == pytest.approx(0.1)
    assert stance + b.takeoff_vx * t_flight == pytest.approx(0.74)


def test_peak_power_is_the_maximum_of_eq_8_over_speed():
    b = energy_budget(P, step_distance=0.43, rise=0.05, stance_time=0.08, motors=3)
    w = np.linspace(0, P.no_load_speed, 20001)
    tau = P.stall_torque - P.motor_damping * w  # eq. (8) at full voltage
    assert b.motor_peak_power_w == pytest.approx((tau * w).max(), rel=1e-6)
    assert b.motor_max_work_j == pytest.approx(3 * 0.08 * b.motor_peak_power_w)


def test_bad_budget_input_names_the_value():
    with pytest.raises(HexleapError, match="rise"):
        energy_budget(P, step_distance=0.7, rise=-0.1, stance_time=0.07, motors=6)
