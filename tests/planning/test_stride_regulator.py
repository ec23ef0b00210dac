"""Stride-length regulation, paper Sec. IV, eqs. (15)-(20), and ``hexleap plan stride``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.planning.stride_regulator import (
    PAPER_STRIDE_MAP,
    StrideMap,
    StridePlan,
    adjusted_stride,
    detection_threshold,
    discrepancy,
    distance_estimate,
    plan_stride,
    regulation_window,
    strides_needed,
)

# The paper's robot, Sec. IV: d_s = 0.125 m, p_i = 0.36, p_d = 0.12 (reported-numbers.toml).
D_S, P_I, P_D = 0.125, 0.36, 0.12

# A map that accepts any stride, so the properties below are not limited by eq. (20)'s fit.
WIDE_MAP = StrideMap(slope_m_per_deg=0.001, offset_m=0.0, valid_range=(1e-6, 100.0))

fractions = st.floats(0.02, 0.95)


@st.composite
def regulation_cases(draw):
    """(d_s, p_i, p_d, d_m, d_j) with d_m at least n_s strides beyond d_j (regulable)."""
    d_s = draw(st.floats(0.02, 0.5))
    p_i, p_d = draw(fractions), draw(fractions)
    d_j = draw(st.floats(0.0, 2.0))
    n_s = strides_needed(p_i, p_d)
    extra = draw(st.floats(0.0, 6.0))  # strides beyond the minimum: inside/outside eq. (16)
    return d_s, p_i, p_d, d_j + d_s * (n_s + extra), d_j


# --------------------------------------------------------------------------- properties


@given(regulation_cases())
@settings(max_examples=400)
def test_regulated_strides_cover_ns_ds_plus_dd_and_reach_d_j(case):
    d_s, p_i, p_d, d_m, d_j = case
    plan = plan_stride(d_m, d_j, d_s, p_i, p_d, stride_map=WIDE_MAP)

    assert 0.0 <= plan.d_d < d_s
    assert len(plan.strides) == (plan.n_s if plan.increase else plan.n_s + 1)
    assert all(s == plan.adjusted_stride for s in plan.strides)
    # Eq. (18): both branches move d_s n_s + d_d.
    assert math.isclose(sum(plan.strides), d_s * plan.n_s + plan.d_d, rel_tol=1e-9)
    # Each stride within what the robot can do.
    for s in plan.strides:
        assert d_s * (1 - p_d) * (1 - 1e-9) <= s <= d_s * (1 + p_i) * (1 + 1e-9)
    # Arrival at D: what the regulated strides leave over is a whole number of ordinary
    # strides, run before regulation (none if d_m is inside the eq. (16) window).
    assert plan.lead_strides >= 0
    left = d_m - d_j - sum(plan.strides)
    assert math.isclose(left, plan.lead_strides * d_s, rel_tol=1e-9, abs_tol=1e-9)
    lo, hi = regulation_window(d_j, d_s, plan.n_s)
    if lo * (1 + 1e-9) < d_m < hi * (1 - 1e-9):
        assert plan.lead_strides == 0


@given(fractions, fractions)
def test_strides_needed_is_the_least_sufficient_count(p_i, p_d):
    n_s = strides_needed(p_i, p_d)
    assert n_s >= 1
    assert n_s * (p_i + p_d) >= 1 - 1e-9  # enough ...
    assert (n_s - 1) * (p_i + p_d) < 1  # ... and no more than needed


@given(st.floats(0.0, 1.0, exclude_max=True))
def test_paper_robot_always_lengthens(frac):
    # p_i n_s = 1.08 > 1: lengthening covers every discrepancy (Sec. IV).
    d_j = 0.3
    plan = plan_stride(d_j + D_S * (3 + frac), d_j, D_S, P_I, P_D)
    assert plan.increase
    assert len(plan.strides) == 3
    assert 0.11 <= plan.adjusted_stride <= 0.17 + 1e-12


# --------------------------------------------------------------------------- paper numbers


def test_paper_worked_example():
    n_s = strides_needed(P_I, P_D)
    assert n_s == 3  # ceil(2.08)
    assert math.isclose(P_I * n_s, 1.08)
    d_j = 0.3
    plan = plan_stride(d_j + D_S * (3 + 0.66), d_j, D_S, P_I, P_D)
    assert isinstance(plan, StridePlan)
    assert plan.n_s == 3
    assert math.isclose(plan.d_d / D_S, 0.66)
    assert math.isclose(plan.adjusted_stride, 1.22 * D_S)
    assert plan.increase is True
    assert plan.strides == pytest.approx([1.22 * D_S] * 3)
    assert plan.lead_strides == 0
    assert math.isclose(plan.slow_swing_angle_deg, (0.1525 - 0.04565) / 0.00176)


def test_strides_needed_exact_quotient_and_round_off():
    assert strides_needed(0.25, 0.25) == 2
    assert strides_needed(0.1, 0.2) == 4  # 3.33 -> 4
    assert strides_needed(0.7, 0.1) == 2  # 1.25 -> 2
    assert strides_needed(0.3, 0.2) == 2  # 0.5 in float is exact: 2
    assert strides_needed(0.1, 0.1) == 5  # 0.1 + 0.1 is not exact: still 5, not 6


def test_window_and_detection_threshold():
    assert regulation_window(0.3, D_S, 3) == pytest.approx((0.3 + 3 * D_S, 0.3 + 4 * D_S))
    assert detection_threshold(0.3, D_S, 3) == pytest.approx(0.3 + 5 * D_S)  # "d_j + 5 d_s"


def test_discrepancy_rem_and_whole_strides():
    assert math.isclose(discrepancy(0.3 + 3.5 * D_S, 0.3, D_S), 0.5 * D_S)
    # Round-off either side of a whole number of strides is no discrepancy.
    assert math.isclose(math.fmod(0.3, 0.1), 0.1)  # rem(0.3, 0.1) = 0.0999...
    assert discrepancy(0.3, 0.0, 0.1) == 0.0
    assert discrepancy(0.3 + 0.1 * 3, 0.3, 0.1) == 0.0  # rem gives 8e-17
    assert discrepancy(0.5, 0.5, D_S) == 0.0


def test_decrease_branch():
    # p_i = 0.2, p_d = 0.3: n_s = 2, p_i n_s = 0.4 < d_d/d_s = 0.8 -> shorten over 3 strides.
    stride, count, increase = adjusted_stride(0.8 * D_S, D_S, 2, 0.2, 0.3)
    assert (count, increase) == (3, False)
    assert math.isclose(stride, D_S - 0.2 * D_S / 3)
    assert math.isclose(count * stride, 2 * D_S + 0.8 * D_S)


def test_adjusted_stride_too_few_strides_raises():
    # n_s = 1 with p_i + p_d = 0.2 (eq. 15 wants 5): shortening would need 0.75 d_s < 0.9 d_s.
    with pytest.raises(HexleapError, match=r"below d_s \(1 - p_dec\).*eq. 15 needs 5"):
        adjusted_stride(0.5 * D_S, D_S, 1, 0.1, 0.1)


def test_plan_too_close_to_regulate():
    with pytest.raises(HexleapError, match=r"d_m - d_j = 0\.2.* too close"):
        plan_stride(0.5, 0.3, D_S, P_I, P_D)


def test_plan_beyond_window_runs_lead_strides():
    plan = plan_stride(0.3 + D_S * (5 + 0.25), 0.3, D_S, P_I, P_D)
    assert plan.lead_strides == 2
    assert math.isclose(plan.adjusted_stride, D_S * (1 + 0.25 / 3))


@settings(max_examples=200, deadline=None)
@given(d_s=st.floats(0.05, 0.3), p_d=st.floats(0.05, 0.5), whole=st.integers(0, 5),
       frac=st.floats(0.0, 0.999))
def test_p_inc_zero_never_lengthens_and_still_reaches_d_j(d_s, p_d, whole, frac):
    """p_i = 0 (a robot whose stride may only be shortened): eq. (15) gives n_s = ceil(1/p_d),
    every plan sheds the discrepancy over n_s + 1 shortened strides (or runs whole ones), each
    within p_d, and the strides still end at d_j."""
    n_s = strides_needed(0.0, p_d)
    assert n_s == math.ceil(1.0 / p_d - 1e-9)
    d_j = 0.3
    d_m = d_j + d_s * (n_s + whole + frac)
    plan = plan_stride(d_m, d_j, d_s, 0.0, p_d, WIDE_MAP)
    assert all(s <= d_s * (1 + 1e-9) for s in plan.strides)
    assert all(s >= d_s * (1 - p_d) * (1 - 1e-9) for s in plan.strides)
    assert math.isclose(plan.lead_strides * d_s + sum(plan.strides), d_m - d_j,
                        rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=200, deadline=None)
@given(d_s=st.floats(0.05, 0.3), p_i=st.sampled_from([0.0, 0.1, 0.36]),
       p_d=st.floats(0.05, 0.5), whole=st.integers(0, 6), frac=st.floats(0.0, 0.999))
@example(d_s=0.28125, p_i=0.0, p_d=0.5, whole=1, frac=1e-9)  # whole up to round-off (found)
def test_spread_regulates_the_lead_strides_too_and_changes_each_stride_least(
        d_s, p_i, p_d, whole, frac):
    """``spread``: the same distance in the same number of strides (so the same tripod ends
    the plan), none of them ordinary lead strides, each changed by no more than the plain
    plan's regulated strides are."""
    n_s = strides_needed(p_i, p_d)
    d_j = 0.3
    d_m = d_j + d_s * (n_s + whole + frac)
    plain = plan_stride(d_m, d_j, d_s, p_i, p_d, WIDE_MAP)
    spread = plan_stride(d_m, d_j, d_s, p_i, p_d, WIDE_MAP, spread=True)
    assert spread.lead_strides == 0
    assert len(spread.strides) == plain.lead_strides + len(plain.strides)
    assert math.isclose(sum(spread.strides), d_m - d_j, rel_tol=1e-9)
    assert abs(spread.adjusted_stride - d_s) <= abs(plain.adjusted_stride - d_s) + 1e-12
    if plain.lead_strides == 0:
        assert spread == plain


