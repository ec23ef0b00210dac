"""The lab's instruments: marker logger (GTMS), force plate, IMU."""
