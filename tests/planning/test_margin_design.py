"""The leap designed on the sagittal model: its search vector, its margins, its predictions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.planning.margin_design import (DESIGN_VECTOR, DesignSettings, approach_loss,
                                            knots_of, vector_of)
from hexleap.robot.scene_settings import HURDLE_DEPTH_M, HURDLE_HEIGHT_M

REPO = Path(__file__).resolve().parents[2]
HURDLE = REPO / "experiments" / "hurdle.toml"


def test_every_vector_in_the_bounds_is_a_sequence_with_ordered_times():
    """The search never proposes knots that are no sequence: times are lengths where a knot
    follows another."""
    rng = np.random.default_rng(0)
    lo = np.array([b[1] for b in DESIGN_VECTOR])
    hi = np.array([b[2] for b in DESIGN_VECTOR])
    s = DesignSettings()
    for _ in range(200):
        knots, shift = knots_of(lo + (hi - lo) * rng.random(len(lo)), s.t_resume)
        knots.check()  # raises on times out of order
        assert lo[-1] <= shift <= hi[-1]


def test_a_vector_and_its_knots_are_one_thing():
    rng = np.random.default_rng(1)
    lo = np.array([b[1] for b in DESIGN_VECTOR])
    hi = np.array([b[2] for b in DESIGN_VECTOR])
    x = lo + (hi - lo) * rng.random(len(lo))
    x[[n for n, b in enumerate(DESIGN_VECTOR) if b[0] == "land_backward"][0]] = 2.0
    knots, shift = knots_of(x, 0.705)
    assert np.allclose(vector_of(knots, shift), x)


def test_the_design_obstacle_allows_for_the_robots_yaw_and_roll():
    """A robot yawed by psi reaches half-width sin(psi) further fore and aft, rolled by phi
    half-width sin(phi) lower: the design's ghost hurdle grows by just that."""
    s = DesignSettings(yaw_allowance_deg=6.0, roll_allowance_deg=3.0)
    ob = s.obstacle(3.0, 0.185)
    dx, dz = 0.185 * math.sin(math.radians(6.0)), 0.185 * math.sin(math.radians(3.0))
    assert ob.ghost and ob.x == pytest.approx(3.0 - dx)
    assert ob.depth == pytest.approx(HURDLE_DEPTH_M + 2 * dx)
    assert ob.height == pytest.approx(HURDLE_HEIGHT_M + dz)
    none = DesignSettings(yaw_allowance_deg=0.0, roll_allowance_deg=0.0).obstacle(3.0, 0.185)
    assert (none.x, none.depth, none.height) == (3.0, HURDLE_DEPTH_M, HURDLE_HEIGHT_M)
    # a configured hurdle ([scene]) grows the same way from its own size
    low = s.obstacle(3.0, 0.185, height=0.085, depth=0.03)
    assert (low.height, low.depth) == pytest.approx((0.085 + dz, 0.03 + 2 * dx))


def test_design_settings_need_one_seed_per_start():
    with pytest.raises(HexleapError, match="one seed per start"):
        DesignSettings(approach_starts=(2.9, 3.0), approach_seeds=(1.0,))


@pytest.fixture(scope="module")
def approach_prediction():
    """The shipped A sequence predicted from one real robot approach led by A."""
    from hexleap.model.sagittal import build_model
    from hexleap.planning.margin_design import DesignApproach, predict_leap
    from hexleap.robot.scenes import compile_obstacle_scene
    from hexleap.sim.approaches import robot_approach
    from hexleap.sim.leap_config import leap_sequence, load_leap_config

    config, leap, base = load_leap_config(HURDLE)
    app, trial = robot_approach(config, leap, base, 3.03, 3007)
    model = build_model(config.params, config.model)
    scene = compile_obstacle_scene("hurdle", config.params, config.model, 1.0)
    da = DesignApproach(app.sagittal_state(model, scene), app.t_trigger, app.lead,
                        np.asarray(app.clock_angles), app.obstacle_x)
    seq = leap_sequence(config, leap, base, app.lead)
    s = DesignSettings()
    pred, run = predict_leap(model, da, seq, config.gait, s)
    return app, trial, pred, run, s, (model, da, seq, config.gait)


