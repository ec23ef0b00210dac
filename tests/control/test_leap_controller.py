"""The leap state machine on a scripted sensor stream (no physics): a kinematic robot that
moves each stride exactly as the stride map says, with the rangefinder's sparse, noisy
readings. Regulation must bring the front of the robot to d_j at the trigger from any start,
act only on readings of an obstacle it is closing in on (never on folded ones), and log every
transition in order."""

import math

import numpy as np
import pytest

from hexleap.control import leap_controller as lc
from hexleap.control.buehler_clock import GaitParams
from hexleap.planning.leap_sequence import SequenceKnots, sequence_for_gait
from hexleap.planning.stride_regulator import StrideMap
from hexleap.robot.mounts import MOUNT_SETBACK_M
from hexleap.sensors.rangefinder import NOISE_AT_1M_M, SharpGP2Y0A710

G = GaitParams(period=0.35, slow_duration=0.19, slow_angle_deg=60.0, offset_deg=-10.0)
MAP = StrideMap(0.0026, -0.0065, (0.11, 0.17))
D_J = 0.30
DT = 0.002
TOLERANCE_M = 0.02
"""Regulation target: the front at the trigger within 2 cm of d_j (sensor noise and eq. 19
averaging; the kinematic robot itself follows the stride map exactly)."""


def _controller(d_j_b=None, **kw):
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    reg = lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.137, 0.264,
                                d_j_b=d_j_b, **kw)
    return lc.LeapController(G, seq, 24.0, reg)


def _run(start, reading_of, seed=0, t_end=6.0, ctl=None):
    """Kinematic robot: speed = stride of the stance tripod's slow-swing angle per stride
    period. ``reading_of(true_front, t)`` gives the sensor's front reading or None."""
    ctl = _controller() if ctl is None else ctl
    x_front, t = 0.0, 0.0
    zeros = np.zeros(6)
    rng = np.random.default_rng(seed)
    at_trigger = None
    while t < t_end:
        front_true = start - x_front
        r = reading_of(front_true, t, rng)
        ctl.step(t, zeros, zeros, r, r is not None)
        if ctl.state == lc.FIRST_STEP and at_trigger is None:
            at_trigger = front_true
            break
        c = ctl.clock
        stance = c.a if c.a.t0 >= c.b.t0 else c.b
        x_front += MAP.stride(math.degrees(stance.phi)) / (G.period / 2) * DT
        t += DT
    return ctl, at_trigger


def _sparse_readings(front, t, rng, noise=0.01):
    """Valid readings only in part of each period (the pitch swing), ~one per 21 ms."""
    phase = (t % G.period) / G.period
    if 0.4 < phase < 0.75 and (round(t / DT) % 10 == 0):
        return front + rng.normal(0, noise)
    return None


@pytest.mark.parametrize("start", [2.40, 2.46, 2.52, 2.58])
def test_regulation_reaches_d_j_from_several_starts(start):
    ctl, front = _run(start, _sparse_readings)
    states = [tr["state"] for tr in ctl.transitions]
    assert states[:3] == [lc.RUN, lc.MEASURE, lc.REGULATE] or lc.REGULATE in states
    assert front is not None, ctl.transitions
    assert abs(front - D_J) <= TOLERANCE_M


def test_transitions_are_logged_in_order_with_times():
    ctl, _ = _run(2.5, _sparse_readings)
    states = [tr["state"] for tr in ctl.transitions if tr["state"] != lc.MEASURE or True]
    order = [lc.STATES.index(s) for s in states if s in lc.STATES]
    assert order == sorted(order)
    times = [tr["t"] for tr in ctl.transitions]
    assert times == sorted(times)
    assert {lc.RUN, lc.MEASURE, lc.REGULATE, lc.ORDINARY, lc.FIRST_STEP} <= set(states)


def test_detection_distance_holds_the_paper_rule_and_lies_in_range():
    reg = _controller().reg
    assert reg.detection_distance >= D_J + (reg.n_s + 2) * reg.d_s