def test_plan_rejects_stride_outside_paper_map():
    # d_s = 0.16 lengthened by 0.66 d_s / 3 = 0.195 m > 0.17 m, the validity of eq. (20).
    with pytest.raises(HexleapError, match=r"outside the stride map's valid range \[0.11, 0.17\]"):
        plan_stride(0.3 + 0.16 * 3.66, 0.3, 0.16, P_I, P_D)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: strides_needed(-0.01, 0.1), "p_inc"),
        (lambda: strides_needed(0.1, 0.0), "p_dec"),
        (lambda: strides_needed(0.3, 1.0), "p_dec"),
        (lambda: strides_needed(float("nan"), 0.1), "p_inc"),
        (lambda: strides_needed("x", 0.1), "p_inc"),
        (lambda: discrepancy(-1.0, 0.3, D_S), "d_m"),
        (lambda: discrepancy(1.0, -0.3, D_S), "d_j"),
        (lambda: discrepancy(1.0, 0.3, 0.0), "d_s"),
        (lambda: discrepancy(0.2, 0.3, D_S), "d_m"),
        (lambda: adjusted_stride(D_S, D_S, 3, P_I), "d_d"),
        (lambda: adjusted_stride(-0.01, D_S, 3, P_I), "d_d"),
        (lambda: adjusted_stride(0.05, D_S, 0, P_I), "n_s"),
        (lambda: adjusted_stride(0.05, D_S, 2.5, P_I), "n_s"),
        (lambda: adjusted_stride(0.05, D_S, 3, 1.5), "p_inc"),
        (lambda: plan_stride(float("inf"), 0.3, D_S, P_I, P_D), "d_m"),
        (lambda: plan_stride(1.0, 0.3, D_S, P_I, -0.1), "p_dec"),
        (lambda: regulation_window(0.3, D_S, True), "n_s"),
    ],
)
def test_bad_arguments_raise_one_line_error_naming_the_value(call, name):
    with pytest.raises(HexleapError) as info:
        call()
    message = str(info.value)
    assert name in message
    assert "\n" not in message


