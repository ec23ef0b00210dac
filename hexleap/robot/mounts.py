"""Where the robot carries its sensors: the mounts are part of the robot (the MJCF builder
places their sites), the sensor models in :mod:`hexleap.sensors` read through them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexleap.errors import HexleapError

MOUNT_SETBACK_M = 0.20
"""Sensor behind the shell's front face along the body axis [m] (ours)."""
MOUNT_ABOVE_SHELL_M = 0.02
"""Sensor above the shell's top [m] (ours: a short post)."""
BEAM_TILT_DEG = 3.0
"""Beam below the body's forward axis [deg] (ours): at the running height the beam crosses a
0.095 m hurdle's height band (3-9.5 cm above the floor) from ~1.34 to ~2.58 m sensor distance
(front ~1.14-2.38 m) and meets the level floor ~3.2 m ahead, shifted by the running pitch
swing (+-1-2 deg). Chosen so that an 11-stride regulation's d_m (front ~1.5-2.0 m) and its
closed-loop re-measurements (down to ~1.15 m) both see the hurdle (4.2 deg saw it only from
0.96-1.84 m)."""


@dataclass(frozen=True)
class RangerMount:
    """Where the sensor sits (body frame) and how the beam points."""

    setback: float = MOUNT_SETBACK_M
    above_shell: float = MOUNT_ABOVE_SHELL_M
    tilt_deg: float = BEAM_TILT_DEG

    def site_position(self, length: float, thickness: float) -> tuple[float, float, float]:
        """Body-frame position of the sensor (the chassis frame's origin is the shell's
        centre)."""
        return (length / 2 - self.setback, 0.0, thickness / 2 + self.above_shell)

    def height(self, body_height: float, thickness: float) -> float:
        """Sensor height above the floor for the chassis centre at ``body_height`` [m]."""
        return body_height + thickness / 2 + self.above_shell


DOWN_MOUNT_AHEAD_M = 0.06
"""The downward sensor ahead of the shell's front face [m] (ours: a short bracket), so that
its ray meets the floor ~0.26 m ahead of the front: the ditch's edge is seen before the
leap's trigger distance (0.216 m, docs/leap.md), in time for the next touch-down."""
DOWN_MOUNT_Z_M = 0.0
"""The downward sensor's height in the chassis frame [m]: the front face's mid-height."""
DOWN_BEAM_TILT_DEG = 30.0
"""The downward beam below the body's forward axis [deg] (ours): at the running height
(0.116 m) the floor is 0.232 m along the ray, inside the GP2Y0A41SK0F's 4-30 cm with room
for the running pitch and bounce (2 deg head up and 1 cm higher: 0.283 m), and 0.201 m
ahead of the sensor."""
DOWN_TILT_RANGE_DEG = (25.0, 75.0)
"""Tilts the downward mount may have [deg]: flatter, the floor at the running height is
beyond the 30 cm part's reach once the body pitches up; steeper, the floor point is under
the bracket, no look-ahead left."""


@dataclass(frozen=True)
class DownRangerMount:
    """Where the downward sensor sits (body frame, on a bracket ahead of the front face) and
    how its beam points (``tilt_deg`` below the body's forward axis). Pitch is the paper's
    sign: positive = head down."""

    ahead: float = DOWN_MOUNT_AHEAD_M
    z: float = DOWN_MOUNT_Z_M
    tilt_deg: float = DOWN_BEAM_TILT_DEG

    def __post_init__(self) -> None:
        lo, hi = DOWN_TILT_RANGE_DEG
        if not lo <= self.tilt_deg <= hi:
            raise HexleapError(f"down rangefinder tilt_deg = {self.tilt_deg!r} deg is out of "
                               f"[{lo:g}, {hi:g}] deg")

    @property
    def tilt(self) -> float:
        return math.radians(self.tilt_deg)

    def site_position(self, length: float, thickness: float) -> tuple[float, float, float]:
        """Body-frame position of the sensor (the chassis frame's origin is the shell's
        centre)."""
        return (length / 2 + self.ahead, 0.0, self.z)

    def height(self, body_height: float, length: float, pitch: float = 0.0) -> float:
        """Sensor height above a level floor [m] for the chassis centre at ``body_height``
        and the body pitched ``pitch`` [rad]."""
        x = length / 2 + self.ahead
        return body_height + self.z * math.cos(pitch) - x * math.sin(pitch)

    def floor_range(self, sensor_height: float, pitch: float = 0.0) -> float:
        """Distance along the ray to a level floor ``sensor_height`` below the sensor [m]."""
        return sensor_height / math.sin(self.tilt + pitch)

    def floor_ahead(self, sensor_height: float, length: float, pitch: float = 0.0) -> float:
        """Horizontal distance from the robot's front (the chassis frame's x plus half its
        length) to where the ray meets a level floor [m]."""
        x = length / 2 + self.ahead
        return (x * math.cos(pitch) + self.z * math.sin(pitch) - length / 2
                + sensor_height / math.tan(self.tilt + pitch))
