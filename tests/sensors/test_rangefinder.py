"""The virtual Sharp GP2Y0A710: valid range, fold-back, noise growth, update period, and the
hit-height test that keeps floor and folded readings out of the regulation."""

import math

import numpy as np
import pytest

from hexleap.robot.mounts import RangerMount
from hexleap.sensors.rangefinder import (MAX_RANGE_M, MIN_HIT_HEIGHT_M, MIN_RANGE_M,
                                         ObstacleRanger, SharpGP2Y0A710)


def test_valid_range_passes_distance_and_out_of_range_gives_nothing():
    assert SharpGP2Y0A710.ideal(2.0) == 2.0
    assert SharpGP2Y0A710.ideal(MAX_RANGE_M + 0.1) is None
    assert SharpGP2Y0A710.ideal(-1.0) is None  # MuJoCo: no surface hit


def test_fold_back_below_minimum_reads_farther_than_true():
    for d in (0.3, 0.6, 0.9):
        r = SharpGP2Y0A710.ideal(d)
        assert r is None or (r > MIN_RANGE_M and r > d)
    # the closer the object, the farther the folded reading (it recedes as the robot nears)
    assert SharpGP2Y0A710.ideal(0.6) > SharpGP2Y0A710.ideal(0.9)


def test_noise_grows_with_distance_and_is_seeded():
    def spread(d):
        s = SharpGP2Y0A710(seed=1, period=0.0)
        return np.std([s.update(0.002 * i, d) for i in range(400)])
    assert spread(4.0) > 5 * spread(1.5)
    a = SharpGP2Y0A710(seed=3, period=0.0)
    b = SharpGP2Y0A710(seed=3, period=0.0)
    assert [a.update(i * 0.01, 2.0) for i in range(5)] == [b.update(i * 0.01, 2.0) for i in range(5)]


def test_update_period_holds_the_reading():
    s = SharpGP2Y0A710(seed=0, noise_at_1m=0.0)
    fresh = [s.update(0.002 * i, 2.0 - 0.01 * i) is not None and s.fresh for i in range(50)]
    # a new reading every 21 ms: 5 in 100 ms of 2 ms ticks
    assert sum(fresh) == math.ceil(50 * 0.002 / s.period)


def test_floor_and_folded_floor_readings_are_rejected():
    mount = RangerMount()
    h = 0.165
    r = ObstacleRanger(mount, h)
    for pitch_deg in (2.0, 4.0, 6.0):
        p = math.radians(pitch_deg)
        floor = h / math.sin(p + r.tilt)
        reading = SharpGP2Y0A710.ideal(floor)
        if reading is not None:
            assert r.front_distance(reading, p) is None  # the floor is not an obstacle
    # an obstacle face hit halfway up a 0.095 m hurdle is accepted, at the right distance
    p = math.radians(0.0)
    d = (h - 0.05) / math.sin(p + r.tilt)
    assert MIN_RANGE_M <= d <= MAX_RANGE_M
    front = r.front_distance(d, p)
    assert front == pytest.approx(d * math.cos(p + r.tilt) - mount.setback)
    assert r.hit_height(d, p) >= MIN_HIT_HEIGHT_M


# -- the downward GP2Y0A41SK0F and the ditch's edge ------------------------------------------

def _sim(model=None):
    from hexleap.sim.config import ExperimentConfig
    from hexleap.sim.simulation import RobotSim
    config = ExperimentConfig()
    return RobotSim(config, model) if model is not None else RobotSim(config), config


@pytest.mark.parametrize("pitch_deg, z", [(0.0, 0.116), (3.0, 0.11), (-2.0, 0.125)])
def test_down_range_on_a_flat_floor_is_the_closed_form_along_its_ray(pitch_deg, z):
    """MuJoCo's ray from the bracket to the floor is mount height / sin(tilt + pitch), the
    mount height from the chassis height and pitch; the part reads it within its noise."""
    from hexleap.robot.mounts import DownRangerMount
    from hexleap.sensors.rangefinder import GP2Y0A41SK0F, SharpGP2Y0A41SK0F
    sim, config = _sim()
    a = math.radians(pitch_deg)
    sim.set_root_pose([0.0, 0.0, z], [math.cos(a / 2), 0.0, math.sin(a / 2), 0.0])
    mount = DownRangerMount(tilt_deg=config.model.down_ranger_tilt_deg)
    h = mount.height(z, config.params.body.length, a)
    expected = mount.floor_range(h, a)
    assert GP2Y0A41SK0F.min_range < expected < GP2Y0A41SK0F.max_range
    assert sim.down_rangefinder() == pytest.approx(expected, rel=2e-5)
    part = SharpGP2Y0A41SK0F(seed=4, period=0.0)
    readings = np.array([part.update(0.002 * i, sim.down_rangefinder()) for i in range(200)])
    sigma = GP2Y0A41SK0F.noise * (expected / GP2Y0A41SK0F.noise_distance) ** 2
    assert np.all(np.abs(readings - expected) <= 5 * sigma)
    assert abs(readings.mean() - expected) <= sigma


