"""The hip motor: a brushed DC motor with gearhead, the paper's eq. (8), with a current limit.

    tau = (V - k_b N_g omega) k_t N_g E_g / R,   |V| <= V_s

MuJoCo's native ``dcmotor`` actuator (stateless: no inductance, no thermal model) computes
tau = N (K / R') (V - K N omega) in C every physics step, with ``gear`` = N. It has no gear
efficiency, so the robot uses K = k_b and an effective resistance R' = R k_b / (k_t E_g): then
N K / R' = k_t N_g E_g / R and the back-EMF term is k_b N_g omega, which is eq. (8) exactly for
any k_t, k_b and E_g. The supply limit is the actuator's ``ctrlrange`` = [-V_s, V_s].

The motor driver limits the winding current to I_max (``[motor] current_limit``), so the
output torque never exceeds k_t N_g E_g I_max in either direction (also when the leg is
back-driven, where eq. (8) alone would give several times the stall torque). In MuJoCo that is
the actuator's ``forcerange``, which clamps the actuator force *before* the gear (the motor
side, verified against MuJoCo 4.0.1): forcerange = +-k_t E_g I_max, hence +-k_t E_g N_g I_max
at the hip. With R' as above, the clamped actuator force K (V - K N omega) / R' is
k_t E_g I, so the clamp is exactly the current clip.
"""

from __future__ import annotations

import numpy as np

from hexleap.model.motor import motor_torque, torque_limit
from hexleap.params import RobotParams


def dcmotor_constants(p: RobotParams) -> tuple[float, float]:
    """(K [V s/rad], R' [ohm]) for MuJoCo's dcmotor so that it reproduces eq. (8)."""
    m = p.motor
    k = m.back_emf_constant
    return k, m.resistance * k / (m.torque_constant * m.gear_efficiency)


def force_limit(p: RobotParams) -> float:
    """The dcmotor actuator's ``forcerange`` bound [N m, motor side]: k_t E_g I_max."""
    m = p.motor
    return m.torque_constant * m.gear_efficiency * m.current_limit


def hip_torque_limit(p: RobotParams) -> float:
    """Largest hip torque the driver allows [N m]: k_t E_g N_g I_max (the model's
    :func:`hexleap.model.motor.torque_limit`, the one place this is computed)."""
    return torque_limit(p)


def eq8_torque(p: RobotParams, voltage, speed):
    """What the robot's motor gives: the model's eq. (8) with the current clip
    (:func:`hexleap.model.motor.motor_torque`) at the terminal voltage the supply allows
    (|V| <= V_s, the actuator's ``ctrlrange``); output torque [N m] at output speed [rad/s]."""
    return motor_torque(p, np.clip(voltage, -p.motor.voltage, p.motor.voltage), speed)
