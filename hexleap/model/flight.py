"""The flight after the last lift-off (eq. 14): a ballistic COM and a constant pitch rate, in
closed form, back down to the touch-down height; the body shell's lowest point."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hexleap.model.stance_dynamics import (
    LEG_ANGLE,
    LEG_RATE,
    MOTOR_WORK,
    PITCH,
    PITCH_RATE,
    VX,
    VZ,
    X,
    Z,
)
from hexleap.model.touchdown import TouchdownState
from hexleap.params import G as GRAVITY
from hexleap.params import RobotParams

MIN_FLIGHT_S = 0.004
"""An airborne interval shorter than this [s] (two control ticks) is contact chatter, not a
flight: the robot trial's flights (:mod:`hexleap.sim.leap_analysis`) and the sagittal
model's."""


def ballistic(y0: np.ndarray, tt: np.ndarray) -> np.ndarray:
    """States a time ``tt`` after ``y0`` in flight (eq. 14: ballistic COM, constant pitch
    rate)."""
    y = np.repeat(np.asarray(y0)[None, :], len(tt), axis=0)
    y[:, X] = y0[X] + y0[VX] * tt
    y[:, Z] = y0[Z] + y0[VZ] * tt - 0.5 * GRAVITY * tt ** 2
    y[:, PITCH] = y0[PITCH] + y0[PITCH_RATE] * tt
    y[:, VZ] = y0[VZ] - GRAVITY * tt
    y[:, LEG_ANGLE:LEG_ANGLE + 3] = y0[LEG_ANGLE:LEG_ANGLE + 3] + np.outer(
        tt, y0[LEG_RATE:LEG_RATE + 3])
    return y


def body_lowest_z(params: RobotParams, y: np.ndarray) -> np.ndarray:
    """Lowest point of the body shell (a box centred on the COM) for states y (n, N_STATE)."""
    hl, ht = params.body.length / 2, params.body.thickness / 2
    th = y[:, PITCH]
    c, s = np.cos(th), np.sin(th)
    # corners (+-hl, -ht) and (+-hl, +ht) rotated: z = -s*bx + c*bz
    zs = [y[:, Z] - s * bx + c * bz for bx in (-hl, hl) for bz in (-ht, ht)]
    return np.min(zs, axis=0)


def ballistic_flight(y, t_to: float, touchdown: TouchdownState) -> dict[str, Any]:
    """The take-off state ``y`` at ``t_to`` and its ballistic flight (eq. 14) back to the
    touch-down height: the result fields a :class:`LeapResult` and a batch summary share.
    ``reason`` is set when the COM never comes back up to its touch-down height."""
    vz = y[VZ]
    apex = float(y[Z] + max(vz, 0.0) ** 2 / (2 * GRAVITY))
    out: dict[str, Any] = {
        "takeoff": {"t": t_to, "x": float(y[X]), "z": float(y[Z]), "vx": float(y[VX]),
                    "vz": float(y[VZ]), "pitch_deg": math.degrees(y[PITCH]),
                    "pitch_rate_deg_s": math.degrees(y[PITCH_RATE])},
        "motor_work_j": float(y[MOTOR_WORK]), "apex_z": apex}
    disc = vz * vz + 2 * GRAVITY * (y[Z] - touchdown.z)
    if apex < touchdown.z or disc < 0:
        out["reason"] = (f"the COM never came back up to its touch-down height "
                         f"({touchdown.z:.4f} m): apex {apex:.4f} m")
        return out
    tf = (vz + math.sqrt(disc)) / GRAVITY
    out.update(flight_time=tf, flight_distance=float(y[VX] * tf),
               step_distance=float(y[X] + y[VX] * tf - touchdown.x),
               landing_pitch_deg=math.degrees(y[PITCH] + y[PITCH_RATE] * tf))
    return out


FLIGHT_SAMPLES = 200
"""Instants of the flight (take-off to landing, evenly) at which a leap's body shell is
checked against the ground, in the single and the batch path alike."""
