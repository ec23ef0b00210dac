"""Sensor models of the robot (pure numpy: the simulator passes raw MuJoCo readings in)."""
