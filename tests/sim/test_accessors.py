"""The simulation's named physics accessors read what they say (physical checks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexleap.params import default_params
from hexleap.robot import constants as C
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim

P = default_params()
G = 9.81




def test_standing_robot_weighs_m_g_on_the_floor_and_the_imu_reads_gravity(standing, hold):
    f = standing.ground_reaction()
    assert f[2] == pytest.approx(P.body.mass * G, rel=0.05)  # one instant: the legs still ring
    # over 0.2 s the ringing averages out: the floor carries the weight
    mean = np.zeros(3)
    for _ in range(100):
        standing.step(hold)
        mean += standing.ground_reaction() / 100
    assert mean[2] == pytest.approx(P.body.mass * G, rel=0.01)
    assert np.hypot(f[0], f[1]) < 0.05 * f[2]
    assert standing.imu_accel()[2] == pytest.approx(G, rel=0.02)
    assert np.abs(standing.imu_gyro()).max() < 0.05
    assert abs(standing.forward_speed()) < 0.01 and abs(standing.vertical_speed()) < 0.01
    assert standing.upright() > 0.999


def test_com_sits_where_the_parameter_set_puts_it(standing):
    # l_c ahead of the middle hips (the chassis frame), h_c below the hip line
    com, root = standing.com_position(), standing.root_position()
    assert com[0] - root[0] == pytest.approx(P.body.com_ahead_of_mid_hip, abs=2e-3)
    assert com[2] - root[2] == pytest.approx(-P.body.com_below_hips, abs=2e-3)
    assert standing.height() == com[2]


def test_hip_sensors_are_the_hip_joints_and_in_legs_order():
    sim = RobotSim(ExperimentConfig())
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    sim.set_hip_angles(q)
    assert sim.hip_angles() == pytest.approx(q)
    for _ in range(5):
        sim.step()
    # sensors describe the current state after a step (not the one a physics step earlier)
    ix = sim.index
    assert np.array_equal(sim.hip_angles(), sim.data.qpos[ix.hip_qpos])
    assert np.array_equal(sim.hip_speeds(), sim.data.qvel[ix.hip_dof])


def test_pitch_sign_markers_and_rangefinder_of_a_body_pitched_head_down():
    sim = RobotSim(ExperimentConfig())
    a, z = math.radians(10.0), 0.3
    # rotation by +a about +y: the paper's positive pitch, head down
    sim.set_root_pose([0.0, 0.0, z], [math.cos(a / 2), 0.0, math.sin(a / 2), 0.0])
    assert sim.pitch() == pytest.approx(a)
    front, rear_left, _ = sim.marker_positions()
    assert front[2] < rear_left[2]  # head down
    # the IR ray leaves along the body's +x, tilted down by its mount, and hits the floor
    from hexleap.robot.mounts import RangerMount
    site = sim.data.site_xpos[sim.model.site(C.IR_SITE).id]
    down = a + math.radians(RangerMount().tilt_deg)
    # (the MJCF keeps the site's quaternion to 6 decimals: the beam's angle to ~2e-6 rad)
    assert sim.rangefinder() == pytest.approx(site[2] / math.sin(down), rel=2e-5)
    # head up, nothing ahead: MuJoCo's -1
    sim.set_root_pose([0.0, 0.0, z], [math.cos(-a / 2), 0.0, math.sin(-a / 2), 0.0])
    assert sim.pitch() == pytest.approx(-a) and sim.rangefinder() == -1.0


def test_forward_speed_and_pitch_rate_are_the_rates_of_position_and_pitch():
    sim = RobotSim(ExperimentConfig())
    for _ in range(300):
        sim.step()
    x0, th0, dt = sim.com_position()[0], sim.pitch(), sim.model.opt.timestep
    v, w = sim.forward_speed(), sim.pitch_rate()
    sim.step(lambda s: s.data.ctrl.copy())  # one control step = substeps physics steps
    x1, th1 = sim.com_position()[0], sim.pitch()
    h = sim.substeps * dt
    # first order over 2 ms, while the robot runs: within a few per cent of the rate scale
    assert (x1 - x0) / h == pytest.approx(v, abs=0.05)
    assert (th1 - th0) / h == pytest.approx(w, abs=0.05 * max(1.0, abs(w)))


def test_motor_torques_are_the_hip_torques_within_the_drivers_limit():
    from hexleap.robot.motor import hip_torque_limit
    sim = RobotSim(ExperimentConfig())
    peak = 0.0
    for _ in range(500):
        sim.step()
        tau = sim.motor_torques()
        peak = max(peak, float(np.abs(tau).max()))
    assert 0.5 < peak <= hip_torque_limit(P) * (1 + 1e-6)
