"""What one leap of the model produced (:class:`LeapResult`): the stance record, the lift-offs
and contact events per leg, the take-off, the flight and landing, the touch-down impact and
the energy balance."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hexleap.model.energy_balance import stance_energy_balance
from hexleap.model.flight import ballistic
from hexleap.model.stance_dynamics import DEFAULT_MODE, N_STATE, StateView
from hexleap.model.touchdown import TouchdownState, impact_summary

FRICTION_RATIO_MIN_LOAD = 0.2
"""The filter of ``peak_friction_ratio_loaded``: |f/N| counted only while N exceeds this
fraction of the body weight. ``peak_friction_ratio`` counts the whole contact (in the paper
mode |f/N| grows without bound as N -> 0 at lift-off, where the real leg slips)."""


@dataclass
class LeapResult:
    """Everything a leap produced. Times from touch-down (s); pitch in degrees where named."""

    ok: bool
    reason: str
    liftoff_s: dict[str, float]
    t: np.ndarray                 # stance samples
    y: np.ndarray                 # (n, N_STATE) state samples (named: StateView)
    legs: np.ndarray              # (n, 3, N_OUT) leg outputs (OUT_* columns)
    touchdown: TouchdownState
    mode: str = DEFAULT_MODE
    on_toe_s: dict[str, float] = field(default_factory=dict)  # when each leg reached its toe
    slip_s: dict[str, float] = field(default_factory=dict)    # when each leg first slid
    slip_time_s: dict[str, float] = field(default_factory=dict)      # time spent sliding
    jam_time_s: dict[str, float] = field(default_factory=dict)   # rolling on |f| > mu N
    arc_limit_s: dict[str, float] = field(default_factory=dict)  # sliding arc at its limit
    friction_work_j: dict[str, float] = field(default_factory=dict)  # lost to sliding, >= 0
    peak_current_a: dict[str, float] = field(default_factory=dict)   # per motor
    takeoff: dict[str, float] = field(default_factory=dict)
    apex_z: float = float("nan")
    flight_time: float = float("nan")
    flight_distance: float = float("nan")
    step_distance: float = float("nan")
    landing_pitch_deg: float = float("nan")
    motor_work_j: float = float("nan")
    peak_friction_ratio: float = float("nan")
    peak_friction_ratio_loaded: float = float("nan")
    lowest_body_z: float = float("nan")   # lowest point of the body shell, stance + flight
    touchdown_impact: dict = field(default_factory=lambda: impact_summary(0.0, np.zeros(3)))
    constants: np.ndarray | None = field(default=None, repr=False, compare=False)  # C packed

    @property
    def state(self):
        """Named view on the stance samples: ``res.state.z``, ``.pitch_rate``, ..."""
        return StateView(self.y)

    def flight(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """Flight samples (t, y) from take-off to landing by eq. (14)."""
        if not math.isfinite(self.flight_time):
            return np.zeros(0), np.zeros((0, N_STATE))
        tt = np.linspace(0.0, self.flight_time, n)
        return self.t[-1] + tt, ballistic(self.y[-1], tt)

    def summary(self) -> dict:
        """The JSON-able summary of ``hexleap model leap --json``."""
        return {
            "ok": self.ok, "reason": self.reason, "mode": self.mode,
            "liftoff_s": self.liftoff_s, "on_toe_s": self.on_toe_s, "slip_s": self.slip_s,
            "slip_time_s": self.slip_time_s, "jam_time_s": self.jam_time_s,
            "arc_limit_s": self.arc_limit_s,
            "friction_work_j": self.friction_work_j,
            "peak_current_a": self.peak_current_a,
            "takeoff": self.takeoff, "apex_z": self.apex_z, "flight_time": self.flight_time,
            "flight_distance": self.flight_distance, "step_distance": self.step_distance,
            "landing_pitch_deg": self.landing_pitch_deg, "motor_work_j": self.motor_work_j,
            "peak_friction_ratio": self.peak_friction_ratio,
            "peak_friction_ratio_loaded": self.peak_friction_ratio_loaded,
            "peak_friction_ratio_loaded_filter": f"N > {FRICTION_RATIO_MIN_LOAD:g} m g",
            "lowest_body_z": self.lowest_body_z,
            "touchdown_impact": self.touchdown_impact,
            "energy_balance": self.energy_balance(),
        }

    def energy_balance(self) -> dict:
        """How well the stance record's energy adds up, from the records as they
        are (no trajectory is re-run). See :func:`stance_energy_balance`."""
        return stance_energy_balance(self.constants, self.t, self.y, self.legs, self.liftoff_s)
