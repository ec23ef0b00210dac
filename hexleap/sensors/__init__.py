"""Sensor models: the IR rangefinder, and the lab's instruments (marker logger, force plate,
IMU). Pure numpy: the simulator passes raw MuJoCo readings in."""
