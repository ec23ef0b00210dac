"""The instrumented trial: each instrument on its own clock, the marker fit exact without
noise on a running robot, seeded and repeatable, and a divergence is a failed row."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hexleap.errors import HexleapError
from hexleap.lab.instrumented import Instruments, run_instrumented
from hexleap.lab.trial import TrialOutcome
from hexleap.sensors.markers import MarkerSpec
from hexleap.sim.config import ExperimentConfig

RUN_S = 0.3


@pytest.fixture(scope="module")
def running(scene):
    return run_instrumented(ExperimentConfig(), seed=1, duration=RUN_S, model=scene)


def test_every_instrument_keeps_its_own_clock(running):
    a = running.arrays
    for prefix, rate in (("sim", 500), ("imu", 500), ("markers", 250), ("plate", 1000),
                         ("range", 500)):
        t = a[f"{prefix}_time_s"]
        assert len(t) == pytest.approx(RUN_S * rate, abs=1), prefix
        np.testing.assert_allclose(np.diff(t), 1 / rate, atol=1e-9)
        for key, v in a.items():
            if key.startswith(prefix + "_"):
                assert v.shape[0] == len(t), key
    assert isinstance(running, TrialOutcome) and not running.failed


def test_zero_noise_markers_give_the_true_body_pose_of_a_running_robot(scene):
    out = run_instrumented(ExperimentConfig(), seed=1, duration=RUN_S, model=scene,
                           instruments=Instruments(markers=MarkerSpec(noise=0.0), plate=None,
                                                   imu=None, rangefinder=False))
    a = out.arrays
    i = np.searchsorted(a["sim_time_s"], a["markers_time_s"])
    np.testing.assert_array_equal(a["sim_time_s"][i], a["markers_time_s"])
    true_rot = np.array([_mat(q) for q in a["sim_body_quat"][i]])
    np.testing.assert_allclose(a["markers_rotation"], true_rot, atol=1e-9)
    np.testing.assert_allclose(a["markers_pitch"], a["sim_pitch"][i], atol=1e-9)
    # the hip paths are the body's frame origin +- l_h along its x axis
    mid = 0.5 * (a["markers_hip_front"] + a["markers_hip_rear"])
    np.testing.assert_allclose(mid, a["sim_body_pos"][i], atol=1e-9)
    # the rebuilt (body-fixed, nominal) COM differs from the true one by the legs' motion only
    assert np.abs(a["markers_com"] - a["sim_com"][i]).max() < 0.006
    assert set(out.row) >= {"markers_speed", "duration", "failed", "reason", "seed", "measured"}


def _mat(q):
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


def test_same_seed_same_outcome_other_seed_other_noise(running, scene):
    again = run_instrumented(ExperimentConfig(), seed=1, duration=RUN_S, model=scene)
    assert again.row == running.row
    for key, v in running.arrays.items():
        np.testing.assert_array_equal(again.arrays[key], v, err_msg=key)
    other = run_instrumented(ExperimentConfig(), seed=2, duration=0.05, model=scene)
    assert not np.array_equal(other.arrays["markers_pos"],
                              running.arrays["markers_pos"][:len(other.arrays["markers_pos"])])


class _BadAfter:
    """Sends NaN volts after a few steps (MuJoCo flags a bad control) and reports a phase."""

    def __init__(self, steps):
        self.steps, self.phase = steps, "run"

    def __call__(self, sim):
        self.steps -= 1
        if self.steps < 0:
            self.phase = "broken"
            return np.full(6, np.nan)
        return np.zeros(6)


def test_a_divergence_is_a_failed_row_with_what_was_recorded(scene):
    out = run_instrumented(ExperimentConfig(), duration=0.2, controller=_BadAfter(40),
                           model=scene)
    assert out.failed and "BADCTRL" in out.row["reason"]
    a = out.arrays
    assert len(a["sim_time_s"]) == 40 and len(a["sim_phase"]) == 40
    assert set(a["sim_phase"]) == {"run"}
    assert np.isfinite(a["sim_com"]).all()


def test_bad_duration_is_one_clear_error():
    with pytest.raises(HexleapError, match="duration"):
        run_instrumented(ExperimentConfig(), duration=-1.0)


def test_recorded_velocities_are_the_derivatives_of_the_recorded_com_and_pitch(running):
    """sim_vx, sim_vz: the whole robot's COM velocity; sim_pitch_rate: d(pitch)/dt. A 2 ms
    central difference of the recorded path agrees to 3 mm/s and 0.025 rad/s RMS; it cannot
    agree exactly: the integrator moves the pose with the step's *new* velocity, and velocities
    jump at touch-downs (max 2 cm/s and 0.15 rad/s, at impacts)."""
    a = running.arrays
    t = a["sim_time_s"]
    inner = slice(1, -1)
    for series, truth in ((a["sim_com"][:, 0], a["sim_vx"]), (a["sim_com"][:, 2], a["sim_vz"])):
        err = np.gradient(series, t)[inner] - truth[inner]
        assert np.sqrt(np.mean(err ** 2)) < 0.003 and np.abs(err).max() < 0.02
    err = np.gradient(a["sim_pitch"], t)[inner] - a["sim_pitch_rate"][inner]
    assert np.sqrt(np.mean(err ** 2)) < 0.025 and np.abs(err).max() < 0.15


def test_pitch_rate_is_the_yaw_pitch_roll_pitch_derivative_whatever_the_yaw_and_roll():
    from scipy.spatial.transform import Rotation

    from hexleap.lab.instrumented import pitch_rate
    from hexleap.sim.simulation import pitch

    t = np.linspace(0, 1, 201)
    h = 1e-6
    def euler(tt):  # yaw 40 deg and swinging, pitch and roll oscillating
        return np.c_[0.7 + 0.5 * np.sin(3 * tt), 0.3 * np.sin(5 * tt), 0.4 * np.cos(4 * tt)]
    rot = Rotation.from_euler("ZYX", euler(t))
    omega = (Rotation.from_euler("ZYX", euler(t + h)) * rot.inv()).as_rotvec() / h  # world
    quat = rot.as_quat()[:, [3, 0, 1, 2]]
    # scipy's ZYX pitch is about +y; ours is the same angle (head down positive)
    np.testing.assert_allclose(pitch(quat), euler(t)[:, 1], atol=1e-12)
    np.testing.assert_allclose(pitch_rate(quat, omega), 1.5 * np.cos(5 * t), atol=1e-4)


def test_instruments_do_not_change_the_physics(scene):
    """The plate's chunked substeps and the instruments' reads leave the trajectory
    bit-identical to RobotSim.run's (so --record replays exactly the printed run)."""
    from hexleap.sim.simulation import RobotSim

    cfg = ExperimentConfig().with_changes(run={"initial_noise": 0.02, "seed": 4})
    plain = RobotSim(cfg, scene).run(0.2)
    out = run_instrumented(cfg, duration=0.2, instruments=Instruments(full_state=True),
                           model=scene)
    np.testing.assert_array_equal(out.arrays["sim_qpos"][:, :7], plain.root_qpos)