# --------------------------------------------------------------------------- eq. (20)


def test_paper_stride_map_constants():
    assert PAPER_STRIDE_MAP.slope_m_per_deg == 0.00176  # 0.176 cm/deg
    assert PAPER_STRIDE_MAP.offset_m == 0.04565  # 4.565 cm
    assert PAPER_STRIDE_MAP.valid_range == (0.11, 0.17)
    # d_s = 0.125 m <-> phi_s = (12.5 - 4.565) / 0.176 deg
    assert math.isclose(PAPER_STRIDE_MAP.angle_deg(0.125), (12.5 - 4.565) / 0.176)
    assert math.isclose(PAPER_STRIDE_MAP.stride(50.0), (0.176 * 50 + 4.565) / 100)
    # Nominal limits pass despite round-off (0.125 * 1.36 is not exactly 0.17 in float).
    PAPER_STRIDE_MAP.angle_deg(D_S * (1 + P_I))
    PAPER_STRIDE_MAP.angle_deg(D_S * (1 - P_D))


@given(st.floats(0.11, 0.17))
def test_stride_map_round_trip(stride):
    angle = PAPER_STRIDE_MAP.angle_deg(stride)
    assert math.isclose(PAPER_STRIDE_MAP.stride(angle), stride, rel_tol=1e-12)


