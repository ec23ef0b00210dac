"""Virtual Sharp infrared rangefinders: the GP2Y0A710 (the paper's obstacle sensor, looking
ahead) and the GP2Y0A41SK0F (ours, looking down ahead of the front: it finds the ditch's edge).

Both are one model (:class:`SharpIR`) with one documented parameter set per part
(:class:`IRPart`: :data:`GP2Y0A710`, :data:`GP2Y0A41SK0F`); what follows is said of the
GP2Y0A710, the GP2Y0A41SK0F differs only in its numbers (valid range 4-30 cm, noise
:data:`GP2Y0A41SK0F`'s) and its use (:class:`EdgeFinder`, at the end).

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

The downward part (:class:`~hexleap.robot.mounts.DownRangerMount`): MuJoCo's ``ir_down_range``
rangefinder, the same ray cast. On the runway its ray meets the floor a few centimetres ahead
of the robot's front; past the ditch's near edge it goes down into the gap (the ditch floor
lies 0.3 m lower, out of the part's 30 cm), so the reading jumps from the floor's distance to
no return. :class:`EdgeFinder` turns that jump into "the edge is this far ahead of the front,
seen at this time" (an :class:`EdgeSighting`), once.

Pure numpy: the simulator passes the raw MuJoCo distance in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from hexleap.robot.mounts import DownRangerMount, RangerMount


@dataclass(frozen=True)
class IRPart:
    """One Sharp triangulating IR part's model: valid range, update period and noise. Its
    output voltage goes as ~1/d, so a constant output noise grows as d^2 in distance: the
    reading's std is ``noise`` at ``noise_distance`` and (d / noise_distance)^2 times that
    elsewhere. Below ``min_range`` the output folds back (a true d reads min_range^2 / d)."""

    name: str
    min_range: float
    """Lower end of the valid range [m] (datasheet)."""
    max_range: float
    """Upper end of the valid range [m] (datasheet)."""
    period: float
    """Time between new readings [s] (datasheet measuring period plus output settling)."""
    noise: float
    """Reading noise std at ``noise_distance`` [m] (ours)."""
    noise_distance: float
    """Where ``noise`` is given [m]."""


GP2Y0A710 = IRPart("Sharp GP2Y0A710", min_range=1.0, max_range=5.5, period=0.021,
                   noise=0.005, noise_distance=1.0)
"""The forward obstacle sensor: datasheet 100-550 cm, measuring period 16.5 +- 3.7 ms plus
output settling (~21 ms); noise ours, 0.5 % at 1 m (2.5 % at 5 m)."""
GP2Y0A41SK0F = IRPart("Sharp GP2Y0A41SK0F", min_range=0.04, max_range=0.30, period=0.021,
                      noise=0.0005, noise_distance=0.10)
"""The downward edge sensor: datasheet 4-30 cm, measuring period 16.5 +- 3.7 ms plus output
settling (~21 ms, as the GP2Y0A710); noise ours, 0.5 % at 10 cm (1.5 % at 30 cm)."""

MIN_RANGE_M = GP2Y0A710.min_range
"""Lower end of the GP2Y0A710's valid range [m] (datasheet: 100 cm)."""
MAX_RANGE_M = GP2Y0A710.max_range
"""Upper end of the GP2Y0A710's valid range [m] (datasheet: 550 cm)."""
UPDATE_PERIOD_S = GP2Y0A710.period
"""Time between new GP2Y0A710 readings [s] (datasheet measuring period 16.5 +- 3.7 ms plus
output settling; ~21 ms)."""
NOISE_AT_1M_M = GP2Y0A710.noise
"""GP2Y0A710 reading noise std at 1 m [m]; grows as d^2 (ours: 0.5 % at 1 m, 2.5 % at 5 m)."""
MIN_HIT_HEIGHT_M = 0.03
"""A hit point lower than this above the floor is the floor, not an obstacle [m]: the
uncertainty of the hit height (sensor height +-1 cm in running, pitch lag of one update)."""


