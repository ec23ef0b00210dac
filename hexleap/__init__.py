"""hexleap: model-based development of dynamic leaping in RHex-style hexapod robots."""

import os

# hexleap renders headless (report filmstrips, dm_control tasks): MuJoCo's EGL back end unless
# the user chose another. Set before anything imports mujoco, which reads it once.
os.environ.setdefault("MUJOCO_GL", "egl")

from hexleap.params import RobotParams, default_params, load_params  # noqa: E402

__version__ = "0.1.0"
__all__ = ["RobotParams", "default_params", "load_params", "__version__"]
