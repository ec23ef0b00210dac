"""The planar three-leg model of the paper's Sec. II: R-SLIP legs, stance dynamics, lift-off
events and ballistic flight, spelled out as a hybrid system."""

from hexleap.model.kernel_cache import invalidate_stale_cache

invalidate_stale_cache()  # before any kernel module is imported (kernel_cache says why)
