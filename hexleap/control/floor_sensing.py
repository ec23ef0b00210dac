"""The floor read at the start: how far the floor holds the legs' thrust.

Running from rest, the robot's first second accelerates it with every stance at the motors'
current limit. Where the floor's grip cannot carry that thrust the rims slip and catch, and
the IMU's vertical specific force spreads; where it holds, the body rides smoothly. The
spread reads the grip against the robot's own weight (friction and mass together, as the
thrust meets them), the quantity that also sets how far the leap's second stance pitches the
body head-up (docs/leap.md, "The floor read at the start"). Every approach starts from rest,
so the reading does not depend on the start distance, except where the regulation starts
before the window closes (a start inside about 1.6 m): its shortened strides change the
spread.

:class:`FloorReader` takes the spread over a window of the run and says, once, how the floor
reads: grippy (the spread below one threshold), slippery (above another: the rims slip at
every thrust, the strides run short and the leap's second take-off is slower) or nominal. A
reading is the IMU's specific force as the controller gets it at a control tick (500 Hz; far
from the obstacle, where the trial does not watch every physics step, the tick's last sample,
not the feedback's mean over the tick); nothing here reads the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexleap.errors import HexleapError


@dataclass
class FloorReader:
    """The vertical specific force's standard deviation over ``window`` [s from the start]
    against ``threshold`` [m/s^2] (below it, the floor is grippy; None: never read grippy)
    and ``slippery_threshold`` [m/s^2] (above it, slippery; None: never read slippery)."""

    window: tuple[float, float]
    threshold: float | None
    slippery_threshold: float | None = None
    _n: int = 0
    _sum: float = 0.0
    _sum2: float = 0.0
    spread: float | None = None
    """The std [m/s^2] once the window has closed (None before)."""

    def __post_init__(self) -> None:
        t0, t1 = self.window
        if not 0.0 <= t0 < t1:
            raise HexleapError(f"floor window {list(self.window)} s must be two times from "
                               "the start, the first >= 0 and below the second")
        for name, value in (("threshold", self.threshold),
                            ("slippery threshold", self.slippery_threshold)):
            if value is not None and not value > 0.0:
                raise HexleapError(f"floor {name} {value} m/s^2 must be > 0")
        if self.threshold is None and self.slippery_threshold is None:
            raise HexleapError("a floor reader needs a grippy or a slippery threshold")
        if (self.threshold is not None and self.slippery_threshold is not None
                and not self.slippery_threshold > self.threshold):
            raise HexleapError(f"floor slippery threshold {self.slippery_threshold} m/s^2 "
                               f"must be above the grippy one, {self.threshold}")

    @property
    def grippy(self) -> bool | None:
        """Whether the floor reads grippy; None while the window is open."""
        return None if self.spread is None else self.reading == "grippy"

    @property
    def reading(self) -> str | None:
        """``grippy``, ``slippery`` or ``nominal``; None while the window is open."""
        if self.spread is None:
            return None
        if self.threshold is not None and self.spread < self.threshold:
            return "grippy"
        if self.slippery_threshold is not None and self.spread > self.slippery_threshold:
            return "slippery"
        return "nominal"

    def update(self, t: float, vertical_accel: float) -> bool:
        """One tick's vertical specific force [m/s^2] at ``t``; True at the tick the window
        closes (the floor is read then, once)."""
        if self.spread is not None or t < self.window[0]:
            return False
        if t <= self.window[1]:
            self._n += 1
            self._sum += vertical_accel
            self._sum2 += vertical_accel * vertical_accel
            return False
        if self._n < 2:
            raise HexleapError(f"floor window {list(self.window)} s held {self._n} IMU "
                               "reading(s): the floor cannot be read")
        mean = self._sum / self._n
        self.spread = math.sqrt(max(0.0, self._sum2 / self._n - mean * mean))
        return True
