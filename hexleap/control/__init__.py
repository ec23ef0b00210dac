"""Controllers of the MuJoCo robot: the Buehler clock (alternating-tripod running)."""

from hexleap.control.buehler_clock import BuehlerClock, GaitParams, PDVoltage, TripodClock

__all__ = ["BuehlerClock", "GaitParams", "PDVoltage", "TripodClock"]
