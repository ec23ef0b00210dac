"""The hip drive: the paper's eq. (8) with the driver's current limit, and the inertia a leg
carries on its hip axis.

Eq. (8): ``tau = k_t N_g E_g i`` with ``i = (V - k_b N_g w) / R``, w the leg's speed relative
to the body. The driver limits the current, ``|i| <= I_max`` ([motor] current_limit), so the
output torque saturates at ``k_t N_g E_g I_max`` whichever way the motor turns. (A real H-bridge
cannot hold a back-driven motor whose back-EMF exceeds the supply below
``(k_b N_g w - V)/R``; the legs of these leaps never reach that speed: the robot's MuJoCo
actuator force range applies the same limit.)
"""

from __future__ import annotations

import numpy as np

from hexleap.params import RobotParams


def motor_current(params: RobotParams, voltage, speed, *, limit: bool = True):
    """Motor current [A] at terminal ``voltage`` [V] and output ``speed`` [rad/s] (relative
    to the body), clipped at +-I_max unless ``limit`` is False. Vectorised (numpy)."""
    m = params.motor
    i = (np.asarray(voltage, dtype=float) - m.back_emf_constant * m.gear_ratio
         * np.asarray(speed, dtype=float)) / m.resistance
    return np.clip(i, -m.current_limit, m.current_limit) if limit else i


def motor_torque(params: RobotParams, voltage, speed, *, limit: bool = True):
    """Output torque [N m] of one hip motor, eq. (8) with the current limit. Vectorised."""
    m = params.motor
    return m.torque_constant * m.gear_ratio * m.gear_efficiency * motor_current(
        params, voltage, speed, limit=limit)


def torque_limit(params: RobotParams) -> float:
    """|tau| at the current limit [N m]: k_t N_g E_g I_max (the MuJoCo actuator's range)."""
    m = params.motor
    return m.torque_constant * m.gear_ratio * m.gear_efficiency * m.current_limit


def leg_inertia_about_hip(params: RobotParams) -> float:
    """Moment of inertia of one leg about its hip axis [kg m^2], the leg a thin half-circle
    rim of mass m_l and radius r whose centre is e = r - r_s from the hip:
    m_l r^2 about the centre, minus m_l (2r/pi)^2 to its centroid, plus m_l |centroid - hip|^2
    = m_l ((2r/pi)^2 + e^2): in all m_l (r^2 + e^2)."""
    r, e = params.leg.radius, params.hip_to_centre
    return params.leg.mass * (r * r + e * e)


def reflected_rotor_inertia(params: RobotParams) -> float:
    """N_g^2 J_r [kg m^2]: the rotor and gearhead as the leg feels them (relative to the body)."""
    return params.motor.gear_ratio ** 2 * params.motor.rotor_inertia


__all__ = ["motor_current", "motor_torque", "torque_limit", "leg_inertia_about_hip",
           "reflected_rotor_inertia"]
