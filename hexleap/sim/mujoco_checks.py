"""The one check of MuJoCo's warning counters, shared by every simulation loop (the robot's
and the leg rig's): any warning means the state can no longer be trusted."""

from __future__ import annotations

import mujoco
import numpy as np

WARNING_NAMES = tuple(mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING))


def active_warnings(data: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far in ``data`` (empty: none)."""
    return [WARNING_NAMES[i] for i in np.flatnonzero(data.warning.number)]
