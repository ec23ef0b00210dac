"""The Buehler clock: RHex's open-loop leg schedule, with PD tracking that outputs voltage.

Each leg turns once per period in the running direction (positive angle: a down-pointing leg
swings backward). A cycle has a *slow swing* of ``slow_angle`` in ``slow_duration``, centred on
``offset`` (0 = straight down), in which the leg is meant to be on the ground, and a *fast
swing* of the remaining ``2 pi - slow_angle`` in ``period - slow_duration``, in which it
recirculates over the top. The two tripods run half a period apart (alternating tripod gait);
a tripod "poses vertically down" halfway through its slow swing when ``offset`` = 0.

Changes are planned, never applied mid-swing, so the reference is always continuous:

* :meth:`BuehlerClock.set_slow_angle` / :meth:`queue_slow_angles`: the slow-swing angle of a
  tripod's *next* slow swing. The fast swing before it is planned at lift-off to end exactly
  where that slow swing starts, so a stride-by-stride change (the stride regulation of the
  paper's Sec. IV) costs nothing but the fast swing's speed.
* :meth:`BuehlerClock.synchronise` / :meth:`alternate`: at its next lift-off, tripod B plans its
  fast swing to touch down together with tripod A (both tripods in phase, as before a
  six-legged leap) or half a period after it.

The schedule is a pair of :class:`TripodClock`; :meth:`BuehlerClock.reference` returns the
six legs' angle and speed references at time t in leg order
(:data:`hexleap.robot.constants.LEGS`), and :class:`PDVoltage` turns the tracking error into
the six motor voltages (clipped to the supply). Everything per control step is a handful of
float operations: the 500 Hz loop stays cheap.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from hexleap.config_tables import check_fields, check_number, setting
from hexleap.errors import HexleapError
from hexleap.robot.constants import LEGS, TRIPOD_A, TRIPOD_B

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class GaitParams:
    """The clock's four parameters (the paper's names) and the PD gains. SI, angles in deg."""

    period: float = setting(
        0.35, "Time of one full leg revolution; a stride (tripod vertical to the other tripod "
        "vertical) is half of it (at most 10 s: slower is standing, not running).",
        unit="s", lo=0.0, lo_open=True, hi=10.0)
    slow_duration: float = setting(
        0.1425, "Duration of the slow swing; below period/2 the tripods' stances do not overlap "
        "and the robot flies between them (0.1425 of 0.35 s: ~18 % of the time in flight).",
        unit="s", lo=0.0, lo_open=True)
    slow_angle_deg: float = setting(
        60.0, "Leg rotation during the slow swing (phi_s of eq. 20); 60 deg gives a 0.16 m "
        "stride on the robot (eq. 20: 0.151 m).", unit="deg", lo=0.0, hi=360.0, lo_open=True,
        hi_open=True)
    offset_deg: float = setting(
        -10.0, "Leg angle at the middle of the slow swing, 0 = straight down, negative = the "
        "leg reaching forward.", unit="deg", lo=-90.0, hi=90.0)
    kp: float = setting(100.0, "Proportional gain.", unit="V/rad", lo=0.0, lo_open=True)
    kd: float = setting(3.0, "Derivative gain.", unit="V s/rad", lo=0.0)
    steer_gain: float = setting(
        0.0, "Heading hold: the left legs' slow swing is longer than the right legs' by this "
        "times the heading error (a robot turned left steers right; 0: no steering).",
        lo=0.0, hi=20.0)
    steer_rate_gain: float = setting(
        0.0, "... plus this times the yaw rate (damping).", unit="s", lo=0.0, hi=5.0)
    steer_limit_deg: float = setting(
        10.0, "Largest left-right difference of the slow swing the heading hold asks for.",
        unit="deg", lo=0.0, hi=45.0)
    runout_steer_gain: float | None = setting(
        None, "The heading hold's gain (as steer_gain) while running on after a leap's "
        "landing, which turns the robot by tens of degrees in half a second where the "
        "approach runs straight; not set: steer_gain.", lo=0.0, hi=20.0)

    def __post_init__(self) -> None:
        check_fields(self, "gait")
        if not self.slow_duration < self.period:
            raise HexleapError(f"[gait] slow_duration = {self.slow_duration} s must be shorter "
                               f"than the period ({self.period} s)")

    @property
    def slow_angle(self) -> float:
        return math.radians(self.slow_angle_deg)

    @property
    def offset(self) -> float:
        return math.radians(self.offset_deg)


class TripodClock:
    """One tripod's schedule: the current cycle, then what is planned at the next lift-off.

    A cycle starts at touch-down ``(t0, a0)``, slow-swings to ``(t0 + ts, a0 + phi)``, then
    fast-swings to the next touch-down ``(t1, a1)``. Angles are cumulative (unwrapped).
    """

    def __init__(self, gait: GaitParams, t0: float, a0: float) -> None:
        self.gait = gait
        self.t0, self.a0 = t0, a0
        self.ts, self.phi = gait.slow_duration, gait.slow_angle
        self.t1 = t0 + gait.period
        self.a1 = a0 + TWO_PI
        self.next_phi: deque[float] = deque()
        self.align_to: TripodClock | None = None  # plan the next touch-down with this clock
        self.align_half: bool = False
        self.planned = False
        self.cycles = 0
        self.steer = 0.0
        """This cycle's left-right difference of the slow swing [rad] (latched at the
        touch-down, where its term is zero: the reference stays continuous)."""
        self.steer_next = 0.0

    def _plan_fast(self) -> None:
        """At lift-off: where and when the next slow swing starts."""
        g = self.gait
        phi_next = self.next_phi[0] if self.next_phi else self.phi
        lift_t = self.t0 + self.ts
        t1 = self.t0 + g.period
        if self.align_to is not None:
            other = self.align_to
            target = other.t0 + (0.5 * g.period if self.align_half else 0.0)
            # the first touch-down of the other schedule that leaves a feasible fast swing
            min_fast = 0.5 * (g.period - g.slow_duration)
            while target < lift_t + min_fast:
                target += g.period
            t1 = target
            self.align_to = None
        # next touch-down angle: the slow swing ahead is centred on the offset
        a1 = self.a0 + self.phi / 2 + TWO_PI - phi_next / 2
        self.t1, self.a1 = t1, a1
        self.planned = True

    def advance(self, t: float) -> None:
        while True:
            if not self.planned and t >= self.t0 + self.ts:
                self._plan_fast()
            if self.planned and t >= self.t1:
                self.t0, self.a0 = self.t1, self.a1
                if self.next_phi:
                    self.phi = self.next_phi.popleft()
                self.ts = self.gait.slow_duration
                self.planned = False
                self.cycles += 1
                self.steer = self.steer_next
                continue
            return

    def steer_shape(self, t: float) -> tuple[float, float]:
        """(f, df/dt) of the steering term at ``t``: 0 to 1 over the slow swing, back to 0
        over the fast swing (call after :meth:`reference` at ``t``)."""
        dt = t - self.t0
        if dt < self.ts:
            return dt / self.ts, 1.0 / self.ts
        fast = self.t1 - (self.t0 + self.ts)
        return 1.0 - (dt - self.ts) / fast, -1.0 / fast

    def reference(self, t: float) -> tuple[float, float]:
        """(angle [rad], speed [rad/s]) at time t (t must not go backward)."""
        self.advance(t)
        dt = t - self.t0
        if dt < self.ts:
            w = self.phi / self.ts
            return self.a0 + w * dt, w
        lift_t, lift_a = self.t0 + self.ts, self.a0 + self.phi
        w = (self.a1 - lift_a) / (self.t1 - lift_t)
        return lift_a + w * (t - lift_t), w


class BuehlerClock:
    """Two tripod clocks, alternating by default. ``t`` is simulation time [s]."""

    def __init__(self, gait: GaitParams, t_start: float = 0.0) -> None:
        self.gait = gait
        a0 = gait.offset - gait.slow_angle / 2
        half = gait.period / 2
        # at t_start tripod A is halfway through its slow swing (legs vertical for offset 0),
        # tripod B halfway through the fast swing before its own slow swing, half a period on
        tb = t_start - gait.slow_duration / 2 + half
        self.a = TripodClock(gait, t_start - gait.slow_duration / 2, a0)
        self.b = TripodClock(gait, tb - gait.period, a0 - TWO_PI)
        self.b.t1, self.b.a1, self.b.planned = tb, a0, True
        self._index_a = np.array([LEGS.index(leg) for leg in TRIPOD_A])
        self._index_b = np.array([LEGS.index(leg) for leg in TRIPOD_B])
        self._side_a = np.array([1.0 if leg.endswith("left") else -1.0 for leg in TRIPOD_A])
        self._side_b = np.array([1.0 if leg.endswith("left") else -1.0 for leg in TRIPOD_B])
        self._angle = np.zeros(len(LEGS))
        self._speed = np.zeros(len(LEGS))

    def tripod(self, name: str) -> TripodClock:
        if name not in ("A", "B"):
            raise HexleapError(f"tripod must be 'A' or 'B', got {name!r}")
        return self.a if name == "A" else self.b

    # -- commands (take effect at a lift-off, never mid-swing) --------------------------------
    def set_slow_angle(self, angle_deg: float, tripod: str | None = None) -> None:
        """Use ``angle_deg`` for the next slow swing of ``tripod`` (both if None) and after."""
        phi = self._check_angle(angle_deg)
        for tc in ((self.a, self.b) if tripod is None else (self.tripod(tripod),)):
            tc.next_phi.clear()
            tc.next_phi.append(phi)

    def queue_slow_angles(self, angles_deg, first_tripod: str) -> None:
        """One slow-swing angle per coming stride, alternating tripods from ``first_tripod``:
        stride k is the k-th coming slow swing in the alternating sequence."""
        order = (self.a, self.b) if first_tripod == "A" else (self.b, self.a)
        if first_tripod not in ("A", "B"):
            raise HexleapError(f"first_tripod must be 'A' or 'B', got {first_tripod!r}")
        for k, ang in enumerate(angles_deg):
            order[k % 2].next_phi.append(self._check_angle(ang))

    def set_steer(self, difference: float) -> None:
        """Each tripod's next cycles (from its next touch-down) sweep the left legs'
        slow swing ``difference`` [rad] longer than the right legs' (negative: shorter): the
        left side strides further and the robot turns right. Half of it is added on each
        side, ramped over the slow swing and back over the fast swing, so the period, the
        mean stride and the tripods' timing stay as they are."""
        self.a.steer_next = self.b.steer_next = float(difference)

    def synchronise(self) -> None:
        """Bring tripod B into phase with tripod A (at B's next lift-off)."""
        self.b.align_to, self.b.align_half = self.a, False

    def alternate(self) -> None:
        """Put tripod B half a period after tripod A again (at B's next lift-off)."""
        self.b.align_to, self.b.align_half = self.a, True

    def _check_angle(self, angle_deg: float) -> float:
        return math.radians(check_number("slow-swing angle", angle_deg, lo=0.0, hi=360.0,
                                         lo_open=True, hi_open=True, unit="deg"))

    # -- per control step ---------------------------------------------------------------------
    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Leg angle [rad] and speed [rad/s] references, in :data:`LEGS` order."""
        qa, wa = self.a.reference(t)
        qb, wb = self.b.reference(t)
        self._angle[self._index_a] = qa
        self._angle[self._index_b] = qb
        self._speed[self._index_a] = wa
        self._speed[self._index_b] = wb
        for tc, idx, side in ((self.a, self._index_a, self._side_a),
                              (self.b, self._index_b, self._side_b)):
            if tc.steer:
                f, df = tc.steer_shape(t)
                self._angle[idx] += 0.5 * tc.steer * f * side
                self._speed[idx] += 0.5 * tc.steer * df * side
        return self._angle, self._speed


class PDVoltage:
    """V = kp (q_ref - q) + kd (w_ref - w), clipped to +-supply. Arrays in leg order."""

    def __init__(self, kp: float, kd: float, supply: float) -> None:
        self.kp, self.kd, self.supply = float(kp), float(kd), float(supply)
        self._v = np.zeros(len(LEGS))

    def __call__(self, q_ref, w_ref, q, w) -> np.ndarray:
        v = self._v
        np.subtract(q_ref, q, out=v)
        v *= self.kp
        v += self.kd * (w_ref - w)
        np.clip(v, -self.supply, self.supply, out=v)
        return v
