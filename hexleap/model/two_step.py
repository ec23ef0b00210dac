"""The paper's two-step leap on the three-leg model (Sec. III).

The first step starts from running: level body, the running touch-down state of the parameter
set (``[running]``), one motor per model leg. During its flight the legs synchronise and are
placed for the second touch-down, which the plan sets at ``second_z0`` and ``second_pitch_deg``;
the body arrives with the first flight's landing velocity (the ballistic velocity when the COM
is back at its first touch-down height) and, as in the paper's Fig. 4 studies, no pitch rate.
The second step thrusts with all six legs.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexleap.model.leap import STANCE_TIME_LIMIT, LeapResult, simulate_leap, touchdown_state
from hexleap.params import G, RobotParams

SECOND_Z0 = 0.095
"""COM height at the second touch-down [m], the paper's Sec. III choice."""
SECOND_PITCH_DEG = -10.0
"""Pitch at the second touch-down [deg], the paper's "around the right range"."""


@dataclass
class TwoStepLeap:
    first: LeapResult
    second: LeapResult | None   # None when the first step did not land cleanly

    @property
    def ok(self) -> bool:
        return self.first.ok and self.second is not None and self.second.ok


def first_step(params: RobotParams, *, voltage: float | None = None,
               t_max: float = STANCE_TIME_LIMIT) -> LeapResult:
    r = params.running
    return simulate_leap(params, touchdown_state(r.touchdown_height, 0.0, r.forward_speed,
                                                 r.vertical_speed),
                         step=1, voltage=voltage, t_max=t_max)


def second_touchdown_velocity(first: LeapResult) -> tuple[float, float]:
    """(vx, vz) when the first flight's COM is back at its touch-down height."""
    to = first.takeoff
    return to["vx"], to["vz"] - G * first.flight_time


def second_step(params: RobotParams, first: LeapResult, *, z0: float = SECOND_Z0,
                pitch_deg: float = SECOND_PITCH_DEG, t_max: float = STANCE_TIME_LIMIT) -> LeapResult:
    vx, vz = second_touchdown_velocity(first)
    return simulate_leap(params, touchdown_state(z0, pitch_deg, vx, vz), step=2, t_max=t_max)


def two_step_leap(params: RobotParams, *, z0: float = SECOND_Z0,
                  pitch_deg: float = SECOND_PITCH_DEG, t_max: float = STANCE_TIME_LIMIT) -> TwoStepLeap:
    first = first_step(params, t_max=t_max)
    if not first.ok:
        return TwoStepLeap(first, None)
    return TwoStepLeap(first, second_step(params, first, z0=z0, pitch_deg=pitch_deg,
                                          t_max=t_max))