def test_folded_readings_never_start_regulation():
    """The robot starts 0.7 m from an obstacle: the sensor (0.2 m set back) is inside its
    minimum range, so every reading is folded (reads d_min^2 / d, receding as it nears)."""
    setback = 0.2

    def folded(front, t, rng):
        r = SharpGP2Y0A710.ideal(max(front + setback, 0.05))
        if r is None or not _sparse_readings(front, t, rng, 0.0):
            return None
        return r - setback
    ctl, front = _run(0.7, folded, t_end=0.6)
    assert all(tr["state"] in (lc.RUN, lc.MEASURE) for tr in ctl.transitions)
    assert ctl.d_m is None


def test_eq19_estimate_predicts_the_distance_at_the_window_end():
    v, T = 0.8, 0.35
    readings = [(e, 1.5 - v * e) for e in np.arange(0.0, T, 0.021)]
    assert lc.eq19_estimate(readings, v, T) == pytest.approx(1.5 - v * T)
    assert lc.approaching(readings, v)
    receding = [(e, 1.2 + v * e) for e, _ in readings]
    assert not lc.approaching(receding, v)


def test_each_lead_tripod_runs_its_own_sequence_mirrored_for_b():
    """The two tripods' touch-down states differ on the robot (a period-2 gait), so a leap
    led by B may have its own sequence: the controller runs A's as written, B's mirrored
    (left and right legs exchange columns), and B's is A's where none is given."""
    leads = {}
    for start in np.arange(2.40, 2.66, 0.02):
        ctl, _ = _run(float(start), _sparse_readings)
        leads.setdefault(ctl.transitions[-1]["lead_tripod"], float(start))
    assert set(leads) == {"A", "B"}, leads  # both leads occur over a stride of starts
    seq_a = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                              G.offset_deg)
    seq_b = sequence_for_gait(SequenceKnots(release2=75.0), G.period, G.slow_duration,
                              G.slow_angle_deg, G.offset_deg)
    reg = _controller().reg
    for lead, start in leads.items():
        for given_b, expect in ((seq_b, seq_a if lead == "A" else seq_b.mirrored()),
                                (None, seq_a if lead == "A" else seq_a.mirrored())):
            ctl = lc.LeapController(G, seq_a, 24.0, reg, sequence_b=given_b)
            assert ctl.leap_sequence is None
            ctl, _ = _run(start, _sparse_readings, ctl=ctl)
            assert ctl.transitions[-1]["lead_tripod"] == lead
            np.testing.assert_array_equal(ctl.leap_sequence.q, expect.q)


def test_leaps_led_by_b_regulate_to_their_own_d_j():
    """With ``d_j_b`` a plan that ends on a B touch-down is re-planned to that distance (and
    kept when it still ends on B): B-led leaps start d_j_b before the obstacle, A-led ones
    d_j. The regulation's planned lead is the trigger's."""
    d_j_b = D_J - 0.04
    seen = {}
    for start in np.arange(2.40, 2.66, 0.02):
        ctl, front = _run(float(start), _sparse_readings, ctl=_controller(d_j_b=d_j_b))
        reg = [tr for tr in ctl.transitions if tr["state"] == lc.REGULATE][-1]
        lead = ctl.transitions[-1]["lead_tripod"]
        assert reg["lead_tripod"] == lead
        if lead == "A":  # (a B-led plan falls back to d_j only where d_j_b flips its lead)
            assert reg["d_j"] == D_J
        seen.setdefault((lead, reg["d_j"]), []).append(front)
    assert ("B", d_j_b) in seen and ("A", D_J) in seen, seen
    for (lead, d_j), fronts in seen.items():
        assert np.all(np.abs(np.array(fronts) - d_j) <= TOLERANCE_M), (lead, d_j, fronts)