def test_an_approach_stops_at_the_tick_that_triggers_its_leap(approach_prediction):
    from hexleap.control.leap_controller import FIRST_STEP
    app, trial, *_ = approach_prediction
    assert trial.sim.data.time == pytest.approx(app.t_trigger)
    assert trial.ctl.state != FIRST_STEP  # its controller has not started the leap yet
    trial.advance(1)
    assert trial.ctl.state == FIRST_STEP
    assert 0.2 < app.d_j < 0.5 and app.lead in ("A", "B")


def test_the_prediction_is_a_two_step_leap_that_rises_and_lands(approach_prediction):
    _, _, pred, run, s, _ = approach_prediction
    assert not pred.failed, pred.failed
    first, second = pred.takeoff
    assert 0.03 < first["t"] < second["t"] < 0.5
    assert second["vz"] > 0.5 and pred.rise > 0.02  # the second step throws the body up
    assert pred.upright and pred.passed
    assert math.isfinite(approach_loss(pred, s)) and approach_loss(pred, s) >= 0.0


def test_a_mirrored_approach_runs_the_mirrored_sequence_to_the_same_leap(
        approach_prediction):
    """The robot is mirror-symmetric: the approach mirrored (left and right legs swapped, the
    roll negated, tripod B leading) runs the sequence mirrored, as the controller does, to
    the same planar leap. So one sequence serves both lead tripods and can be designed on
    both leads' approaches ([design] one_sequence)."""
    from dataclasses import replace

    from hexleap.planning.margin_design import predict_leap
    from hexleap.robot.constants import LEGS

    _, _, pred, _, s, (model, da, seq, gait) = approach_prediction
    assert da.lead == "A"
    legs = list(model.legs)
    swap = [legs.index(n.replace("left", "R").replace("right", "left").replace("R", "right"))
            for n in legs]
    st = da.state
    mirror = replace(st, hip=st.hip[swap], rim=st.rim[swap], hip_rate=st.hip_rate[swap],
                     rim_rate=st.rim_rate[swap], roll=-st.roll, roll_rate=-st.roll_rate)
    clock = [LEGS.index(n.replace("left", "R").replace("right", "left").replace("R", "right"))
             for n in LEGS]
    mirrored = replace(da, state=mirror, lead="B", clock_angles=da.clock_angles[clock])
    twin, _ = predict_leap(model, mirrored, seq, gait, s)
    assert not twin.failed
    assert twin.clearance == pytest.approx(pred.clearance, abs=1e-6)
    for a, b in zip(twin.takeoff, pred.takeoff):
        assert a == pytest.approx(b, abs=1e-6)
    # and not by accident: the approach run unmirrored as if B led is another leap
    other, _ = predict_leap(model, replace(da, lead="B"), seq, gait, s)
    assert other.failed or other.takeoff[0]["vx"] != pytest.approx(pred.takeoff[0]["vx"],
                                                                   abs=1e-3)


def test_the_pitch_rate_allowance_restarts_the_second_flight_more_head_up(
        approach_prediction):
    """The allowance restarts the second flight at its lift-off: with no change it is the
    run's own flight (the same clearance), and a more head-up pitch rate (paper sign: - =
    head up) lowers the tail over the hurdle, the more the larger it is."""
    from dataclasses import replace

    from hexleap.planning.margin_design import (PITCHED_AFTER_TOUCHDOWN_S, _pitched_clearance,
                                                leap_control_for, predict_leap, step_flights)

    _, _, pred, run, s, (model, da, seq, gait) = approach_prediction
    ghost = s.obstacle(da.obstacle_x, model.params.body.width / 2)
    second = step_flights(run, da.t_trigger, seq.knots.get("t_touchdown2"))[1]
    control = leap_control_for(model, da, seq, gait)
    same = _pitched_clearance(model, da, control, ghost, second,
                              replace(s, pitch_rate_allowance_deg_s=0.0))
    assert same == pytest.approx(pred.clearance, abs=1e-6)
    lower = [predict_leap(model, da, seq, gait, replace(s, pitch_rate_allowance_deg_s=w))[0]
             .clearance for w in (0.0, 10.0, 20.0)]
    assert lower[0] == pytest.approx(pred.clearance, abs=1e-12)
    assert lower[0] > lower[1] > lower[2]
    # about the tail's drop: a shell half-length times the pitch the flight adds
    drop = lower[0] - lower[2]
    window = second.touchdown - second.liftoff + PITCHED_AFTER_TOUCHDOWN_S
    assert 0.002 < drop < model.params.body.length / 2 * math.radians(20.0) * window


