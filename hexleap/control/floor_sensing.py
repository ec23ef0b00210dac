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


def _window(name: str, window) -> tuple[float, float]:
    t0, t1 = window
    if not 0.0 <= t0 < t1:
        raise HexleapError(f"{name} {list(window)} s must be two times from the start, the "
                           "first >= 0 and below the second")
    return float(t0), float(t1)


@dataclass
class _Spread:
    """The running standard deviation of the readings inside one window."""

    window: tuple[float, float]
    name: str
    n: int = 0
    total: float = 0.0
    total2: float = 0.0
    value: float | None = None
    """The std [m/s^2] once the window has closed (None before)."""

    def update(self, t: float, x: float) -> bool:
        """True at the tick the window closes."""
        if self.value is not None or t < self.window[0]:
            return False
        if t <= self.window[1]:
            self.n += 1
            self.total += x
            self.total2 += x * x
            return False
        if self.n < 2:
            raise HexleapError(f"{self.name} {list(self.window)} s held {self.n} IMU "
                               "reading(s): the floor cannot be read")
        mean = self.total / self.n
        self.value = math.sqrt(max(0.0, self.total2 / self.n - mean * mean))
        return True


@dataclass
class FloorReader:
    """The vertical specific force's standard deviation over ``window`` [s from the start]
    against ``threshold`` [m/s^2] (below it, the floor is grippy; None: never read grippy),
    and over ``slippery_window`` (None: ``window``) against ``slippery_threshold`` [m/s^2]
    (above it, slippery; None: never read slippery). The slippery reading may come from an
    earlier window than the grippy one: the first half-second from rest, at full thrust,
    tells the slip apart with less of the robot's weight in it (docs/leap.md)."""

    window: tuple[float, float]
    threshold: float | None
    slippery_threshold: float | None = None
    slippery_window: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        self.window = _window("floor window", self.window)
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
        self._main = _Spread(self.window, "floor window")
        self._slip = self._main
        if self.slippery_window is not None:
            self.slippery_window = _window("floor slippery window", self.slippery_window)
            if self.slippery_window != self.window:
                self._slip = _Spread(self.slippery_window, "floor slippery window")

    @property
    def spread(self) -> float | None:
        """The std [m/s^2] over ``window`` once it has closed (None before)."""
        return self._main.value

    @property
    def slippery_spread(self) -> float | None:
        """The std [m/s^2] over the slippery reading's window once it has closed."""
        return self._slip.value

    @property
    def done(self) -> bool:
        """Whether every window has closed."""
        return self._main.value is not None and self._slip.value is not None

    @property
    def grippy(self) -> bool | None:
        """Whether the floor reads grippy; None while it is not read."""
        reading = self.reading
        return None if reading is None else reading == "grippy"

    @property
    def reading(self) -> str | None:
        """``grippy``, ``slippery`` or ``nominal``; None while not read. A slippery reading
        stands as soon as its window closes; grippy and nominal wait for ``window``."""
        slip = self._slip.value
        if (self.slippery_threshold is not None and slip is not None
                and slip > self.slippery_threshold):
            return "slippery"
        if self._main.value is None or (self.slippery_threshold is not None and slip is None):
            return None
        if self.threshold is not None and self._main.value < self.threshold:
            return "grippy"
        return "nominal"

    def update(self, t: float, vertical_accel: float) -> bool:
        """One tick's vertical specific force [m/s^2] at ``t``; True at the tick a window
        closes (each is read then, once)."""
        closed = self._main.update(t, vertical_accel)
        if self._slip is not self._main:
            closed = self._slip.update(t, vertical_accel) or closed
        return closed