def test_a_b_target_out_of_reach_leaves_the_plan_to_d_j():
    """A d_j_b the regulation cannot reach from where it starts (here beyond the detection
    distance) must not cost the leap: the plan to d_j stands, and says so."""
    reg = _controller().reg
    far = reg.detection_distance + 0.5
    for start in np.arange(2.40, 2.66, 0.02):
        ctl, front = _run(float(start), _sparse_readings, ctl=_controller(d_j_b=far))
        reg_tr = [tr for tr in ctl.transitions if tr["state"] == lc.REGULATE][-1]
        assert reg_tr["d_j"] == D_J and lc.ABORTED not in [t["state"] for t in ctl.transitions]
        assert abs(front - D_J) <= TOLERANCE_M


# -- shortening-only, closed-loop regulation -------------------------------------------------

N_S_SHORT = 10
"""p_inc = 0, p_dec = 0.10: eq. (15) gives n_s = 10, every plan 11 shortened strides."""


def _short_controller(replan: int | None = 3, near: bool = True,
                      **regulation) -> lc.LeapController:
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    reg = lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.0, 0.10,
                                slack_strides=3, replan_min_strides=replan,
                                near_regulation=near, **regulation)
    assert reg.n_s == N_S_SHORT
    return lc.LeapController(G, seq, 24.0, reg)


def _run_scaled(start, reading_of, ctl, scale, seed=0, t_end=6.0, on_tick=None,
                on_front=None):
    """As :func:`_run`, but the robot's real strides are ``scale`` times what the map says
    (a stride map that is a few percent off, as a fitted one is for part of its range).
    ``on_tick(ctl)`` / ``on_front(ctl, true front)``: after each controller step."""
    x_front, t = 0.0, 0.0
    zeros = np.zeros(6)
    rng = np.random.default_rng(seed)
    while t < t_end:
        front_true = start - x_front
        r = reading_of(front_true, t, rng)
        ctl.step(t, zeros, zeros, r, r is not None)
        if on_tick is not None:
            on_tick(ctl)
        if on_front is not None:
            on_front(ctl, front_true)
        if ctl.state == lc.FIRST_STEP:
            return front_true
        c = ctl.clock
        stance = c.a if c.a.t0 >= c.b.t0 else c.b
        x_front += scale * MAP.stride(math.degrees(stance.phi)) / (G.period / 2) * DT
        t += DT
    return None


STARTS_SHORT = (2.90, 2.97, 3.04, 3.11)


def _sharp_readings(front, t, rng):
    """As :func:`_sparse_readings`, with the Sharp part's noise: sigma = 5 mm (d / 1 m)^2 at
    the sensor's distance d (0.2 m behind the front), 20 mm at 2 m."""
    r = _sparse_readings(front, t, rng, 0.0)
    if r is None:
        return None
    d = front + MOUNT_SETBACK_M
    return r + rng.normal(0.0, NOISE_AT_1M_M * d * d)


def test_closed_loop_regulation_narrows_the_spread_of_d_j():
    """An 11-stride plan is measured 1.7-2.1 m out, where the IR noise (growing as d^2) is
    largest: planned once (the paper's regulation) the front at the trigger spreads by
    centimetres; re-measured every two strides and re-planned it lands within the tolerance,
    with a spread several times smaller. A trial whose far measurement is rejected too often
    aborts (no leap on a bad estimate) and says why."""
    errors = {None: {}, 3: {}}
    for seed in range(10):
        start = 2.90 + 0.023 * seed
        for replan in errors:
            ctl = _short_controller(replan)
            front = _run_scaled(start, _sharp_readings, ctl, 1.0, seed=seed)
            if front is None:
                assert ctl.state == lc.ABORTED and "too close" in ctl.transitions[-1]["reason"]
                continue
            errors[replan][seed] = front - D_J
            if replan:
                assert [tr for tr in ctl.transitions if tr.get("replan") == "applied"]
    both = sorted(set(errors[None]) & set(errors[3]))
    assert len(both) >= 8, errors
    open_loop = np.array([errors[None][k] for k in both])
    closed = np.array([errors[3][k] for k in both])
    assert np.all(np.abs(closed) <= TOLERANCE_M), closed
    assert closed.std() < 0.5 * open_loop.std(), (closed.std(), open_loop.std())
    assert np.abs(closed).max() < np.abs(open_loop).max()


