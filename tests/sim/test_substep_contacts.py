"""Events shorter than a control tick are seen: the step's ``watch`` observes every physics
state once, it does not change the trajectory, and the obstacle's contact sensors fire on a
touch that a tick-end contact list would miss.

The finding behind these tests: in the shipped hurdle leap the chassis' tail struck the
hurdle's top edge for two of the four physics steps of one 2 ms tick (an upward impulse of
about 1 N s, the robot's COM "falling at 9.0 m/s^2" over the flight); the trial's tick-end
contact list showed nothing and called the leap cleared.
"""

import mujoco
import numpy as np
import pytest

from hexleap.robot.scenes import TOUCH_SENSOR, compile_obstacle_scene
from hexleap.sim.leap_config import LeapSettings, load_leap_config
from hexleap.sim.leap_trial import LeapTrial
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim

HURDLE = "experiments/hurdle.toml"


def _com_sensor(sim):
    return sim.data.sensordata[sim.index.com_pos].copy()


def test_watch_sees_each_physics_state_once_and_changes_nothing():
    a, b = RobotSim(ExperimentConfig()), RobotSim(ExperimentConfig())
    ref = RobotSim(ExperimentConfig())
    a.data.ctrl[:] = b.data.ctrl[:] = ref.data.ctrl[:] = 6.0  # all hips driven: legs move
    seen = []
    ticks = 25
    for _ in range(ticks):
        a.advance(a.substeps, lambda: seen.append(_com_sensor(a)))
        b.advance(b.substeps)
    # the same trajectory with and without the observer, bit for bit
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.qvel, b.data.qvel)
    # a reference stepped one physics step at a time: its states after steps 1..n
    states = []
    m, d = ref.model, ref.data
    for _ in range(ticks * ref.substeps):
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        states.append(d.sensordata[ref.index.com_pos].copy())
    assert len(seen) == len(states) == ticks * a.substeps
    np.testing.assert_allclose(np.array(seen), np.array(states), atol=1e-12)


def test_obstacle_touch_sensor_reads_a_touch_and_only_a_touch():
    config, leap, base = load_leap_config(HURDLE)
    model = compile_obstacle_scene("hurdle", config.params, config.model, 1.0)
    sim = RobotSim(config, model)
    adr = model.sensor_adr[model.sensor(TOUCH_SENSOR.format("hurdle")).id]
    sim.place_on_floor(0.001)
    assert sim.data.sensordata[adr] == 0.0  # standing 0.75 m before it
    _push_into_hurdle(sim, model.geom("hurdle").id, 0.002)
    assert sim.data.sensordata[adr] >= 1.0


def _push_into_hurdle(sim, hurdle: int, depth: float) -> None:
    """Move the robot forward until its nearest geom is ``depth`` [m] into the hurdle."""
    m, d = sim.model, sim.data
    geoms = [int(g) for g in np.flatnonzero(sim.index.robot_geoms) if m.geom_contype[g]]
    for _ in range(20):  # the nearest points need not lie along x: close in by steps
        gap = min(mujoco.mj_geomDistance(m, d, g, hurdle, 2.0, None) for g in geoms)
        if gap <= -depth / 2:
            return
        pos = sim.root_position()
        sim.set_root_pose([pos[0] + gap + depth, pos[1], pos[2]], sim.body_quat())
    raise AssertionError("could not push the robot into the hurdle")


def test_a_touch_marks_the_trial_touched_and_its_clearance_negative():
    config, leap, base = load_leap_config(HURDLE)
    trial = LeapTrial(config, LeapSettings(scene="hurdle", start_distance=0.5,
                                           knots=(45, 0.06, -35, 0.2, 60, 0.28, 0.45)), base)
    sim = trial.sim
    assert trial.advance(5) and not trial.touched and trial.clearance > 0.05
    _push_into_hurdle(sim, sim.model.geom("hurdle").id, 0.003)  # a front leg 3 mm in
    trial.advance(1)
    assert trial.touched == {"hurdle"}
    assert trial.clearance < 0.0


def test_a_robot_in_the_air_with_its_legs_driven_falls_at_g():
    """No touch, no fall slower than g: the legs' motion is internal (the 9.0 m/s^2 "flight"
    of the old record was a touch between ticks)."""
    sim = RobotSim(ExperimentConfig())
    pos = sim.root_position()
    sim.set_root_pose([pos[0], pos[1], 2.0], [1, 0, 0, 0])
    sim.data.ctrl[:] = [12.0, -12.0, 8.0, -8.0, 12.0, 4.0]  # legs spinning, unequally
    t, vz = [], []
    for _ in range(100):
        seen = []
        sim.advance(sim.substeps, lambda: seen.append(sim.data.ncon))
        assert not any(seen)
        t.append(sim.time)
        vz.append(sim.vertical_speed())
    slope = np.polyfit(t, vz, 1)[0]
    assert slope == pytest.approx(-9.81, abs=1e-3)


def test_the_shell_on_the_ground_is_seen_at_its_physics_step_and_reported():
    """A robot dropped on its back's underside (legs turned up) lands on its shell: the trial
    notes the first physics state with the shell on the floor, and the record reports it
    beside ``cleared``; a robot on its legs never does."""
    config, leap, base = load_leap_config(HURDLE)
    settings = LeapSettings(scene="hurdle", start_distance=0.5,
                            knots=(45, 0.06, -35, 0.2, 60, 0.28, 0.45))
    trial = LeapTrial(config, settings, base)
    assert trial.advance(10)
    assert np.isnan(trial.rec.shell_first).all()
    assert not trial.result().shell_touched_ground
    trial = LeapTrial(config, settings, base)
    sim = trial.sim
    sim.set_hip_angles(np.full(6, np.pi))  # legs straight up
    pos = sim.root_position()
    h = sim.model.opt.timestep
    sim.set_root_pose([pos[0], pos[1], config.params.body.thickness / 2 + 0.002],
                      [1, 0, 0, 0])
    trial.ctl.step = lambda *a, **k: np.zeros(6)  # motors at 0 V: nothing but the fall
    assert trial.advance(15)
    first = np.array(trial.rec.shell_first)
    hit = int(np.flatnonzero(np.isfinite(first))[0])
    t_tick = trial.rec.t[hit] - sim.control_dt
    assert t_tick < first[hit] <= trial.rec.t[hit] + 1e-12
    assert (first[hit] / h) == pytest.approx(round(first[hit] / h), abs=1e-6)
    # 2 mm of free fall: about 20 ms
    assert 0.01 < first[hit] < 0.03
    r = trial.result()
    assert r.shell_touched_ground and r.shell_ground_s == pytest.approx(first[hit])
    assert not r.cleared
