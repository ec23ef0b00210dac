"""The leap's initial condition: the body state at touch-down (:class:`TouchdownState`,
validated by :func:`touchdown_state`), the leg angles and rolling constants it implies
(:func:`touchdown_legs`), and each leg's contact mode at touch-down with the plastic impact
of legs that arrive at a given rate (:func:`touchdown_modes`, the reset map of
:mod:`hexleap.model.touchdown_impact`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.model.leg import LegGeometry, natural_leg_angle, rotate
from hexleap.model.stance_dynamics import (
    K_FRICTION,
    K_GEOM,
    K_HIPX,
    K_HIPZ,
    LEG_ANGLE,
    LEG_NAMES,
    LEG_RATE,
    MODE_CONTACT,
    MODE_SLIP,
    N_MODE,
    N_OUT,
    N_STATE,
    OUT_BETA,
    OUT_BETADOT,
    OUT_SLIP_SPEED,
    PITCH,
    PITCH_RATE,
    VX,
    VZ,
    ModelConstants,
    X,
    Z,
    stance_rhs,
)
from hexleap.model.touchdown_impact import touchdown_impact
from hexleap.params import RobotParams

MAX_VX = 5.0
"""Largest touch-down speed [m/s] a leap of this robot can start from (|vx|, |vz|): RHex-class
robots run at up to about 2.7 m/s; beyond this the model is not about this robot."""


@dataclass(frozen=True)
class TouchdownState:
    """Body state at touch-down (the leap's initial condition), SI units, pitch in rad.

    ``leg_rate`` is the legs' speed relative to the body at touch-down [rad/s] (physical mode;
    0: the controller holds them still; they meet the ground with a plastic impact); None:
    each leg arrives turning exactly as rolling needs (the paper's model, where it is
    implied)."""

    z: float
    pitch: float
    vx: float
    vz: float
    pitch_rate: float = 0.0
    x: float = 0.0
    leg_rate: float | None = None

    def array(self) -> np.ndarray:
        y = np.zeros(N_STATE)
        y[X], y[Z], y[PITCH] = self.x, self.z, self.pitch
        y[VX], y[VZ], y[PITCH_RATE] = self.vx, self.vz, self.pitch_rate
        return y


@njit(cache=True)
def touchdown_legs_kernel(C, e, z, pitch, x, warm, xref):
    """:func:`touchdown_legs` compiled: fills ``warm`` and ``xref`` from the packed constants
    and the arc centre's depth below the hip ``e``; returns the index of the first leg whose
    hip is out of reach (``natural_leg_angle``'s range), or -1."""
    r = C[K_GEOM]
    for i in range(3):
        px, pz = rotate(pitch, C[K_HIPX + i], C[K_HIPZ])
        h = z + pz
        if not (r - e < h <= r + e + 1e-12):
            return i
        beta = -math.acos(min(1.0, (h - r) / e))
        # arc centre O = hip + rotate(beta, 0, -e); rolling constant x_ref = O_x - r*gamma
        ox = x + px + rotate(beta, 0.0, -e)[0]
        warm[i, 0] = beta
        warm[i, 1] = beta
        xref[i] = ox - r * beta
    return -1


def touchdown_legs(params: RobotParams, td: TouchdownState) -> tuple[np.ndarray, np.ndarray]:
    """Leg angles (beta = gamma, springs at rest) and rolling constants at touch-down.

    Raises HexleapError naming the leg when its hip is out of reach from the ground.
    """
    warm = np.zeros((3, 2))
    xref = np.zeros(3)
    bad = touchdown_legs_kernel(ModelConstants(params).array(), params.hip_to_centre, td.z,
                                td.pitch, td.x, warm, xref)
    if bad >= 0:
        raise HexleapError(touchdown_reach_error(params, td, bad))
    return warm, xref


def touchdown_reach_error(params: RobotParams, td: TouchdownState, leg: int) -> str:
    """The message of a touch-down that puts hip ``leg`` out of its leg's reach."""
    geom = LegGeometry.from_params(params)
    bx = ModelConstants(params).hip_body_x()[leg]
    pz = rotate(td.pitch, bx, params.body.com_below_hips)[1]
    try:
        natural_leg_angle(geom, td.z + pz)
        why = "out of the leg's reach"
    except HexleapError as exc:
        why = str(exc)
    return (f"initial condition z0 = {td.z} m, pitch = {math.degrees(td.pitch):.2f} deg "
            f"puts the {LEG_NAMES[leg]} hip out of reach: {why}")


@njit(cache=True)
def touchdown_modes_kernel(C, y, leg_rate, xref, warm, mode, impulse):
    """:func:`touchdown_modes` compiled; ``leg_rate`` NaN: None. Fills ``impulse`` (each
    leg's touch-down impulse along its strut [N s]) and returns the energy the impact took
    out [J] (0 without one; -1: no consistent impact)."""
    for i in range(3):
        impulse[i] = 0.0
        for k in range(N_MODE):
            mode[i, k] = 0.0
        mode[i, MODE_CONTACT] = 1.0
    out = np.zeros((3, N_OUT))
    dy = np.zeros(N_STATE)
    stance_rhs(C, y, mode, xref, warm.copy(), out, dy)  # the rolling legs' rates
    for i in range(3):
        y[LEG_ANGLE + i] = out[i, OUT_BETA]
        y[LEG_RATE + i] = out[i, OUT_BETADOT]
    if math.isnan(leg_rate) or not math.isfinite(C[K_FRICTION]):
        return 0.0
    for i in range(3):
        y[LEG_RATE + i] = y[PITCH_RATE] + leg_rate
    lost = touchdown_impact(C, y, out, impulse)
    trial = mode.copy()
    for i in range(3):
        trial[i, MODE_SLIP] = 1.0
    stance_rhs(C, y, trial, xref, warm.copy(), out, dy)  # the contacts' speeds
    for i in range(3):
        vs = out[i, OUT_SLIP_SPEED]
        if impulse[i] == 0.0 and abs(vs) > 1e-9:
            mode[i, MODE_SLIP] = 1.0 if vs > 0 else -1.0
        else:
            # stuck by its impulse (its pivot now moves across its strut only), or
            # arriving at its rolling rate: it rolls
            y[LEG_RATE + i] = out[i, OUT_BETADOT]
    return lost


def touchdown_modes(C: np.ndarray, td: TouchdownState, y: np.ndarray, xref: np.ndarray,
                    warm: np.ndarray) -> tuple[np.ndarray, dict]:
    """Each leg's contact mode at touch-down, its angle and rate into ``y``, and the
    touch-down impact (:func:`impact_summary`).

    With ``td.leg_rate`` given (physical mode), the legs meet the ground with the plastic
    impact of :mod:`hexleap.model.touchdown_impact` (a leg that takes an impulse rolls); a
    leg without impulse whose contact point moves slides (the friction law then decides).
    With None, or in the paper mode, every leg rolls, turning as rolling needs (no impact).
    """
    mode = np.zeros((3, N_MODE))
    impulse = np.zeros(3)
    vx0, vz0 = y[VX], y[VZ]
    lost = touchdown_modes_kernel(C, y, math.nan if td.leg_rate is None else float(td.leg_rate),
                                  xref, warm, mode, impulse)
    # the ground's impulse on the whole robot is its momentum change (no other force is
    # impulsive)
    return mode, impact_summary(lost, impulse, C[0] * (y[VZ] - vz0), C[0] * (y[VX] - vx0))


def impact_summary(lost: float, impulse, vertical: float = 0.0, fore_aft: float = 0.0) -> dict:
    """The ``touchdown_impact`` entry of a leap's summary: the kinetic energy the plastic
    touch-down impact took out (J, >= 0; 0: no impact, as with legs turning as rolling
    needs), each leg's impulse along its strut, and the ground's whole impulse on the robot,
    vertical and fore-aft (+ forward) (N s)."""
    return {"energy_lost_j": float(lost),
            "impulse_ns": {name: float(v) for name, v in zip(LEG_NAMES, impulse)},
            "vertical_ns": float(vertical), "fore_aft_ns": float(fore_aft)}


NO_CONSISTENT_IMPACT = ("no set of legs gives a consistent touch-down impact (every "
                        "impulse >= 0, no leg without one moving into the ground)")


MAX_PITCH_DEG = 60.0
"""Largest |body pitch| [deg] at touch-down that is still a leap posture."""
MAX_PITCH_RATE_DEG_S = 2000.0
"""Largest |pitch rate| [deg/s] at touch-down that is still a leap's."""
MAX_LEG_RATE = 100.0
"""Largest |leg swing rate| [rad/s] at touch-down."""


def _touchdown_number(name: str, value: float, what: str, **bounds) -> float:
    """A touch-down value within its bounds, else a one-line error saying what it must be."""
    try:
        return float(check_number(name, value, **bounds))
    except HexleapError as exc:
        raise HexleapError(f"{exc} ({what})") from None


def touchdown_state(z0: float, pitch_deg: float, vx: float, vz: float,
                    pitch_rate_deg_s: float = 0.0, leg_rate: float | None = None) -> TouchdownState:
    """A touch-down state from user units (degrees), validated."""
    _touchdown_number("z0", z0, "the COM above the ground", lo=0.0, lo_open=True, unit="m")
    _touchdown_number("pitch_deg", pitch_deg, "a leap posture", lo=-MAX_PITCH_DEG,
                      hi=MAX_PITCH_DEG, lo_open=True, hi_open=True, unit="deg")
    for name, v in (("vx", vx), ("vz", vz)):
        _touchdown_number(name, v, "what this robot runs at", lo=-MAX_VX, hi=MAX_VX,
                          unit="m/s")
    _touchdown_number("pitch_rate_deg_s", pitch_rate_deg_s, "a leap's pitch rate",
                      lo=-MAX_PITCH_RATE_DEG_S, hi=MAX_PITCH_RATE_DEG_S, unit="deg/s")
    if leg_rate is not None:
        _touchdown_number("leg_rate", leg_rate, "a leg's swing rate", lo=-MAX_LEG_RATE,
                          hi=MAX_LEG_RATE, unit="rad/s")
    return TouchdownState(z=z0, pitch=math.radians(pitch_deg), vx=vx, vz=vz,
                          pitch_rate=math.radians(pitch_rate_deg_s), leg_rate=leg_rate)