def _widest_swing():
    """A list holding the widest slow swing [rad] planned or running while regulating, and the
    ``on_tick`` watcher that keeps it."""
    widest = [0.0]

    def watch(ctl):
        if ctl.state in (lc.REGULATE, lc.ORDINARY):
            for tc in (ctl.clock.a, ctl.clock.b):
                widest[0] = max(widest[0], tc.phi, *tc.next_phi)
    return widest, watch


def test_shortening_only_regulation_never_lengthens_a_stride():
    """p_inc = 0: no slow swing wider than the nominal one, from the first plan through every
    re-plan, even when the robot falls behind its plan (its strides 3 % short) and a re-plan
    would want longer strides."""
    nominal = math.radians(G.slow_angle_deg)
    for scale in (0.97, 1.0, 1.03):
        for start in STARTS_SHORT:
            widest, watch = _widest_swing()
            front = _run_scaled(start, _sparse_readings, _short_controller(3), scale,
                                on_tick=watch)
            assert front is not None
            assert widest[0] <= nominal + 1e-12, (scale, start, math.degrees(widest[0]))


def test_re_plans_allowed_to_lengthen_catch_up_on_a_floor_of_short_strides():
    """Strides 4 % shorter than the map (a slippery floor): shortening only, a plan whose
    angle is near the nominal one cannot give back what the floor takes, and the robot arrives
    late (far from the obstacle) by centimetres; re-plans allowed to lengthen by up to 10 %
    (``replan_p_inc``, the first plan still shortening only) arrive nearer. No re-plan
    lengthens past its limit, and on the map's own floor both arrive within the tolerance."""
    late = {None: [], 0.1: []}
    for i, start in enumerate(np.arange(2.90, 3.50, 0.03)):
        for p_inc in late:
            widest, watch = _widest_swing()
            ctl = _short_controller(3, replan_p_inc=p_inc)
            front = _run_scaled(float(start), _sparse_readings, ctl, 0.96, seed=i,
                                on_tick=watch)
            late[p_inc].append(front - D_J)
            limit = MAP.angle_deg(MAP.stride(G.slow_angle_deg) * (1 + (p_inc or 0.0)))
            assert math.degrees(widest[0]) <= limit + 1e-9
            plan = lc.plan_entry(ctl.transitions)
            assert plan["slow_swing_angle_deg"] <= G.slow_angle_deg + 1e-9  # plans shorten
        same = [_run_scaled(float(start), _sparse_readings, _short_controller(3, **kw), 1.0,
                            seed=i) for kw in ({}, {"replan_p_inc": 0.1})]
        assert max(abs(f - D_J) for f in same) <= TOLERANCE_M
    short, caught = np.array(late[None]), np.array(late[0.1])
    assert short.min() > 0 and short.max() > 2 * TOLERANCE_M  # behind the plan, every one
    assert np.abs(caught).max() < short.max() - TOLERANCE_M
    assert caught.mean() < short.mean() - 0.005


@pytest.mark.parametrize("start", [1.65, 1.90, 2.20])
def test_a_start_inside_the_detection_distance_regulates_over_fewer_shorter_strides(start):
    """Seen too near for the n_s = 10 strides of p_dec = 0.10 (the paper's eq. 16 fails: no
    leap), the regulation shortens fewer strides by more, never below the map's shortest
    valid stride (here 26 % short: n_s = 4) nor above the nominal one, and still arrives at
    d_j."""
    nominal = math.radians(G.slow_angle_deg)
    shortest = math.radians(MAP.angle_deg(MAP.valid_range[0]))
    swings = []

    def watch(ctl):
        if ctl.state in (lc.REGULATE, lc.ORDINARY):
            for tc in (ctl.clock.a, ctl.clock.b):
                swings.extend([tc.phi, *tc.next_phi])

    off = _short_controller(3, near=False)
    assert _run_scaled(start, _sparse_readings, off, 1.0) is None
    assert off.state == lc.ABORTED and "too close" in off.transitions[-1]["reason"]
    ctl = _short_controller(3)
    front = _run_scaled(start, _sparse_readings, ctl, 1.0, on_tick=watch)
    assert front is not None and abs(front - D_J) <= TOLERANCE_M, front
    plan = next(tr for tr in ctl.transitions if tr["state"] == lc.REGULATE)
    assert plan["near"] and plan["strides"] < off.reg.n_s
    assert min(swings) >= shortest - 1e-9 and max(swings) <= nominal + 1e-12


