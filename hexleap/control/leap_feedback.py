"""Feedback in the leap (``[leap] feedback``): the open-loop sequence, adjusted by what the IMU
measures in the second step, with the sequence as it is as the fallback.

The paper's leap is open loop from the trigger. Two adjustments use only what the robot's IMU
gives (attitude, pitch rate, accelerometer), never the simulator's contacts:

* **landing** -- the landing swing timed on the measured flight. The accelerometer reads the
  specific force: several g in a stance, about zero in free fall. The detector below finds the
  second touch-down (the mean over :data:`WINDOW_TICKS` ticks above :data:`STANCE_MS2`, after
  the first flight's free fall) and the second take-off (the mean below :data:`FREE_FALL_MS2`,
  at least :data:`MIN_STANCE_S` later; the take-off itself the last tick above
  :data:`LIFT_OFF_MS2`). The vertical specific force (rotated by the measured
  pitch) less g, integrated from the trigger (the running body's vertical speed there is
  about zero), is the vertical speed; at the take-off it gives the ballistic apex,
  ``t_off + vz / g``. The take-off time hardly varies (+-4 ms over
  the tuning approaches) while the take-off speed does (0.9-1.3 m/s: flights of 0.17-0.26
  s), and a ballistic flight lands as long after its apex as it rose to it, so the
  touch-down moves by twice the apex's shift from the nominal; the landing swing is moved by
  ``landing_gain`` times that: the sequence's time is warped from the detection on, so that
  the front legs reach the landing angle that much later (earlier), with the same lead before
  the touch-down, and the clock still resumes on time. (On the robot the IMU's apex is too
  rough for this to help: docs/leap.md, "Feedback in the leap".)
* **pitch** -- at the second touch-down the measured pitch and pitch rate,
  ``e = pitch + PITCH_HORIZON_S * rate`` (paper sign: + head down), against the nominal. A
  body that comes down more head-up than nominal meets the ground hind legs first, and their
  impact pitches it head-down through the stance: on the tuning approaches the two with e
  11 and 7 deg below the nominal took off pitching head-down (+12, +24 deg/s against the
  others' -13 to -94) and landed nose first. The second thrust's head-up torque (the hip
  torques' reaction, Fig. 3) is set by how long the front legs push against the hind ones:
  front legs that release later lift the nose more, hind legs that release earlier push the
  tail up less (``release2_front`` / ``release2_hind``). So a body more head-up than nominal
  (e below it) releases its front legs later and its hind legs earlier, by ``pitch_gain``
  degrees per degree of error (clipped to :data:`MAX_RELEASE_SHIFT_DEG`); head down the other
  way. The middle legs, and so the thrust's sum, are left alone.

A measurement that is missing (no IMU, no detection within the window) or implausible (farther
from the nominal than the limits below) leaves the open-loop sequence. All thresholds and limits
are here; the nominals and gains are ``[leap]`` settings
(:class:`~hexleap.sim.leap_config.LeapSettings`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import LEG_NAMES, PAIRS

MODES = ("none", "landing", "pitch", "both")
"""``[leap] feedback``: none (the open-loop sequence), landing, pitch or both."""

G = 9.80665
WINDOW_TICKS = 5
"""The accelerometer is averaged over this many control ticks (10 ms): a flexible leg ringing
after a lift-off shakes single readings by up to 2 g."""
STANCE_MS2 = 1.5 * G
"""Mean specific force above this [m/s^2]: the body stands on legs (a stance carries 2-4 g)."""
FREE_FALL_MS2 = 0.5 * G
"""Mean specific force below this [m/s^2]: free fall (the swinging legs' reaction ~0.3 g)."""
LIFT_OFF_MS2 = 1.0 * G
"""Once free fall is seen, the take-off was the last tick whose specific force exceeded this
[m/s^2] (the legs still pushing): the vertical speed there starts the ballistic flight."""
MIN_STANCE_S = 0.03
"""The second take-off is looked for at least this long after the second touch-down [s]."""
TAKEOFF_WINDOW_S = 0.12
"""... and no later than this after the sequence's second release [s]: later, no take-off."""
MAX_APEX_ERROR_S = 0.04
"""An apex farther than this from the nominal is implausible [s] (a stumble, a missed stance,
an integration gone wrong): the landing stays open loop."""
MIN_WARP_RATE, MAX_WARP_RATE = 0.6, 1.6
"""The warped sequence runs at most this much slower / faster than its own time: the landing
shift is clipped to keep the swing within the motors' reach."""
PITCH_HORIZON_S = 0.08
"""The second stance's length [s]: the pitch rate at touch-down over this, added to the pitch,
is the pitch the body would take off with if the thrust changed nothing."""
MAX_PITCH_ERROR_DEG = 15.0
"""A predicted take-off pitch farther than this from the nominal is implausible [deg]: the
release stays open loop."""
MAX_RELEASE_SHIFT_DEG = 25.0
"""The front / hind legs' second release moves by at most this [deg]. The stance's motors run
at the current limit: a reference that leads its leg by more than kp / supply (14 deg) pushes
no harder, so only a shift that brings a pair's lead below that changes its thrust."""
RAMP_IN_S = 0.01
"""The release shift is ramped in over this from the touch-down's detection [s] (the stance
lasts 0.08 s: the shift must act through it, not only at its end)."""

LANDING_GAIN = 0.5
"""Default ``[leap] feedback_landing_gain``: half the predicted shift of the touch-down (chosen
on the tuning approaches, docs/leap.md "Feedback in the leap": 1.0 cleared one fewer)."""
PITCH_GAIN = 3.0
"""Default ``[leap] feedback_pitch_gain`` [deg of release per deg of pitch] (chosen on the
tuning approaches: 1 and 2 too weak to bring a pair out of the current limit, 5 no better)."""


@dataclass(frozen=True)
class ImuReading:
    """What the controller reads from the IMU at a tick: attitude pitch [rad] and pitch rate
    [rad/s] (paper sign: + head down) and the accelerometer's specific force (3,) [m/s^2]."""

    pitch: float
    pitch_rate: float
    accel: tuple[float, float, float]


@dataclass(frozen=True)
class FeedbackSettings:
    """The leap's feedback: the mode, the nominals of the lead tripod's leap and the gains."""

    mode: str = "none"
    apex2: float | None = None
    """Nominal second flight's apex [s from the trigger], as the detector here estimates it."""
    pitch2: float | None = None
    """Nominal predicted take-off pitch ``pitch + PITCH_HORIZON_S * rate`` at the detected
    second touch-down [deg]."""
    landing_gain: float = LANDING_GAIN
    """Fraction of the predicted touch-down's shift the landing swing follows."""
    pitch_gain: float = PITCH_GAIN
    """Front / hind release shift [deg] per degree of predicted pitch error."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise HexleapError(f"leap feedback = {self.mode!r}; known: {', '.join(MODES)}")

    @property
    def landing(self) -> bool:
        return self.mode in ("landing", "both")

    @property
    def pitch(self) -> bool:
        return self.mode in ("pitch", "both")


class LeapFeedback:
    """One leap's feedback: fed each tick (:meth:`observe`), read by the reference
    (:meth:`warp`, :meth:`offset`). Until it acts, the sequence runs as it is."""

    def __init__(self, settings: FeedbackSettings, knots: dict, resume_time: float,
                 rate: float, legs=LEG_NAMES) -> None:
        self.s, self.k = settings, dict(knots or {})
        self.resume_time, self.dt = resume_time, 1.0 / rate
        self.pair = np.array([PAIRS.index(leg.split("_")[0]) for leg in legs])
        self._acc: list[np.ndarray] = []
        self._t: float | None = None
        self.vz = 0.0
        """Vertical speed [m/s] integrated from the trigger (the accelerometer, the pitch)."""
        self.apex2: float | None = None
        self._lift: tuple[float, float] | None = None  # the last pushing tick: (tt, vz)
        self.phase = "first_step"  # -> first_flight -> second_stance -> second_flight
        self.touchdown2: float | None = None
        self.takeoff2: float | None = None
        self.pitch_error_deg: float | None = None
        self.release_shift_deg = 0.0
        self.landing_shift = 0.0
        self._warp: tuple[float, float] | None = None  # (from, shifted arrival)
        self._ramp: float | None = None  # the release shift's ramp start [s, sequence time]
        self.events: list[dict] = []
        """What the feedback measured and did (or why not), for the controller's log."""

    # -- the detector --------------------------------------------------------------------------
    def observe(self, tt: float, imu: ImuReading | None) -> None:
        """The tick at ``tt`` [s from the trigger]; None: no IMU reading (nothing measured)."""
        if imu is None or self.phase == "done":
            return
        f = np.asarray(imu.accel, dtype=float)
        if self._t is not None:  # world vertical specific force, less g
            self.vz += ((math.cos(imu.pitch) * f[2] - math.sin(imu.pitch) * f[0] - G)
                        * (tt - self._t))
        self._t = tt
        if self.phase == "second_stance" and float(np.linalg.norm(f)) > LIFT_OFF_MS2:
            self._lift = (tt, self.vz)
        self._acc.append(f)
        if len(self._acc) > WINDOW_TICKS:
            self._acc.pop(0)
        if len(self._acc) < WINDOW_TICKS:
            return
        a = float(np.linalg.norm(np.mean(self._acc, axis=0)))
        k = self.k
        # free fall before half the first thrust would be a stumble, not the first flight
        if self.phase == "first_step" and a < FREE_FALL_MS2 and tt > k.get("t_release1", 0.0) / 2:
            self.phase = "first_flight"
        elif self.phase == "first_flight" and a > STANCE_MS2:
            self.phase, self.touchdown2 = "second_stance", tt
            self._at_touchdown(tt, imu)
        elif (self.phase == "second_stance" and tt >= self.touchdown2 + MIN_STANCE_S
              and a < FREE_FALL_MS2 and self._lift is not None):
            self.phase, self.takeoff2 = "second_flight", self._lift[0]
            self._at_takeoff(tt)
        if (self.phase not in ("second_flight", "done")
                and tt > k.get("t_release2", self.resume_time) + TAKEOFF_WINDOW_S):
            self.events.append({"feedback": "no second take-off seen", "phase": self.phase})
            self.phase = "done"

    # -- the pitch feedback ---------------------------------------------------------------------
    def _at_touchdown(self, tt: float, imu: ImuReading) -> None:
        e = math.degrees(imu.pitch + PITCH_HORIZON_S * imu.pitch_rate)
        ev = {"feedback": "touchdown2", "tt": round(tt, 4), "pitch_pred_deg": round(e, 3)}
        self.events.append(ev)
        if not self.s.pitch:
            return
        k = self.k
        if self.s.pitch2 is None or "t_release2" not in k:
            ev["fallback"] = "no nominal pitch or knots"
            return
        err = e - self.s.pitch2
        self.pitch_error_deg = err
        if abs(err) > MAX_PITCH_ERROR_DEG or tt >= k["t_release2"]:
            ev["fallback"] = "implausible" if abs(err) > MAX_PITCH_ERROR_DEG else "too late"
            return
        # head up (err < 0): front legs release later, hind legs earlier (module doc)
        shift = -self.s.pitch_gain * err
        self.release_shift_deg = min(max(shift, -MAX_RELEASE_SHIFT_DEG), MAX_RELEASE_SHIFT_DEG)
        self._ramp = tt
        ev["release_shift_deg"] = round(self.release_shift_deg, 3)

    def offset(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """(angle [rad], its rate per second of sequence time) added to the legs at sequence
        time ``s``: front legs + shift, hind legs - shift, ramped in over
        :data:`RAMP_IN_S` from the touch-down, held through the release and each pair's
        hold, ramped out by its landing arrival."""
        zero = np.zeros(len(self.pair))
        if self._ramp is None or not self.release_shift_deg:
            return zero, zero
        k = self.k
        t_rel = k["t_release2"]
        t_hold = t_rel + max(0.0, min(k.get("hold2", 0.0), self.resume_time - t_rel - 0.02))
        t_land = k.get("t_land") or self.resume_time
        stagger = k.get("land_stagger", 0.0)
        d = math.radians(self.release_shift_deg)
        q, w = zero.copy(), zero.copy()
        for j, p in enumerate(self.pair):
            if p == 1:
                continue
            sign = 1.0 if p == 0 else -1.0
            lag = p * stagger
            pts = ((self._ramp, 0.0), (min(self._ramp + RAMP_IN_S, t_rel), 1.0),
                   (t_hold + lag, 1.0), (t_land + lag, 0.0))
            for (a, fa), (b, fb) in itertools.pairwise(pts):
                if a <= s < b:
                    f = (s - a) / (b - a)
                    q[j] = sign * d * (fa + f * (fb - fa))
                    w[j] = sign * d * (fb - fa) / (b - a)
                    break
        return q, w

    # -- the landing feedback -------------------------------------------------------------------
    def _at_takeoff(self, tt: float) -> None:
        """Free fall seen at ``tt``: the flight from the take-off (the last pushing tick)."""
        t_off, vz = self._lift
        self.apex2 = t_off + vz / G
        ev = {"feedback": "takeoff2", "tt": round(tt, 4), "takeoff": round(t_off, 4),
              "vz": round(vz, 4), "apex": round(self.apex2, 4)}
        self.events.append(ev)
        self.phase = "done"
        if not self.s.landing:
            return
        t_land = self.k.get("t_land", 0.0)
        if self.s.apex2 is None or not t_land:
            ev["fallback"] = "no nominal apex or six-leg landing"
            return
        late = self.apex2 - self.s.apex2
        if abs(late) > MAX_APEX_ERROR_S:
            ev["fallback"] = "implausible"
            return
        shift = self.s.landing_gain * 2.0 * late  # the touch-down: twice the apex's shift
        room = t_land - tt
        if room <= 0:
            ev["fallback"] = "too late"
            return
        # the warped time's rate within bounds: room / (room + shift) before the arrival,
        # (resume - t_land) / (resume - t_land - shift) after it
        after = self.resume_time - t_land
        lo = max(room / MAX_WARP_RATE - room, after * (1 - 1 / MIN_WARP_RATE))
        hi = min(room / MIN_WARP_RATE - room, after * (1 - 1 / MAX_WARP_RATE))
        self.landing_shift = min(max(shift, lo), hi)
        if self.landing_shift:
            self._warp = (tt, t_land + self.landing_shift)
        ev["landing_shift_s"] = round(self.landing_shift, 4)

    def warp(self, tt: float) -> tuple[float, float]:
        """(sequence time, its rate) at ``tt`` [s from the trigger]: the sequence's own time
        until the take-off; then the front legs' landing arrival moved by the shift, the
        resume kept."""
        if self._warp is None or tt <= self._warp[0]:
            return tt, 1.0
        t0, arrive = self._warp
        t_land = self.k["t_land"]
        if tt < arrive:
            r = (t_land - t0) / (arrive - t0)
            return t0 + (tt - t0) * r, r
        r = (self.resume_time - t_land) / (self.resume_time - arrive)
        return t_land + (tt - arrive) * r, r