def test_instruments_from_a_toml_table():
    from hexleap.lab.instrumented import instruments_from_table
    from hexleap.sensors.force_plate import PlateSpec

    inst = instruments_from_table({"markers": {"noise": 0.002, "dropout": 0.05},
                                   "plate": {"center": [1.0, 0.0]}, "imu": False})
    assert inst.markers == MarkerSpec(noise=0.002, dropout=0.05)
    assert inst.plate == PlateSpec(center=(1.0, 0.0)) and inst.imu is None
    assert instruments_from_table({}) == Instruments()


@pytest.mark.parametrize("table, message", [
    ({"camera": {}}, "unknown key \\[instruments\\] 'camera'"),
    ({"markers": {"sigma": 1}}, "unknown key \\[instruments.markers\\] 'sigma'"),
    ({"markers": {"noise": "big"}}, "noise = 'big' must be a number"),
    ({"plate": {"center": ["a", 0]}}, "center\\[0\\] = .a. must be a number"),
    ({"imu": True}, "must be a table or false"),
    ({"rangefinder": 1}, "must be true or false")])
def test_bad_instrument_table_is_one_clear_error(table, message):
    from hexleap.lab.instrumented import instruments_from_table

    with pytest.raises(HexleapError, match=message):
        instruments_from_table(table)