def test_one_sequence_is_one_file_and_each_lead_its_own_two(tmp_path):
    from hexleap.sim.design_experiment import check_design_outputs

    one = check_design_outputs(tmp_path / "d.toml", one_file=True)
    assert sorted(one) == ["AB", "config", "prediction"] and one["AB"].name == "d.json"
    two = check_design_outputs(tmp_path / "d.toml")
    assert (two["A"].name, two["B"].name) == ("d_a.json", "d_b.json") and "AB" not in two
    # both ways to one sequence write one file; the default, one per lead
    assert DesignSettings(one_sequence=True).one_file and DesignSettings(a_for_both=True).one_file
    assert not DesignSettings().one_file


def test_write_config_needs_a_gait_config_and_a_toml_file_before_any_work(tmp_path, capsys):
    assert main(["plan", "leap", "--write-config", str(tmp_path / "x.toml")]) == 2
    assert "--gait-config" in capsys.readouterr().err
    assert main(["plan", "leap", "--gait-config", str(HURDLE), "--write-config",
                 str(tmp_path / "x.json")]) == 2
    assert ".toml" in capsys.readouterr().err
    assert main(["plan", "leap", "--gait-config", str(HURDLE), "--write-config",
                 str(tmp_path / "none" / "x.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not list(tmp_path.rglob("*.json"))



def test_the_second_step_is_the_longest_flight_after_the_second_touchdown():
    """A stance's bounce (a tripod landing one side first leaves the floor for a few ms, or
    for longer) is never taken for a step's flight."""
    from types import SimpleNamespace

    from hexleap.planning.margin_design import step_flights

    def flight(lift, down):
        return SimpleNamespace(liftoff=lift, touchdown=down, takeoff={"t": lift - 0.00025})
    first, bounce, leap = flight(0.09, 0.15), flight(0.16, 0.175), flight(0.23, 0.45)
    short, landing = flight(0.47, 0.478), flight(0.50, 0.52)
    run = SimpleNamespace(flights=[first, bounce, leap, short, landing],
                          trajectory=SimpleNamespace(t=np.array([0.0, 0.8])))
    assert step_flights(run, 0.0, 0.2) == [first, leap]
    assert step_flights(run, 0.0) == [first, bounce, leap, landing]  # no knots: >= 12 ms


def test_a_grippier_floor_thrusts_the_second_step_harder(approach_prediction):
    """The model's effective frictions scale with the floor's: from the same approach a
    grippier floor gives a faster second take-off (the robot's, over the map's floors 0.7,
    1.0, 1.3: median vx 1.91, 2.10, 2.24 m/s), and the approach's own floor is the model's."""
    from dataclasses import replace

    from hexleap.planning.margin_design import predict_leap

    _, _, pred, _, s, (model, da, seq, gait) = approach_prediction
    vx = []
    for mu in (0.7, 1.0, 1.3):
        p, _ = predict_leap(model, replace(da, floor_friction=mu), seq, gait, s)
        vx.append(p.takeoff[1]["vx"])
    assert vx[0] < vx[1] < vx[2]
    assert vx[1] == pytest.approx(pred.takeoff[1]["vx"], abs=1e-12)


def test_approaches_run_on_each_floor_in_turn(monkeypatch):
    """[design] approach_frictions: approach i on floor i mod n, in the order asked."""
    from dataclasses import replace

    from hexleap.sim import design_experiment as de
    from hexleap.sim.leap_config import load_leap_config
    from hexleap.sim.leap_prediction import Approach

    config, leap, base = load_leap_config(HURDLE)
    seen = []

    def fake(cfg, lp, b, starts, seeds, run_on_s=None):
        seen.append((cfg.params.ground.friction, list(starts), list(seeds)))
        return [Approach(d, k, 1.0, "A", (), (), (), 4.0, 0.35) for d, k in zip(starts, seeds)]
    monkeypatch.setattr(de, "robot_approaches", fake)
    s = DesignSettings(approach_starts=(3.0, 3.1, 3.2, 3.3, 3.4), approach_seeds=(1, 2, 3, 4, 5),
                       approach_frictions=(0.7, 1.3))
    out = de._approaches(config, leap, base, s)
    assert seen == [(0.7, [3.0, 3.2, 3.4], [1, 3, 5]), (1.3, [3.1, 3.3], [2, 4])]
    assert [(a.start_distance, a.floor_friction) for a in out] == [
        (3.0, 0.7), (3.1, 1.3), (3.2, 0.7), (3.3, 1.3), (3.4, 0.7)]
    seen.clear()
    de._approaches(config, leap, base, replace(s, approach_frictions=()))
    assert seen == [(config.params.ground.friction, [3.0, 3.1, 3.2, 3.3, 3.4], [1, 2, 3, 4, 5])]


def test_the_design_summary_names_a_lead_that_runs_the_other_leads_sequence():
    """[design] a_for_both: tripod B has no approaches of its own in the design; its line
    says so instead of a range over nothing."""
    from hexleap.cli.plan import design_summary
    from hexleap.planning.leap_sequence import SequenceKnots
    from hexleap.planning.margin_design import LeadDesign, LeapPrediction

    preds = [LeapPrediction(clearance=c, rise=0.09) for c in (0.004, 0.012)]
    d = LeadDesign("A", SequenceKnots(), 0.0, 1.5, 3.0, 100, preds, ["A", "A"])
    a, b = design_summary({"A": d, "B": d})
    assert "4.0 to 12.0 mm" in a and "2 approaches" in a
    assert b.startswith("tripod B: runs the sequence of tripod(s) A mirrored")


def test_a_design_from_the_first_release_needs_the_a_led_sequence():
    with pytest.raises(HexleapError, match="from_first_release .* a_for_both"):
        DesignSettings(from_first_release=True)
    assert DesignSettings(from_first_release=True, a_for_both=True).one_file


def test_a_leap_restarted_from_its_own_state_after_the_first_release_is_the_same_leap(
        approach_prediction):
    """[design] from_first_release starts the model at a state after the trigger under the
    same control (tabulated from the trigger): started at the model's own state there, the
    leap is the one run from the trigger."""
    from dataclasses import replace

    from hexleap.model.sagittal import Stop, simulate
    from hexleap.planning.margin_design import leap_control_for, predict_leap

    _, _, pred, _, s, (model, da, seq, gait) = approach_prediction
    dt = 1.0 / model.params.electronics.control_rate
    t_cut = da.t_trigger + (math.ceil(seq.knots["t_release1"] / dt - 1e-9) + 1) * dt
    control = leap_control_for(model, da, seq, gait)
    at_cut = simulate(model, da.state, da.t_trigger, control, Stop(t_cut)).final
    later = replace(da, state=at_cut, t_state=t_cut)
    assert later.t_start == t_cut and da.t_start == da.t_trigger
    again, _ = predict_leap(model, later, seq, gait, s)
    assert not again.failed, again.failed
    assert again.clearance == pytest.approx(pred.clearance, abs=2e-4)
    for a, b in zip(again.takeoff, pred.takeoff):
        for key in ("t", "vx", "vz", "z"):
            assert a[key] == pytest.approx(b[key], abs=2e-3), key
    # and not by accident: the state after the release started at the trigger's time is
    # another leap
    early, _ = predict_leap(model, replace(later, t_state=None), seq, gait, s)
    assert early.failed or early.takeoff[1]["vx"] != pytest.approx(pred.takeoff[1]["vx"],
                                                                   abs=2e-2)


def test_an_approach_run_on_into_its_leap_keeps_the_state_of_the_tick_after_the_release(
        approach_prediction):
    """robot_approaches(run_on_s=...): the robot runs its leap's first step on from the
    trigger, and the approach is its state one tick after the release knot's first tick."""
    from hexleap.control.leap_controller import SYNC_FLIGHT
    from hexleap.sim.approaches import _run_on

    app, trial, *_ = approach_prediction
    snap = trial.snapshot()
    dt = trial.sim.control_dt
    t0 = trial.sim.data.time
    later = _run_on(app, trial, 0.085)
    try:
        assert later.t_state == pytest.approx(t0 + (math.ceil(0.085 / dt - 1e-9) + 1) * dt)
        assert trial.ctl.state == SYNC_FLIGHT  # released: the lead tripod recirculates
        # the lead tripod's hips have turned on through the first stance: a new state
        assert later.qpos != app.qpos and later.t_trigger == app.t_trigger
        assert later.lead == app.lead and later.obstacle_x == app.obstacle_x
    finally:
        trial.restore(snap)


def test_the_search_keeps_pinned_knots_at_their_values(approach_prediction):
    """[design] from_first_release and keep_landing hold knots (and the obstacle shift) at
    the gait config's: the designed sequence has exactly those."""
    from dataclasses import replace

    from hexleap.planning.leap_sequence import SequenceKnots
    from hexleap.planning.margin_design import (FIRST_STEP_KNOTS, LANDING_KNOTS, design_lead,
                                                pinned_knots)

    _, _, _, _, s, (model, da, seq, gait) = approach_prediction
    start = SequenceKnots(**seq.knots)
    pinned = {n: getattr(start, n) for n in FIRST_STEP_KNOTS + LANDING_KNOTS} | {"shift": 0.0}
    rng = np.random.default_rng(2)
    lo = np.array([b[1] for b in DESIGN_VECTOR])
    hi = np.array([b[2] for b in DESIGN_VECTOR])
    knots, shift = pinned_knots(lo + (hi - lo) * rng.random(len(lo)), s.t_resume, pinned)
    assert shift == 0.0
    assert all(getattr(knots, n) == v for n, v in pinned.items() if n != "shift")
    done = design_lead(model, [da], gait, replace(s, generations=1, popsize=2), start,
                       pinned=pinned)
    assert done.shift == 0.0
    assert all(getattr(done.knots, n) == v for n, v in pinned.items() if n != "shift")
    assert done.loss <= done.start_loss + 1e-12


def test_the_search_width_narrows_the_bounds_about_the_start():
    """[design] search_width: a trust region about the start, never outside the bounds."""
    from hexleap.planning.margin_design import search_bounds

    lo = np.array([b[1] for b in DESIGN_VECTOR])
    hi = np.array([b[2] for b in DESIGN_VECTOR])
    x0 = lo + 0.1 * (hi - lo)  # near each lower bound: the narrowed box is clipped there
    assert search_bounds(x0, {}) == [(a, b) for a, b in zip(lo, hi)]
    narrow = np.array(search_bounds(x0, {}, 0.2))
    assert np.allclose(narrow[:, 0], lo) and np.allclose(narrow[:, 1], x0 + 0.2 * (hi - lo))
    mid = np.array(search_bounds((lo + hi) / 2, {}, 0.2))
    assert np.allclose(mid[:, 1] - mid[:, 0], 0.4 * (hi - lo))
    pinned = np.array(search_bounds(x0, {DESIGN_VECTOR[0][0]: 1.0}, 0.2))
    assert pinned[0] == pytest.approx([x0[0], x0[0]], abs=1e-8)
    assert np.allclose(pinned[1:], narrow[1:])


def test_the_design_note_counts_the_approaches_it_searched_on():
    """a_for_both designs on the A-led approaches alone; the sequence's note says how many."""
    from types import SimpleNamespace

    from hexleap.sim.design_experiment import approaches_used

    runs = [SimpleNamespace(lead=x) for x in "ABBAAB"]
    assert approaches_used(runs, ["A"]) == "the 3 A-led of 6 robot approaches"
    assert approaches_used(runs, ["A", "B"]) == "6 robot approaches"
    assert approaches_used(runs, ["AB"]) == "6 robot approaches"