@pytest.mark.parametrize("stride", [0.10, 0.18, -0.1])
def test_stride_map_rejects_strides_outside_range(stride):
    with pytest.raises(HexleapError, match=rf"stride {stride!r} m .*\[0.11, 0.17\] m"):
        PAPER_STRIDE_MAP.angle_deg(stride)


@pytest.mark.parametrize("angle", [0.0, 80.0])
def test_stride_map_rejects_angles_outside_range(angle):
    with pytest.raises(HexleapError, match=rf"angle {angle!r} deg .*\[0.11, 0.17\] m"):
        PAPER_STRIDE_MAP.stride(angle)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(slope_m_per_deg=0.0, offset_m=0.0), "slope_m_per_deg"),
        (dict(slope_m_per_deg=0.001, offset_m=float("nan")), "offset_m"),
        (dict(slope_m_per_deg=0.001, offset_m=0.0, valid_range=(0.2, 0.1)), "valid_range"),
        (dict(slope_m_per_deg=0.001, offset_m=0.0, valid_range=(0.1,)), "valid_range"),
    ],
)
def test_stride_map_validates(kwargs, name):
    with pytest.raises(HexleapError, match=name):
        StrideMap(**kwargs)


# --------------------------------------------------------------------------- eq. (19)


def _approach(d_at_vertical, speed, f_s, f_c, n):
    """Range readings of a robot closing on a wall at constant speed, d_1 at tripod-vertical."""
    t = np.arange(n) / f_c
    return d_at_vertical - speed * t


@given(
    st.floats(0.5, 3.0),  # distance at the tripod-vertical instant
    st.floats(0.0, 1.5),  # forward speed
    st.floats(1.0, 5.0),  # stride frequency
    st.integers(1, 60),  # readings during the slow-swing phase
)
def test_distance_estimate_recovers_distance_at_next_vertical(d0, speed, f_s, n):
    f_c = 500.0  # the robot's control rate
    readings = _approach(d0, speed, f_s, f_c, n)
    expected = d0 - speed / f_s  # one stride period later, where regulation begins
    if expected <= 0:
        return
    estimate = distance_estimate(readings, speed, f_s, f_c)
    assert math.isclose(estimate, expected, rel_tol=1e-9, abs_tol=1e-12)


def test_distance_estimate_averages_out_noise():
    rng = np.random.default_rng(7)
    d0, speed, f_s, f_c, n = 1.1, 0.6, 2.5, 500.0, 100
    noisy = _approach(d0, speed, f_s, f_c, n) + rng.normal(0.0, 0.01, n)
    estimate = distance_estimate(noisy, speed, f_s, f_c)
    assert abs(estimate - (d0 - speed / f_s)) < 4 * 0.01 / math.sqrt(n)