def test_a_start_too_near_even_for_the_shortest_strides_is_aborted_with_why():
    ctl = _short_controller(3)
    assert _run_scaled(1.30, _sparse_readings, ctl, 1.0) is None
    assert ctl.state == lc.ABORTED
    assert "n_s = 4): too close to regulate" in ctl.transitions[-1]["reason"]


def test_a_re_measurement_far_from_the_plan_is_not_acted_on():
    """Once the regulation runs, every reading is 0.3 m long (a folded or stray surface that
    still closes in at the running speed): the re-plan names and skips it; the strides stay
    as planned, so the trigger comes where the first plan put it."""
    def stray_after(t0):
        def reading(front, t, rng):
            r = _sparse_readings(front, t, rng)
            return None if r is None else (r + 0.3 if t > t0 else r)
        return reading
    ref = _short_controller(None)
    f_ref = _run_scaled(3.0, _sparse_readings, ref, 1.0)
    t_plan = next(tr["t"] for tr in ref.transitions if tr["state"] == lc.REGULATE)
    ctl = _short_controller(3)
    front = _run_scaled(3.0, stray_after(t_plan + 0.01), ctl, 1.0)
    rejected = [tr for tr in ctl.transitions if tr.get("replan") == "rejected"]
    assert rejected and all(abs(tr["correction"]) > lc.REPLAN_MAX_CORRECTION_M
                            for tr in rejected)
    assert not [tr for tr in ctl.transitions if tr.get("replan") == "applied"]
    assert front == pytest.approx(f_ref, abs=1e-9)


# -- the ditch found by its edge (no physics) --------------------------------------------------

def _edge_run(edge_x, seed=0, t_end=4.0, d_j=0.216):
    """A kinematic robot at the nominal speed, level at the running height, its downward
    sensor's raw ray the floor's distance until the ray's floor point passes the edge at
    ``edge_x`` (then MuJoCo's -1), through the GP2Y0A41SK0F and the edge finder."""
    from hexleap.robot.mounts import DownRangerMount
    from hexleap.sensors.rangefinder import EdgeFinder, SharpGP2Y0A41SK0F
    mount, h, length = DownRangerMount(), 0.116, 0.47
    stride = MAP.stride(G.slow_angle_deg)
    speed = stride / (G.period / 2)
    trig = lc.EdgeTrigger(d_j, speed, stride)
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    ctl = lc.LeapController(G, seq, 24.0, edge_trigger=trig)
    part, finder = SharpGP2Y0A41SK0F(seed=seed), EdgeFinder(mount, h, length)
    floor, ahead = finder.expected(0.0), mount.floor_ahead(h, length)
    zeros = np.zeros(6)
    t, front, fired = 0.0, 0.0, []
    while t < t_end:
        raw = floor if front + ahead < edge_x else -1.0
        edge = finder.update(t, part.update(t, raw), part.fresh, 0.0)
        ctl.step(t, zeros, zeros, None, False, 0.0, edge)
        if ctl.state == lc.FIRST_STEP and not fired:
            fired.append((t, edge_x - front))
        front += speed * DT
        t += DT
    return ctl, fired, trig


