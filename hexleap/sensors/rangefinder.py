"""A virtual Sharp GP2Y0A710 infrared rangefinder (the paper's obstacle sensor).

MuJoCo's ``rangefinder`` sensor (``ir_range``) gives the geometry: the distance along the
beam to the first surface, -1 when nothing is hit. This module adds what the real part does:

* **Valid range** 1.0-5.5 m (datasheet: 100-550 cm). Beyond 5.5 m, or with no surface hit,
  the part gives no usable reading (``None``).
* **Fold-back below 1.0 m**: the output voltage peaks near the minimum range and falls again
  closer in, so a near object reads as a far one. Modelled as the mirror of the 1/d output
  curve about its peak: a true distance d < d_min reads d_min^2 / d (0.5 m reads 2.0 m). A
  folded reading looks valid; only knowing where it came from tells it apart, which is why
  :class:`ObstacleRanger` (below) accepts a reading only where the beam geometry says the
  surface it hit can be in the valid range.
* **Noise**: the output is ~ 1/d, so a constant output noise grows as d^2 in distance:
  sigma = :data:`NOISE_AT_1M_M` (d / 1 m)^2, Gaussian, seeded.
* **Update period** :data:`UPDATE_PERIOD_S` (~21 ms): a new reading that often, held between.

Mounting (:class:`hexleap.robot.mounts.RangerMount`, ours, stated): on the body's centre
line, on a post above the shell's top, set back behind its front face, the beam tilted below
the body's forward axis (it clears the shell's front edge). Set back so that the stance in which d_m is measured (front distance about d_j + (n_s + 1) d_s to
d_j + (n_s + 2) d_s) lies inside the valid range for the shipped d_j; tilted down so that the
beam crosses a 0.095 m hurdle's height band at those distances and meets the floor beyond
them. The running body pitches a few degrees each stride, so the beam sweeps the hurdle and
the floor. :class:`ObstacleRanger` uses the IMU pitch to place each reading's hit point: a
point at floor level (or below, which is what a folded floor reading gives: d_min^2/d is
farther than the floor) is rejected; only a hit above :data:`MIN_HIT_HEIGHT_M` counts as an
obstacle.

Pure numpy: the simulator passes the raw MuJoCo distance in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexleap.robot.mounts import RangerMount

MIN_RANGE_M = 1.0
"""Lower end of the valid range [m] (GP2Y0A710 datasheet: 100 cm)."""
MAX_RANGE_M = 5.5
"""Upper end of the valid range [m] (datasheet: 550 cm)."""
UPDATE_PERIOD_S = 0.021
"""Time between new readings [s] (datasheet measuring period 16.5 +- 3.7 ms plus output
settling; ~21 ms)."""
NOISE_AT_1M_M = 0.005
"""Reading noise std at 1 m [m]; grows as d^2 (ours: 0.5 % at 1 m, 2.5 % at 5 m)."""
MIN_HIT_HEIGHT_M = 0.03
"""A hit point lower than this above the floor is the floor, not an obstacle [m]: the
uncertainty of the hit height (sensor height +-1 cm in running, pitch lag of one update)."""


@dataclass
class SharpGP2Y0A710:
    """The part: raw geometric distance in, what the part would output (or None) out."""

    seed: int = 0
    noise_at_1m: float = NOISE_AT_1M_M
    period: float = UPDATE_PERIOD_S

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self._next = 0.0
        self.value: float | None = None
        self.fresh = False

    @staticmethod
    def ideal(distance: float) -> float | None:
        """The noise-free output for a true distance [m] (``-1`` or < 0: no surface)."""
        if distance < 0 or distance > MAX_RANGE_M:
            return None
        if distance < MIN_RANGE_M:
            folded = MIN_RANGE_M ** 2 / max(distance, 1e-3)
            return folded if folded <= MAX_RANGE_M else None
        return distance

    def update(self, t: float, distance: float) -> float | None:
        """Call every control tick; a new reading every ``period`` s, held between."""
        self.fresh = False
        if t + 1e-12 >= self._next:
            self._next = t + self.period
            r = self.ideal(distance)
            if r is not None:
                r += self.rng.normal(0.0, self.noise_at_1m * r * r)
                r = r if MIN_RANGE_M <= r <= MAX_RANGE_M else None
            self.value = r
            self.fresh = True
        return self.value


class ObstacleRanger:
    """Readings turned into "distance from the front of the robot to an obstacle", or None.

    ``sensor_height`` is the sensor's height above the floor in running [m] (from the robot's
    running height, known to its controller), ``pitch`` the body pitch from the IMU [rad]
    (paper sign: positive = head down). The beam points ``pitch + tilt`` below horizontal; a
    reading r hits at height h - r sin(pitch + tilt). A reading is used only when the part
    gave one in its valid range and its hit point lies at least :data:`MIN_HIT_HEIGHT_M`
    above the floor. A folded floor reading (d_min^2 / d > d) always places its hit point
    below the floor, so it is rejected too. The front distance is the reading's horizontal
    part minus the setback.
    """

    def __init__(self, mount: RangerMount, sensor_height: float) -> None:
        self.mount = mount
        self.h = sensor_height
        self.tilt = math.radians(mount.tilt_deg)

    def hit_height(self, reading: float, pitch: float) -> float:
        return self.h - reading * math.sin(pitch + self.tilt)

    def front_distance(self, reading: float | None, pitch: float) -> float | None:
        if reading is None or not (MIN_RANGE_M <= reading <= MAX_RANGE_M):
            return None
        if self.hit_height(reading, pitch) < MIN_HIT_HEIGHT_M:
            return None
        return reading * math.cos(pitch + self.tilt) - self.mount.setback