@pytest.mark.parametrize(
    "readings, name",
    [
        ([], "empty"),
        ([[1.0, 1.0]], "1-D"),
        ([1.0, float("nan")], "finite"),
        ([1.0, -0.5], "positive"),
        (["a"], "numbers"),
        (np.full(300, 1.0), "longer than one stride"),  # 299/500 s > 1/2.5 s
    ],
)
def test_distance_estimate_rejects_bad_readings(readings, name):
    with pytest.raises(HexleapError, match=name):
        distance_estimate(readings, 0.5, 2.5, 500.0)


@pytest.mark.parametrize(
    "args, name",
    [
        ((-0.5, 2.5, 500.0), "forward_speed"),
        ((0.5, 0.0, 500.0), "stride_freq"),
        ((0.5, 2.5, float("nan")), "control_freq"),
        ((50.0, 2.5, 500.0), "not positive"),  # would hit the wall within the stride
    ],
)
def test_distance_estimate_rejects_bad_rates(args, name):
    with pytest.raises(HexleapError, match=name):
        distance_estimate([1.0, 1.0], *args)


# --------------------------------------------------------------------------- CLI

_PAPER_ARGS = ["--d-j", "0.3", "--d-s", "0.125", "--p-inc", "0.36", "--p-dec", "0.12"]


def test_cli_json(capsys):
    d_m = str(0.3 + 0.125 * 3.66)
    assert main(["plan", "stride", "--d-m", d_m, *_PAPER_ARGS, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"n_s", "d_d", "adjusted_stride", "strides", "increase",
            "slow_swing_angle_deg"} <= set(out)
    assert out["n_s"] == 3
    assert out["increase"] is True
    assert out["adjusted_stride"] == pytest.approx(0.1525)
    assert out["strides"] == pytest.approx([0.1525] * 3)
    assert out["d_d"] == pytest.approx(0.66 * 0.125)
    assert out["slow_swing_angle_deg"] == pytest.approx((0.1525 - 0.04565) / 0.00176)


def test_cli_human_readable(capsys):
    assert main(["plan", "stride", "--d-m", str(0.3 + 0.125 * 3.66), *_PAPER_ARGS]) == 0
    out = capsys.readouterr().out
    for field in ("n_s", "d_d", "adjusted_stride", "strides", "increase",
                  "slow_swing_angle_deg"):
        assert field in out
    assert "0.1525" in out and "True" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["--d-m", "0.8", "--d-j", "0.3", "--d-s", "0.125", "--p-inc", "1.5", "--p-dec", "0.12"],
        ["--d-m", "0.4", *_PAPER_ARGS],  # too close to regulate
        ["--d-m", "nan", *_PAPER_ARGS],
    ],
)
def test_cli_bad_value_is_one_line_error(capsys, argv):
    assert main(["plan", "stride", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexleap: error:")
    assert "Traceback" not in captured.err


def test_cli_unparseable_value_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["plan", "stride", "--d-m", "far", *_PAPER_ARGS])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_cli_can_plan_with_the_robots_measured_stride_map(capsys):
    """Same strides, different slow-swing angle: the map only converts stride to angle."""
    from hexleap.sim.stride_map import measured_stride_map

    argv = ["plan", "stride", "--d-m", "0.55", "--d-j", "0.1", "--d-s", "0.125",
            "--p-inc", "0.36", "--p-dec", "0.12", "--json"]
    assert main(argv) == 0
    paper = json.loads(capsys.readouterr().out)
    assert main(argv + ["--stride-map", "robot"]) == 0
    robot = json.loads(capsys.readouterr().out)
    assert robot["strides"] == paper["strides"]
    assert robot["slow_swing_angle_deg"] == pytest.approx(
        measured_stride_map().angle_deg(robot["adjusted_stride"]))
    assert robot["slow_swing_angle_deg"] != pytest.approx(paper["slow_swing_angle_deg"])