@pytest.mark.parametrize("edge_x", [1.5, 1.55, 1.6, 1.65, 1.7])
def test_the_edge_trigger_fires_once_at_the_touchdown_nearest_d_j(edge_x):
    ctl, fired, trig = _edge_run(edge_x)
    starts = [tr for tr in ctl.transitions if tr["state"] == lc.FIRST_STEP]
    seen = [tr for tr in ctl.transitions if "edge_seen" in tr]
    assert len(starts) == 1 and len(seen) == 1, ctl.transitions
    assert seen[0]["t"] < starts[0]["t"]
    _, true_distance = fired[0]
    # the sighting is at most one update's travel beyond the edge, and carried forward
    # exactly at this robot's speed: the prediction is the truth within ~2.5 cm
    assert starts[0]["edge_predicted"] == pytest.approx(true_distance, abs=0.025)
    # the touch-down nearest d_j: within half a stride of it (and the edge still ahead)
    assert 0.0 < true_distance <= trig.d_j + trig.stride / 2 + 0.025
    assert true_distance >= trig.d_j - trig.stride / 2 - 0.025
    assert starts[0]["lead_tripod"] in ("A", "B")


def test_the_edge_trigger_never_fires_on_a_runway_without_an_edge():
    ctl, fired, _ = _edge_run(edge_x=100.0, t_end=2.0)
    assert not fired and all(tr["state"] == lc.RUN for tr in ctl.transitions)
    assert ctl.edge_sighting is None


def test_a_bad_edge_trigger_is_one_line_naming_the_value():
    with pytest.raises(lc.HexleapError) as err:
        lc.EdgeTrigger(0.2, -1.0, 0.15)
    assert "\n" not in str(err.value) and "speed = -1.0" in str(err.value)
# -- the stride map learned while running -------------------------------------------------------

FLOOR_SCALE = 0.95
"""A slippery floor: the robot's strides are 5 % (7.5 mm) shorter than the map it was given
(the MuJoCo robot on friction 0.7: 0.093 m at 60 deg, 7 mm short of the shipped map)."""


def _learning_controller(learn: bool, prior_strides: float = 4.0) -> lc.LeapController:
    seq = sequence_for_gait(SequenceKnots(), G.period, G.slow_duration, G.slow_angle_deg,
                            G.offset_deg)
    reg = lc.RegulationSettings(D_J, MAP, G.slow_angle_deg, G.period / 2, 0.0, 0.10,
                                slack_strides=3, replan_min_strides=3,
                                learn_stride_map=learn, stride_map_prior_strides=prior_strides)
    return lc.LeapController(G, seq, 24.0, reg)


def _right_angle(ctl, front_true: float) -> float:
    """At a re-plan's touch-down: the slow-swing angle of the re-planned strides that would
    bring the front to d_j on the true floor (the others as the controller set them)."""
    angles = ctl._angles
    k = len(angles) - ctl._strides_left  # the stride that starts now
    n = ctl.transitions[-1]["strides"]  # the re-planned ones: the last n before the ordinary
    free = set(range(len(angles) - 1 - n, len(angles) - 1))
    fixed = sum(FLOOR_SCALE * MAP.stride(a) for i, a in enumerate(angles[k:], k)
                if i not in free)
    stride = (front_true - D_J - fixed) / n / FLOOR_SCALE
    return (stride - MAP.offset_m) / MAP.slope_m_per_deg


