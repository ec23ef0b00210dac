"""The paper's two-step leap on the three-leg model (Sec. III).

The first step starts from running: level body, the running touch-down state of the parameter
set (``[running]``), one motor per model leg. During its flight the legs synchronise and are
placed for the second touch-down, which the plan sets at ``second_z0`` and ``second_pitch_deg``;
the body arrives with the first flight's ballistic velocity and pitch rate taken where the
falling COM reaches the SECOND touch-down height (:func:`second_touchdown_state`), so the
chain conserves energy through the flight; in the physical mode the placed legs arrive held
still relative to the body and meet the ground with an impact (:data:`SECOND_LEG_RATE`).
The second step thrusts with all six legs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexleap.errors import HexleapError
from hexleap.model.leap import simulate_leap
from hexleap.model.leap_result import LeapResult
from hexleap.model.modes import DEFAULT_MODE
from hexleap.model.stance_integrator import STANCE_TIME_LIMIT
from hexleap.model.touchdown import TouchdownState, touchdown_state
from hexleap.params import G, RobotParams
from hexleap.robot.scene_settings import HURDLE_HEIGHT_M

SECOND_Z0 = 0.095
"""COM height at the second touch-down [m], the paper's Sec. III choice."""
SECOND_PITCH_DEG = -10.0
"""Pitch at the second touch-down [deg], the paper's "around the right range"."""
SECOND_LEG_RATE = 0.0
"""The legs' rate relative to the body at the second touch-down [rad/s]: the flight
controller has placed them and holds them (physical mode; they meet the ground with the
plastic impact of :mod:`hexleap.model.touchdown_impact`). The paper mode's massless legs turn
as rolling needs whatever this says."""
HURDLE_HEIGHT = HURDLE_HEIGHT_M
"""The paper's obstacle [m] (Sec. V), higher than the robot's 0.082 m ground clearance: the
default ``[scene] hurdle_height`` (:mod:`hexleap.robot.scene_settings`)."""


@dataclass
class TwoStepLeap:
    first: LeapResult
    second: LeapResult | None   # None when the first step did not land cleanly

    @property
    def ok(self) -> bool:
        return self.first.ok and self.second is not None and self.second.ok


def first_step(params: RobotParams, *, voltage: float | None = None,
               t_max: float = STANCE_TIME_LIMIT, mode: str = DEFAULT_MODE) -> LeapResult:
    r = params.running
    return simulate_leap(params, touchdown_state(r.touchdown_height, 0.0, r.forward_speed,
                                                 r.vertical_speed),
                         step=1, voltage=voltage, t_max=t_max, mode=mode)


def second_touchdown_state(first: LeapResult, z0: float = SECOND_Z0,
                           pitch_deg: float = SECOND_PITCH_DEG,
                           leg_rate: float | None = SECOND_LEG_RATE) -> TouchdownState:
    """Body state at the second touch-down: the first flight's ballistic velocity and (constant,
    eq. 14) pitch rate where the falling COM reaches ``z0``; the pitch is the plan's.
    ``leg_rate``: the legs' rate relative to the body as they arrive [rad/s] (physical mode:
    they then meet the ground with an impact, :mod:`hexleap.model.touchdown_impact`; default
    :data:`SECOND_LEG_RATE`); None, turning as rolling needs (the paper's implied touch-down,
    which near a leg's kinematic singularity puts energy into its rotor that no motor gave).

    Raises HexleapError when the first flight never reaches ``z0`` on its way down (its apex
    is below it).
    """
    to = first.takeoff
    if not to:
        raise HexleapError(f"the first step never took off ({first.reason})")
    disc = to["vz"] ** 2 + 2.0 * G * (to["z"] - z0)
    if disc < 0.0:
        raise HexleapError(f"the first flight's apex is below the second touch-down height "
                           f"z0 = {z0} m: the body never comes down onto it")
    vz = -math.sqrt(disc)   # descending branch
    # x at the second touch-down: the flight's horizontal travel to that instant
    tf = (to["vz"] - vz) / G
    return TouchdownState(z=z0, pitch=math.radians(pitch_deg), vx=to["vx"], vz=vz,
                          pitch_rate=math.radians(to["pitch_rate_deg_s"]),
                          x=to["x"] + to["vx"] * tf, leg_rate=leg_rate)


def hurdle_clearance(params: RobotParams, takeoff: dict, hurdle: float = HURDLE_HEIGHT,
                     n: int = 200) -> float:
    """How far the robot's lowest point clears a thin hurdle of height ``hurdle`` at the best
    instant of a flight [m] (negative: the nearest miss). The robot's lowest point is the
    lower of its body shell (a box centred on the COM) and its legs tucked by the flight
    controller, pointing up (the leg's lowest point is then r_s below its hip).
    ``takeoff`` is a leap's take-off dict; the flight is ballistic (eq. 14) down to z0 of
    the next touch-down, here the take-off height."""
    if not takeoff:
        return float("nan")
    import numpy as np
    g = G
    vz = takeoff["vz"]
    tf = max(2.0 * vz / g, 0.0)
    tt = np.linspace(0.0, tf, n)
    z = takeoff["z"] + vz * tt - 0.5 * g * tt ** 2
    th = math.radians(takeoff["pitch_deg"]) + math.radians(takeoff["pitch_rate_deg_s"]) * tt
    b = params.body
    low = np.full_like(tt, np.inf)
    for bx in (-b.length / 2, b.length / 2):
        for bz in (-b.thickness / 2, b.thickness / 2):
            low = np.minimum(low, z - np.sin(th) * bx + np.cos(th) * bz)
    lh, lc = b.hip_spacing, b.com_ahead_of_mid_hip
    for hx in (-lh - lc, -lc, lh - lc):
        hz = z - np.sin(th) * hx + np.cos(th) * b.com_below_hips
        low = np.minimum(low, hz - params.leg.hip_offset)
    return float(low.max() - hurdle)


def second_step(params: RobotParams, first: LeapResult, *, z0: float = SECOND_Z0,
                pitch_deg: float = SECOND_PITCH_DEG,
                leg_rate: float | None = SECOND_LEG_RATE, t_max: float = STANCE_TIME_LIMIT,
                **kw) -> LeapResult:
    td = touchdown_state(z0, pitch_deg, 0.0, 0.0, leg_rate=leg_rate)  # validates them
    td = second_touchdown_state(first, td.z, pitch_deg, leg_rate)
    return simulate_leap(params, td, step=2, t_max=t_max, **kw)


def two_step_leap(params: RobotParams, *, z0: float = SECOND_Z0,
                  pitch_deg: float = SECOND_PITCH_DEG, leg_rate: float | None = SECOND_LEG_RATE,
                  t_max: float = STANCE_TIME_LIMIT, mode: str = DEFAULT_MODE) -> TwoStepLeap:
    """The chained two-step leap: :func:`first_step`, then :func:`second_step` from the
    state :func:`second_touchdown_state` gives (``leg_rate``: the legs' rate relative to
    the body at the second touch-down, None: turning as rolling needs)."""
    first = first_step(params, t_max=t_max, mode=mode)
    if not first.ok:
        return TwoStepLeap(first, None)
    return TwoStepLeap(first, second_step(params, first, z0=z0, pitch_deg=pitch_deg,
                                          leg_rate=leg_rate, t_max=t_max, mode=mode))
