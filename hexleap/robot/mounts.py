"""Where the robot carries its sensors: the mounts are part of the robot (the MJCF builder
places their sites), the sensor models in :mod:`hexleap.sensors` read through them."""

from __future__ import annotations

from dataclasses import dataclass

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
