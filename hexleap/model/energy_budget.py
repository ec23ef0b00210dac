"""What a leap demands against what the motors can give: the energy budget of one step.

A step that travels ``step_distance`` from touch-down to the next touch-down, with a stance of
``stance_time`` at a mean forward speed, flies the rest of the way ballistically; a flight that
rises ``rise`` above its take-off height and lands at that height needs a vertical take-off
speed sqrt(2 g rise) and a forward speed (flight distance) / (flight time). The motors can give
at most their peak mechanical power, V^2 E_g / (4 R) per motor when k_t = k_b (eq. 8 at half the
no-load speed), for the whole stance.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.params import G, RobotParams


@dataclass(frozen=True)
class EnergyBudget:
    takeoff_vx: float            # m/s, forward take-off speed the flight needs
    takeoff_vz: float            # m/s, vertical take-off speed the rise needs
    takeoff_kinetic_j: float     # J, translational kinetic energy at take-off
    run_in_kinetic_j: float      # J, kinetic energy brought in from running
    needed_from_motors_j: float  # J, take-off minus run-in (what the stance must add)
    motor_peak_power_w: float    # W, per motor: V^2 E_g / (4 R) at k_t = k_b
    motors: int                  # motors thrusting
    motor_max_work_j: float      # J, all motors at peak power for the whole stance

    def as_dict(self) -> dict:
        return asdict(self)


def energy_budget(params: RobotParams, *, step_distance: float, rise: float, stance_time: float,
                  motors: int, run_in_speed: float | None = None) -> EnergyBudget:
    """Energy budget of one step; distances in m, times in s (see the module docstring).

    The stance covers ``stance_time`` at the mean of the run-in and take-off forward speeds;
    the flight covers the rest of ``step_distance``.
    """
    for name, v, unit in (("step_distance", step_distance, "m"), ("rise", rise, "m"),
                          ("stance_time", stance_time, "s")):
        check_number(name, v, lo=0.0, lo_open=True, unit=unit)
    check_number("motors", motors, integer=True, lo=1)
    v_in = params.running.forward_speed if run_in_speed is None else run_in_speed
    vz = math.sqrt(2 * G * rise)
    t_flight = 2 * vz / G
    # step = stance_time (v_in + vx)/2 + t_flight vx  ->  solve for vx
    vx = (step_distance - 0.5 * stance_time * v_in) / (0.5 * stance_time + t_flight)
    if vx <= 0:
        raise HexleapError(f"step_distance = {step_distance} m is covered by the stance alone")
    m = params.body.mass
    ke = 0.5 * m * (vx ** 2 + vz ** 2)
    ke_in = 0.5 * m * v_in ** 2
    mot = params.motor
    # eq. (8): P = tau w peaks at half the no-load speed: V^2 k_t E_g / (4 R k_b)
    p_peak = mot.voltage ** 2 * mot.torque_constant * mot.gear_efficiency / (
        4 * mot.resistance * mot.back_emf_constant)
    return EnergyBudget(vx, vz, ke, ke_in, ke - ke_in, p_peak, motors,
                        motors * p_peak * stance_time)