def test_down_range_over_the_ditch_is_no_return():
    """With the ditch's near edge 0.1 m ahead of the front, the ray (its floor point ~0.26 m
    ahead) goes down into the gap: the ditch floor is beyond the part's 30 cm."""
    from hexleap.robot.scenes import compile_obstacle_scene
    from hexleap.sensors.rangefinder import GP2Y0A41SK0F, SharpGP2Y0A41SK0F
    _, config = _sim()
    p = config.params
    model = compile_obstacle_scene("ditch", p, config.model, obstacle_x=p.body.length / 2 + 0.1)
    sim, _ = _sim(model)
    sim.set_root_pose([0.0, 0.0, 0.116], [1.0, 0.0, 0.0, 0.0])
    raw = sim.down_rangefinder()
    assert raw < 0 or raw > GP2Y0A41SK0F.max_range
    assert SharpGP2Y0A41SK0F(seed=0).update(0.0, raw) is None
    assert SharpGP2Y0A41SK0F.ideal(0.2) == 0.2 and SharpGP2Y0A41SK0F.ideal(0.35) is None


def test_the_forward_part_is_the_same_model_with_its_own_numbers():
    from hexleap.sensors.rangefinder import GP2Y0A710, SharpGP2Y0A41SK0F
    assert (GP2Y0A710.min_range, GP2Y0A710.max_range) == (MIN_RANGE_M, MAX_RANGE_M)
    assert SharpGP2Y0A710().period == GP2Y0A710.period
    assert SharpGP2Y0A41SK0F.ideal(0.02) == pytest.approx(0.04 ** 2 / 0.02)  # fold-back


def test_edge_finder_sees_the_edge_once_where_the_ray_left_the_floor():
    from hexleap.robot.mounts import DownRangerMount
    from hexleap.sensors.rangefinder import EdgeFinder
    mount, h, length = DownRangerMount(), 0.116, 0.47
    finder = EdgeFinder(mount, h, length)
    floor = finder.expected(0.0)
    ahead = mount.floor_ahead(mount.height(h, length), length)
    assert ahead == pytest.approx(mount.ahead + h / math.tan(mount.tilt))
    seen = [finder.update(0.021 * i, floor + 0.002 * (-1) ** i, True, 0.0) for i in range(10)]
    seen += [finder.update(0.021 * i, None, True, 0.0) for i in range(10, 14)]
    hits = [s for s in seen if s is not None]
    assert len(hits) == 1 and hits[0].t == pytest.approx(0.21)
    assert hits[0].distance == pytest.approx(ahead)
    # a lone stray no-return is not an edge, nor is no return before the floor was seen
    finder = EdgeFinder(mount, h, length)
    out = [finder.update(0.0, None, True, 0.0)]
    out += [finder.update(0.021 * i, floor, True, 0.0) for i in range(1, 8)]
    out += [finder.update(0.2, None, True, 0.0), finder.update(0.22, floor, True, 0.0)]
    assert all(s is None for s in out)


@pytest.mark.parametrize("tilt", [10.0, 24.9, 75.1, 90.0])
def test_a_down_mount_tilt_out_of_bounds_is_one_line_naming_it(tilt):
    from hexleap.config_tables import from_table
    from hexleap.errors import HexleapError
    from hexleap.robot.config import ModelConfig
    from hexleap.robot.mounts import DownRangerMount
    with pytest.raises(HexleapError) as err:
        DownRangerMount(tilt_deg=tilt)
    assert "\n" not in str(err.value) and repr(tilt) in str(err.value)
    with pytest.raises(HexleapError) as err:
        from_table(ModelConfig, {"down_ranger_tilt_deg": tilt}, "model")
    msg = str(err.value)
    assert "\n" not in msg and "[model] down_ranger_tilt_deg" in msg and f"{tilt:g}" in msg, msg


def test_the_shipped_ditch_trial_triggers_from_the_downward_sensor():
    """ditch.toml up to its leap's trigger (2.7 s simulated): the edge is seen, then the leap
    starts at a touch-down with the edge where the controller predicted it."""
    from pathlib import Path

    from hexleap.control.leap_controller import FIRST_STEP
    from hexleap.sim.leap_config import load_leap_config
    from hexleap.sim.leap_trial import LeapTrial
    path = Path(__file__).resolve().parents[2] / "experiments" / "ditch.toml"
    config, leap, base = load_leap_config(path)
    assert leap.trigger == "ditch_edge" and config.scene.ditch_width == 0.4
    trial = LeapTrial(config, leap, base)
    trial.advance(int(4.0 / trial.sim.control_dt), stop=lambda ctl: ctl.state == FIRST_STEP)
    states = trial.ctl.transitions
    seen = [tr for tr in states if "edge_seen" in tr]
    start = [tr for tr in states if tr["state"] == FIRST_STEP]
    assert len(seen) == 1 and len(start) == 1, states
    front = trial.sim.data.qpos[trial.sim.index.root_qpos] + config.params.body.length / 2
    assert start[0]["edge_predicted"] == pytest.approx(trial.obstacle_x - front, abs=0.025)
    assert abs(start[0]["edge_predicted"] - leap.d_j) <= 0.157 / 2
