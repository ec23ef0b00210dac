"""One compiled scene and one standing robot, shared: the instruments' at-rest checks all read
the same 2 s trial."""

from __future__ import annotations

import numpy as np
import pytest

from hexleap.lab.instrumented import run_instrumented
from hexleap.params import default_params
from hexleap.robot.builder import compile_scene
from hexleap.sim.config import ExperimentConfig

STAND_S = 2.0
"""Standing trial length [s]: the flexible legs' bounce has decayed to < 0.1 % of the weight."""


def hold_legs_down(sim):
    """PD on the hip angles to 0 (legs straight down), the supply voltage's bounds."""
    v = sim.config.params.motor.voltage
    return np.clip(150 * -sim.hip_angles() - 1.5 * sim.hip_speeds(), -v, v)


@pytest.fixture(scope="session")
def scene():
    """The default scene, compiled once (0.3 s a compile) and shared: trials never change it."""
    return compile_scene(default_params())


@pytest.fixture(scope="session")
def standing(scene):
    from hexleap.lab.instrumented import Instruments
    from hexleap.sensors.force_plate import PlateSpec

    # the plate at the physics rate: its impulse is then the integrator's own (momentum test)
    return run_instrumented(ExperimentConfig(), seed=3, duration=STAND_S,
                            controller=hold_legs_down, model=scene,
                            instruments=Instruments(plate=PlateSpec(rate=4000.0)))