def test_a_learned_stride_map_replans_toward_the_floors_own_angle():
    """On a floor where every stride is 5 % shorter than the given map says, a shortening-only
    regulation planned with that map falls behind, its re-plans want strides wider than the
    nominal (60 deg, the cap) and it arrives 4-10 cm late, or aborts. Learning the map from
    the drops in range between touch-downs (the same readings, the same noise), the last
    re-planned angle lies nearer the angle that would end at d_j on the true floor (0.8-4.4
    deg below it, 1.0 in the median; without: 4.4-8.4 deg) and 6 of the 10 leaps start
    within the tolerance of d_j (none without). The learned map is still a little long (the
    prior's weight): those arrive about 1 cm late, and two more, whose right angle is wider
    than the nominal, 2-3 cm late. A first plan more than 5 cm off (its map learned from 2-4
    far, noisy strides) has every re-plan rejected (REPLAN_MAX_CORRECTION_M), with or
    without learning: two seeds here. Without learning the map is the given one,
    throughout."""
    rows = []
    for seed in range(10):
        start = 2.90 + 0.023 * seed
        row = {}
        for learn in (False, True):
            ctl = _learning_controller(learn)
            last = {}

            def watch(c, front_true, last=last):
                tr = c.transitions[-1]
                if tr.get("replan") == "applied" and tr is not last.get("tr"):
                    last.update(tr=tr, right=_right_angle(c, front_true))
            front = _run_scaled(start, _sharp_readings, ctl, FLOOR_SCALE, seed=seed,
                                on_front=watch)
            if learn:
                assert ctl.learner.strides >= 6
                assert all("stride_map" in tr for tr in ctl.transitions
                           if tr["state"] == lc.REGULATE)
            else:
                assert ctl.learner is None and ctl.stride_map is ctl.reg.stride_map
                assert not any("stride_map" in tr for tr in ctl.transitions)
            off = None if not last else abs(last["tr"]["slow_swing_angle_deg"] - last["right"])
            row[learn] = (None if front is None else front - D_J, off)
        rows.append(row)
    within = {learn: sum(r[learn][0] is not None and abs(r[learn][0]) <= TOLERANCE_M
                         for r in rows) for learn in (False, True)}
    assert within[False] == 0 and within[True] >= 6, (within, rows)
    both = [r for r in rows if r[False][1] is not None and r[True][1] is not None]
    assert len(both) >= 6, rows
    for r in both:
        assert r[True][1] < r[False][1], r
    assert np.mean([r[True][1] for r in both]) < 0.5 * np.mean([r[False][1] for r in both])


def test_a_learned_stride_scale_brings_the_re_plans_to_d_j_on_a_floor_of_short_strides():
    """Strides 5 % short of the map, re-plans allowed to lengthen by the map's 13 %: planned
    on the given map every re-plan asks a little too little and the robot arrives late by
    about the share of the distance left after the last re-plan; with the floor's stride
    factor learned from the re-plans' own re-measurements (``learn_stride_scale``) it arrives
    nearer (about a third as late: the prior's weight keeps the factor a little nearer 1 than
    the floor's), the factor logged with each re-plan below 1. Without the setting nothing is
    learned or logged."""
    errors = {False: [], True: []}
    for i, start in enumerate(np.arange(2.90, 3.50, 0.03)):
        for learn in errors:
            ctl = _short_controller(3, replan_p_inc=0.13, learn_stride_scale=learn)
            front = _run_scaled(float(start), _sparse_readings, ctl, FLOOR_SCALE, seed=i)
            errors[learn].append(front - D_J)
            replans = [tr for tr in ctl.transitions if tr.get("replan") == "applied"]
            assert replans
            if learn:
                assert all(tr["stride_scale"] < 1.0 for tr in replans)
                assert ctl.scale_learner.strides >= 4
            else:
                assert ctl.scale_learner is None
                assert not any("stride_scale" in tr for tr in ctl.transitions)
    plain, learned = np.array(errors[False]), np.array(errors[True])
    assert plain.mean() > TOLERANCE_M / 2  # late, on average
    assert np.abs(learned).mean() < 0.4 * np.abs(plain).mean(), (learned, plain)
    assert np.abs(learned).max() < np.abs(plain).max() - TOLERANCE_M / 2


def test_the_stride_scale_learns_from_re_plans_only_and_from_one_learner():
    with pytest.raises(lc.HexleapError, match="needs replan_min_strides"):
        _short_controller(None, learn_stride_scale=True)
    with pytest.raises(lc.HexleapError, match="set one"):
        _short_controller(3, learn_stride_scale=True, learn_stride_map=True)
