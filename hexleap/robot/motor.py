"""The hip motor: a brushed DC motor with gearhead, the paper's eq. (8).

    tau = (V - k_b N_g omega) k_t N_g E_g / R,   |V| <= V_s

MuJoCo's native ``dcmotor`` actuator (stateless: no inductance, no thermal model) computes
tau = N (K / R') (V - K N omega) in C every physics step, with ``gear`` = N. It has no gear
efficiency, so the robot uses K = k_b and an effective resistance R' = R k_b / (k_t E_g): then
N K / R' = k_t N_g E_g / R and the back-EMF term is k_b N_g omega, which is eq. (8) exactly for
any k_t, k_b and E_g. The supply limit is the actuator's ``ctrlrange`` = [-V_s, V_s].
"""

from __future__ import annotations

import numpy as np

from hexleap.params import RobotParams


def dcmotor_constants(p: RobotParams) -> tuple[float, float]:
    """(K [V s/rad], R' [ohm]) for MuJoCo's dcmotor so that it reproduces eq. (8)."""
    m = p.motor
    k = m.back_emf_constant
    return k, m.resistance * k / (m.torque_constant * m.gear_efficiency)


def eq8_torque(p: RobotParams, voltage, speed):
    """Eq. (8): output torque [N m] for terminal voltage [V] (clipped to the supply) and
    output-shaft speed [rad/s]."""
    m = p.motor
    v = np.clip(voltage, -m.voltage, m.voltage)
    return (v - m.back_emf_constant * m.gear_ratio * np.asarray(speed)) * p.motor_torque_gain