class SharpIR:
    """A part (:attr:`part`): raw geometric distance in, what the part would output (or None)
    out. A new reading every ``period`` s, held between; ``fresh`` says a tick got one."""

    part: ClassVar[IRPart]
    seed: int
    period: float

    def _start(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self._next = 0.0
        self.value: float | None = None
        self.fresh = False

    @property
    def noise_std(self) -> float:
        """Reading noise std at the part's ``noise_distance`` [m]."""
        return self.part.noise

    @classmethod
    def ideal(cls, distance: float) -> float | None:
        """The noise-free output for a true distance [m] (``-1`` or < 0: no surface)."""
        lo, hi = cls.part.min_range, cls.part.max_range
        if distance < 0 or distance > hi:
            return None
        if distance < lo:
            folded = lo ** 2 / max(distance, 1e-3)
            return folded if folded <= hi else None
        return distance

    def update(self, t: float, distance: float) -> float | None:
        """Call every control tick; a new reading every ``period`` s, held between."""
        self.fresh = False
        if t + 1e-12 >= self._next:
            self._next = t + self.period
            r = self.ideal(distance)
            if r is not None:
                x = r / self.part.noise_distance
                r += self.rng.normal(0.0, self.noise_std * x * x)
                r = r if self.part.min_range <= r <= self.part.max_range else None
            self.value = r
            self.fresh = True
        return self.value


@dataclass
class SharpGP2Y0A710(SharpIR):
    """The forward part (:data:`GP2Y0A710`)."""

    part: ClassVar[IRPart] = GP2Y0A710
    seed: int = 0
    noise_at_1m: float = NOISE_AT_1M_M
    period: float = UPDATE_PERIOD_S

    def __post_init__(self) -> None:
        self._start()

    @property
    def noise_std(self) -> float:
        return self.noise_at_1m


@dataclass
class SharpGP2Y0A41SK0F(SharpIR):
    """The downward part (:data:`GP2Y0A41SK0F`)."""

    part: ClassVar[IRPart] = GP2Y0A41SK0F
    seed: int = 0
    period: float = GP2Y0A41SK0F.period

    def __post_init__(self) -> None:
        self._start()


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


FLOOR_TOLERANCE_M = 0.03
"""A downward reading within this of the level floor's distance along the ray is the floor
[m] (the running bounce, ~1 cm, and the pitch's lag of one update)."""
EDGE_JUMP_M = 0.06
"""A downward reading this much farther than the floor's distance, or no return, is the ray
past the edge [m]."""
RANGE_MARGIN_M = 0.02
"""The finder decides only while the floor's distance along the ray lies this far inside the
part's valid range [m]: nearer its 30 cm end a pitched-up body's floor gives no return too."""
MIN_FLOOR_READINGS = 5
"""Floor readings in a row before the edge can be seen (the runway under the ray)."""
EDGE_CONFIRM = 2
"""Successive past-the-edge readings that make the sighting (one is a stray)."""


class EdgeSighting(NamedTuple):
    """The ditch's near edge as the downward sensor saw it: at time ``t`` [s] it lay
    ``distance`` [m] ahead of the robot's front."""

    t: float
    distance: float


class EdgeFinder:
    """Downward readings turned into one :class:`EdgeSighting` (the ditch's near edge), or
    None.

    ``body_height`` is the chassis centre's running height [m] (known to the controller),
    ``length`` the body length; each reading comes with the IMU pitch [rad] (positive = head
    down). A fresh reading is the floor when it lies within :data:`FLOOR_TOLERANCE_M` of the
    level floor's distance along the ray at this pitch (:meth:`DownRangerMount.floor_range`),
    past the edge when it is no return or :data:`EDGE_JUMP_M` farther. After
    :data:`MIN_FLOOR_READINGS` floor readings, :data:`EDGE_CONFIRM` past-the-edge ones in a row
    are the edge: it lies where the first of them met the floor level
    (:meth:`DownRangerMount.floor_ahead`, at that reading's pitch), at most one update's travel
    (~2 cm) beyond the true edge. While the floor's distance is not within
    :data:`RANGE_MARGIN_M` inside the valid range (pitched far up or down) a reading decides
    nothing. The sighting is made once; afterwards :meth:`update` gives None."""

    def __init__(self, mount: DownRangerMount, body_height: float, length: float,
                 part: IRPart = GP2Y0A41SK0F) -> None:
        self.mount, self.h, self.length, self.part = mount, body_height, length, part
        self.floor_readings = 0
        self._past: list[tuple[float, float]] = []
        self.sighting: EdgeSighting | None = None

    def expected(self, pitch: float) -> float:
        """The level floor's distance along the ray at this pitch [m]."""
        return self.mount.floor_range(self.mount.height(self.h, self.length, pitch), pitch)

    def update(self, t: float, reading: float | None, fresh: bool,
               pitch: float) -> EdgeSighting | None:
        if not fresh or self.sighting is not None:
            return None
        floor = self.expected(pitch)
        if not (self.part.min_range + RANGE_MARGIN_M <= floor
                <= self.part.max_range - RANGE_MARGIN_M):
            return None
        if reading is not None and abs(reading - floor) <= FLOOR_TOLERANCE_M:
            self.floor_readings += 1
            self._past = []
            return None
        if reading is None or reading > floor + EDGE_JUMP_M:
            if self.floor_readings < MIN_FLOOR_READINGS:
                return None
            m = self.mount
            self._past.append((t, m.floor_ahead(m.height(self.h, self.length, pitch),
                                                self.length, pitch)))
            if len(self._past) >= EDGE_CONFIRM:
                self.sighting = EdgeSighting(*self._past[0])
                return self.sighting
            return None
        self._past = []  # neither floor nor past the edge (a step, a stray): start again
        return None