def test_the_row_is_the_simulations_own_measurement_of_the_same_run(scene):
    """One recorder: the instrumented trial's result is what measure() gives for RobotSim.run's
    trajectory of the same config (bit-identical physics), and its fields are the row's."""
    from hexleap.sim.simulation import RobotSim, measure

    cfg = ExperimentConfig().with_changes(run={"initial_noise": 0.02, "seed": 3,
                                               "measure_after": 0.2})
    sim = RobotSim(cfg, scene)
    traj = sim.run(0.6)
    plain = measure(traj, len(traj.time), cfg, sim)
    out = run_instrumented(cfg, duration=0.6, model=scene)
    assert plain.measured and out.result == plain
    for key in ("forward_speed", "stride_length", "pitch_range_deg", "mean_height",
                "flight_fraction", "min_upright", "max_penetration"):
        assert out.row[key] == getattr(plain, key), key
    # the lab's own speed, from 5 mm-noise markers, agrees with the true COM's to 5 cm/s
    assert abs(out.row["markers_speed"] - out.row["forward_speed"]) < 0.05


def test_a_run_too_short_to_measure_says_so_in_its_row(running):
    assert running.row["measured"] is False and "not measured" in running.row["note"]
    assert "forward_speed" not in running.row and np.isnan(running.row["markers_speed"])


class _LeapLike:
    """A controller with a phase and its own row (as the leap controller will have)."""

    def __init__(self):
        self.phase, self.steps = "approach", 0

    def __call__(self, sim):
        self.steps += 1
        if self.steps > 10:
            self.phase = "leap"
        return np.zeros(6)

    def row(self):
        return {"cleared": True, "takeoff": {"vx": np.float64(1.25)}, "d_j": None}


def test_a_controller_row_and_phase_join_the_trial(scene):
    out = run_instrumented(ExperimentConfig(), duration=0.04, controller=_LeapLike(),
                           model=scene)
    assert out.row["cleared"] is True and out.row["takeoff_vx"] == 1.25
    assert "d_j" not in out.row
    assert list(out.arrays["sim_phase"][:10]) == ["approach"] * 10
    assert set(out.arrays["sim_phase"][10:]) == {"leap"}


def test_a_running_robots_plate_impulse_is_its_change_of_momentum_at_any_rate(scene):
    """Each plate sample is the mean force of its period's physics steps, so over a running
    robot's stances (feet striking, the shell bouncing) sum (F_z - m g) T = m dv_z holds at
    500 Hz as at the physics rate, as it does for a real plate with its anti-alias filter; a
    plate reading one physics state per sample misses most of each impact's spike."""
    from hexleap.params import default_params
    from hexleap.sensors.force_plate import PlateSpec

    m = default_params().body.mass
    g = -scene.opt.gravity[2]
    for rate in (500.0, 4000.0):
        out = run_instrumented(ExperimentConfig(), seed=2, duration=0.6, model=scene,
                               instruments=Instruments(plate=PlateSpec(size=(40.0, 10.0),
                                                                       rate=rate),
                                                       markers=None, imu=None))
        a = out.arrays
        t, fz, dt = a["plate_time_s"], a["plate_force"][:, 2], 1.0 / rate
        ts, vz = a["sim_time_s"], a["sim_vz"]
        ia, ib = np.searchsorted(ts, 0.1), len(ts) - 1
        w = (t >= ts[ia] - 1e-9) & (t < ts[ib] - 1e-9)
        assert w.sum() == pytest.approx((ts[ib] - ts[ia]) * rate, abs=0.5)
        assert fz[w].max() > 2 * m * g  # impacts, not a quiet stand
        impulse = np.sum(fz[w] - m * g) * dt
        # against a weight impulse of 30 N s over the window
        assert impulse == pytest.approx(m * (vz[ib] - vz[ia]), abs=1e-3), rate
