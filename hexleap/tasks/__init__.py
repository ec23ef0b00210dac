"""The robot as dm_control environments, for learning-based or other controllers.

``hexleap.tasks.load(name, seed=None)`` returns a ``dm_env.Environment``; ``TASKS`` names them
(``run``, ``hurdle``). See :mod:`hexleap.tasks.hexapod`.
"""

from __future__ import annotations

import os

# no display here: dm_control picks its OpenGL backend at import; EGL renders offscreen
os.environ.setdefault("MUJOCO_GL", "egl")

from hexleap.tasks.hexapod import TASKS, HexapodPhysics, load  # noqa: E402

__all__ = ["TASKS", "HexapodPhysics", "load"]
