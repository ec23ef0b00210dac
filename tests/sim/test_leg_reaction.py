"""Why the leap's landing swing goes back under the body: a leg swung in flight turns the body
the other way. In free fall (no gravity, no contact) the robot's angular momentum stays zero,
so legs swung forward (the running direction) pitch the body head-up and legs swung back
pitch it head-down, by a few degrees per hundred degrees of swing (six 68 g legs against a
6.2 kg body): the sign and the momentum are physics, the size is what the leap design uses
(docs/leap.md, "The landing swing")."""

import math

import mujoco
import numpy as np
import pytest

from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim


def _swing(volts: float, steps: int = 400):
    sim = RobotSim(ExperimentConfig())
    m, d = sim.model, sim.data
    m.opt.gravity[:] = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d.qpos[2] = 1.0
    mujoco.mj_forward(m, d)
    root = m.body("chassis").id

    def pitch_and_momentum():
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        return sim.pitch(), float(d.subtree_angmom[root][1])

    th0, _ = pitch_and_momentum()
    q0 = d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]].copy()
    d.ctrl[:] = volts
    lmax = wmax = 0.0
    for _ in range(steps):
        mujoco.mj_step(m, d)
        lmax = max(lmax, abs(pitch_and_momentum()[1]))
        wmax = max(wmax, abs(float(d.qvel[4])))  # the free joint's pitch rate
    th1, _ = pitch_and_momentum()
    swing = d.qpos[m.jnt_qposadr[m.actuator_trnid[:, 0]]] - q0
    return math.degrees(th1 - th0), np.degrees(swing), lmax, wmax * sim.config.params.body.pitch_inertia


@pytest.mark.parametrize("volts", [12.0, -12.0])
def test_a_leg_swing_in_flight_turns_the_body_the_other_way(volts):
    body_deg, swing_deg, lmax, body_momentum = _swing(volts)
    assert np.all(np.sign(swing_deg) == np.sign(volts)) and np.all(np.abs(swing_deg) > 60)
    # pitch: positive = head down; a forward swing (positive hip angle) pitches head-up
    assert np.sign(body_deg) == -np.sign(volts)
    ratio = abs(body_deg) / float(np.mean(np.abs(swing_deg)))
    assert 0.005 < ratio < 0.06, ratio  # legs 6 x 0.068 kg on a 6.2 kg robot
    # the whole robot's angular momentum about the pitch axis stays zero (to the integrator's
    # error: under 1 % of what the body alone carries at its fastest)
    assert lmax < 0.01 * body_momentum, (lmax, body_momentum)
