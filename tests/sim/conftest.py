"""A robot standing on its six vertical legs, shared by the accessor and running tests."""

import numpy as np
import pytest

from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim


def hold_legs_down(sim):
    """PD on the hip angles to 0 (legs straight down), within the supply voltage."""
    v = sim.config.params.motor.voltage
    return np.clip(150 * -sim.hip_angles() - 1.5 * sim.hip_speeds(), -v, v)


@pytest.fixture(scope="module")
def standing():
    """The robot standing on its six vertical legs, held by PD at 0 rad, settled 1.5 s."""
    sim = RobotSim(ExperimentConfig())
    sim.set_hip_angles(np.zeros(6))
    sim.place_on_floor(0.001)
    for _ in range(750):
        sim.step(hold_legs_down)
    return sim


@pytest.fixture
def hold():
    """The standing controller, for tests that keep the robot standing."""
    return hold_legs_down
