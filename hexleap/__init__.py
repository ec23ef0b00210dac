"""hexleap: model-based development of dynamic leaping in RHex-style hexapod robots."""

from hexleap.params import RobotParams, default_params, load_params

__version__ = "0.1.0"
__all__ = ["RobotParams", "default_params", "load_params", "__version__"]
