"""Stride-length regulation for the running-to-leaping transition (paper Sec. IV, eqs. 15-20).

The robot runs toward an obstacle and must reach point D, at distance ``d_j`` from the obstacle,
at the instant one tripod poses vertically down; from there the leap sequence starts. A *stride*
runs from one tripod-vertical instant to the next, and its nominal length is ``d_s``. The stride
can be lengthened by at most ``100 p_i`` % or shortened by at most ``100 p_d`` % per stride, so
the distance left over after whole strides (the discrepancy ``d_d``) is spread over a few
strides rather than taken in one, to make the transition gentle:

* eq. (15) :func:`strides_needed` -- n_s = ceil(1 / (p_i + p_d)) strides suffice;
* eq. (16) :func:`regulation_window` -- where regulation is meant to begin;
* eq. (17) :func:`discrepancy` -- d_d = rem(d_m - d_j, d_s);
* eq. (18) :func:`adjusted_stride` -- lengthen over n_s or shorten over n_s + 1 strides;
* eq. (19) :func:`distance_estimate` -- d_m from range readings during one stride;
* eq. (20) :class:`StrideMap` -- stride length vs slow-swing angle of the Buehler clock;
* :func:`plan_stride` puts them together into a :class:`StridePlan`.

All lengths are in metres, angles in degrees, frequencies in Hz. Every bad argument raises
:class:`~hexleap.errors.HexleapError` with a one-line message naming the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError

__all__ = [
    "PAPER_STRIDE_MAP",
    "StrideMap",
    "StridePlan",
    "adjusted_stride",
    "detection_threshold",
    "discrepancy",
    "distance_estimate",
    "plan_stride",
    "regulation_window",
    "strides_needed",
]

MAX_LEAD_STRIDES = 1000
"""Most ordinary strides a plan may run before regulation. Regulation starts from a range
reading (the paper's IR sensor sees 1-5.5 m, a few dozen strides); 1000 strides is 125 m at the
paper's 0.125 m stride, so a larger count is a unit error, not a plan."""

_REL_TOL = 1e-9
"""Relative tolerance for float round-off: 1/(0.25+0.25) must be 2 strides, 0.125*1.36 must
still be inside a 0.17 m limit, and rem(0.3, 0.1) = 0.0999... must count as a whole stride."""


# --------------------------------------------------------------------------- argument checks


def _number(name: str, value: object) -> float:
    """``value`` as a finite float, or a HexleapError naming ``name``."""
    return float(check_number(name, value))


def _positive(name: str, value: object, unit: str = "m") -> float:
    return float(check_number(name, value, lo=0.0, lo_open=True, unit=unit))


def _non_negative(name: str, value: object, unit: str = "m") -> float:
    return float(check_number(name, value, lo=0.0, unit=unit))


def _fraction(name: str, value: object, allow_zero: bool = False) -> float:
    """A per-stride change fraction p_i or p_d: strictly between 0 and 1 (p_i may be 0: a
    robot whose stride is never lengthened, only shortened over n_s + 1 strides)."""
    return float(check_number(name, value, lo=0.0, hi=1.0, lo_open=not allow_zero,
                              hi_open=True))


def _stride_count(name: str, value: object) -> int:
    return int(check_number(name, value, lo=1, integer=True))


# --------------------------------------------------------------------------- eqs. (15)-(18)


def strides_needed(p_inc: float, p_dec: float) -> int:
    """Eq. (15): least number of strides n_s = ceil(1 / (p_i + p_d)) that can even out any d_d.

    With n_s strides the robot can gain up to ``p_i n_s d_s`` (lengthening) or, using one more
    stride, shed up to ``p_d (n_s + 1) d_s`` (shortening); n_s (p_i + p_d) >= 1 makes the two
    cover every discrepancy 0 <= d_d < d_s. A quotient that is an integer up to round-off (e.g.
    1/(0.25+0.25)) is taken as that integer, so round-off never costs an extra stride.

    >>> strides_needed(0.36, 0.12)  # the paper's robot: 1/0.48 = 2.08 -> 3
    3
    """
    p_i = _fraction("p_inc", p_inc, allow_zero=True)
    p_d = _fraction("p_dec", p_dec)
    x = 1.0 / (p_i + p_d)
    nearest = round(x)
    if math.isclose(x, nearest, rel_tol=_REL_TOL):
        return int(nearest)
    return math.ceil(x)


def regulation_window(d_j: float, d_s: float, n_s: int) -> tuple[float, float]:
    """Eq. (16): the open interval (d_j + d_s n_s, d_j + d_s (n_s + 1)) for d_m.

    Starting regulation with d_m in this window means the n_s (or n_s + 1) regulated strides
    end exactly at D, with no ordinary strides before them.
    """
    d_j = _non_negative("d_j", d_j)
    d_s = _positive("d_s", d_s)
    n_s = _stride_count("n_s", n_s)
    return d_j + d_s * n_s, d_j + d_s * (n_s + 1)


def detection_threshold(d_j: float, d_s: float, n_s: int) -> float:
    """Sec. IV: range reading d_j + d_s (n_s + 2) below which d_m determination starts.

    One stride is spent measuring (eq. 19), so detection one stride before the top of the
    eq. (16) window leaves room to start regulation inside it. For the paper's robot (n_s = 3)
    this is the "d_j + 5 d_s" of the experiments.
    """
    lo, _ = regulation_window(d_j, d_s, n_s)
    return lo + 2.0 * _positive("d_s", d_s)


def discrepancy(d_m: float, d_j: float, d_s: float) -> float:
    """Eq. (17): distance discrepancy d_d = rem(d_m - d_j, d_s), with 0 <= d_d < d_s.

    d_m is the distance to the obstacle when regulation begins, d_j the distance at which the
    leap process starts (point D). A remainder that equals 0 or d_s up to round-off (rem(0.3,
    0.1) gives 0.0999...) is a whole number of strides, so it is returned as exactly 0.
    """
    d_m = _positive("d_m", d_m)
    d_j = _non_negative("d_j", d_j)
    d_s = _positive("d_s", d_s)
    if d_m < d_j:
        raise HexleapError(
            f"d_m = {d_m!r} m is closer to the obstacle than the leap point d_j = {d_j!r} m")
    d_d = math.fmod(d_m - d_j, d_s)  # rem(): sign of the dividend, here >= 0
    if d_d <= d_s * _REL_TOL or d_d >= d_s * (1.0 - _REL_TOL):
        return 0.0
    return d_d


def adjusted_stride(
    d_d: float, d_s: float, n_s: int, p_inc: float, p_dec: float | None = None
) -> tuple[float, int, bool]:
    """Eq. (18): the regulated stride length, how many strides use it, and whether it is longer.

    If d_d / d_s <= p_i n_s the stride is lengthened to d_s + d_d / n_s for n_s strides;
    otherwise it is shortened to d_s - (d_s - d_d) / (n_s + 1) for n_s + 1 strides. Either way
    the regulated strides cover n_s d_s + d_d (for the shorter stride:
    (n_s + 1)(d_s - (d_s - d_d)/(n_s + 1)) = n_s d_s + d_d).

    The lengthened stride never exceeds d_s (1 + p_i): that is the ``if`` condition. The
    shortened one stays above d_s (1 - p_d) only if n_s >= :func:`strides_needed`; pass
    ``p_dec`` to have that checked (an error names the stride and the limit).

    Returns ``(stride, number_of_strides, increase)``.
    """
    d_s = _positive("d_s", d_s)
    d_d = _non_negative("d_d", d_d)
    if d_d >= d_s:
        raise HexleapError(f"d_d = {d_d!r} m must be shorter than the stride d_s = {d_s!r} m")
    n_s = _stride_count("n_s", n_s)
    p_i = _fraction("p_inc", p_inc, allow_zero=True)
    p_d = None if p_dec is None else _fraction("p_dec", p_dec)

    if d_d / d_s <= p_i * n_s:
        stride, count, increase = d_s + d_d / n_s, n_s, True
    else:
        stride, count, increase = d_s - (d_s - d_d) / (n_s + 1), n_s + 1, False

    longest = d_s * (1.0 + p_i)
    if stride > longest * (1.0 + _REL_TOL):  # unreachable by the condition; kept as a guard
        raise HexleapError(
            f"adjusted stride {stride!r} m exceeds d_s (1 + p_inc) = {longest!r} m")
    if p_d is not None:
        shortest = d_s * (1.0 - p_d)
        if stride < shortest * (1.0 - _REL_TOL):
            raise HexleapError(
                f"adjusted stride {stride!r} m is below d_s (1 - p_dec) = {shortest!r} m: "
                f"n_s = {n_s} strides are too few for p_inc + p_dec = {p_i + p_d!r} "
                f"(eq. 15 needs {strides_needed(p_i, p_d)})")
    return stride, count, increase


# --------------------------------------------------------------------------- eq. (19)


def distance_estimate(
    readings: Sequence[float] | np.ndarray,
    forward_speed: float,
    stride_freq: float,
    control_freq: float,
) -> float:
    """Eq. (19): d_m = mean(d_i - Xdot_c (1/f_s - (i - 1)/f_c)), i = 1..n.

    ``readings`` are range readings d_1..d_n [m] taken one per control cycle (``control_freq``
    f_c) during one stride, d_1 at the instant a tripod poses vertically down. The scanned text
    prints the factor as "X_c", a position; it must be the forward speed Xdot_c [m/s] for the
    term to be a length: reading i is taken (i - 1)/f_c after the tripod-vertical instant, so
    the robot still travels Xdot_c (1/f_s - (i - 1)/f_c) before the next tripod-vertical instant,
    one stride period 1/f_s later. Each term is thus the distance at that next instant, where
    regulation begins, and averaging them reduces sensor noise.

    Readings must be 1-D, non-empty, finite and positive, and span at most one stride
    ((n - 1)/f_c <= 1/f_s); the estimate must be positive.
    """
    try:
        d = np.asarray(readings, dtype=float)
    except (TypeError, ValueError):
        raise HexleapError(f"readings must be numbers, got {readings!r}") from None
    if d.ndim != 1:
        raise HexleapError(f"readings must be a 1-D array, got shape {d.shape}")
    if d.size == 0:
        raise HexleapError("readings must not be empty")
    if not np.all(np.isfinite(d)):
        raise HexleapError(f"readings must be finite, got {d[~np.isfinite(d)][0]!r}")
    if np.any(d <= 0.0):
        raise HexleapError(f"readings must be positive distances, got {d[d <= 0.0][0]!r} m")
    v = _non_negative("forward_speed", forward_speed, "m/s")
    f_s = _positive("stride_freq", stride_freq, "Hz")
    f_c = _positive("control_freq", control_freq, "Hz")

    elapsed = np.arange(d.size) / f_c  # (i - 1)/f_c
    period = 1.0 / f_s
    if elapsed[-1] > period * (1.0 + _REL_TOL):
        # A later reading would be extrapolated backwards past the instant it should predict.
        raise HexleapError(
            f"{d.size} readings at {f_c!r} Hz span {elapsed[-1]!r} s, longer than one stride "
            f"(1/stride_freq = {period!r} s)")
    d_m = float(np.mean(d - v * (period - elapsed)))
    if d_m <= 0.0:
        raise HexleapError(
            f"estimated distance {d_m!r} m is not positive: the robot reaches the obstacle "
            f"within this stride at {v!r} m/s")
    return d_m


# --------------------------------------------------------------------------- eq. (20)


@dataclass(frozen=True)
class StrideMap:
    """Eq. (20): affine map stride = slope * phi_s + offset from the slow-swing angle phi_s.

    The slow-swing angle of the Buehler clock sets how far one stride pushes the body, so the
    regulator changes it (not the period) to change the stride. The map is an empirical fit and
    only holds for strides in ``valid_range`` [m]; both directions raise outside it.
    """

    slope_m_per_deg: float
    offset_m: float
    valid_range: tuple[float, float] = (0.11, 0.17)

    def __post_init__(self) -> None:
        slope = _positive("slope_m_per_deg", self.slope_m_per_deg, "m/deg")
        offset = _number("offset_m", self.offset_m)
        try:
            lo_raw, hi_raw = self.valid_range
        except (TypeError, ValueError):
            raise HexleapError(
                f"valid_range must be a (shortest, longest) pair, got {self.valid_range!r}"
            ) from None
        lo = _positive("valid_range[0]", lo_raw)
        hi = _positive("valid_range[1]", hi_raw)
        if lo >= hi:
            raise HexleapError(f"valid_range must be increasing, got ({lo!r}, {hi!r}) m")
        # Normalise (e.g. ints, lists) so that equality and repr are predictable.
        object.__setattr__(self, "slope_m_per_deg", slope)
        object.__setattr__(self, "offset_m", offset)
        object.__setattr__(self, "valid_range", (lo, hi))

    @property
    def angle_range_deg(self) -> tuple[float, float]:
        """Slow-swing angles [deg] whose strides lie in ``valid_range``."""
        lo, hi = self.valid_range
        slope, offset = self.slope_m_per_deg, self.offset_m
        return (lo - offset) / slope, (hi - offset) / slope

    def _check(self, stride: float, what: str) -> None:
        lo, hi = self.valid_range
        # The tolerance lets nominal limits such as 0.125 * 1.36 = 0.17 pass despite round-off.
        if not lo * (1.0 - _REL_TOL) <= stride <= hi * (1.0 + _REL_TOL):
            a_lo, a_hi = self.angle_range_deg
            raise HexleapError(
                f"{what} outside the stride map's valid range [{lo:g}, {hi:g}] m "
                f"(slow-swing angles [{a_lo:.4g}, {a_hi:.4g}] deg)")

    def stride(self, angle_deg: float) -> float:
        """Stride length [m] for slow-swing angle ``angle_deg`` [deg]."""
        phi = _number("angle_deg", angle_deg)
        s = self.slope_m_per_deg * phi + self.offset_m
        self._check(s, f"slow-swing angle {phi!r} deg gives stride {s:.6g} m,")
        return s

    def angle_deg(self, stride: float) -> float:
        """Slow-swing angle [deg] that yields ``stride`` [m]."""
        s = _number("stride", stride)
        self._check(s, f"stride {s!r} m is")
        return (s - self.offset_m) / self.slope_m_per_deg


PAPER_STRIDE_MAP = StrideMap(slope_m_per_deg=0.00176, offset_m=0.04565, valid_range=(0.11, 0.17))
"""Eq. (20) for the paper's robot: d_s [cm] = 0.176 phi_s [deg] + 4.565, valid 0.11-0.17 m."""


# --------------------------------------------------------------------------- the plan


@dataclass(frozen=True)
class StridePlan:
    """Outcome of :func:`plan_stride`.

    The robot first runs ``lead_strides`` ordinary strides of d_s (zero when d_m lies in the
    eq. (16) window), then the regulated ``strides`` (each ``adjusted_stride`` long, commanded
    with ``slow_swing_angle_deg``), and then stands at d_j with a tripod vertical:
    d_m - d_j = lead_strides * d_s + sum(strides).
    """

    n_s: int
    """Eq. (15) minimum number of regulation strides."""
    d_d: float
    """Eq. (17) discrepancy [m], 0 <= d_d < d_s."""
    adjusted_stride: float
    """Eq. (18) regulated stride length [m]."""
    strides: list[float]
    """Length [m] of each regulated stride: n_s of them if lengthened, n_s + 1 if shortened."""
    increase: bool
    """True if the stride is lengthened (eq. 18 ``if`` branch), also when d_d = 0."""
    slow_swing_angle_deg: float
    """Eq. (20) slow-swing angle [deg] that yields ``adjusted_stride``."""
    lead_strides: int = 0
    """Ordinary d_s strides run before regulation, when d_m is beyond the eq. (16) window."""


def plan_stride(
    d_m: float,
    d_j: float,
    d_s: float,
    p_inc: float,
    p_dec: float,
    stride_map: StrideMap = PAPER_STRIDE_MAP,
    spread: bool = False,
) -> StridePlan:
    """Plan the regulation from distance d_m to the leap point d_j (eqs. 15-18, 20).

    Eq. (16) asks for d_j + d_s n_s < d_m < d_j + d_s (n_s + 1). Farther away, the regulation
    still works unchanged if the robot first runs the surplus whole strides at d_s: eq. (17)'s
    rem() already discards them, and they are reported as ``lead_strides``. Closer than
    d_j + d_s n_s the n_s strides of eq. (15) no longer fit and the robot cannot regulate, so
    that raises a HexleapError naming d_m - d_j. The adjusted stride must also lie in
    ``stride_map``'s valid range (default: the paper's eq. 20).

    ``spread`` (beyond the paper): the lead strides are regulated too, so the same change of
    length is spread over every stride from d_m to d_j (lead_strides + n_s or n_s + 1 of
    them, the same count, so the same tripod ends the plan) and each stride changes least.
    """
    n_s = strides_needed(p_inc, p_dec)
    d_d = discrepancy(d_m, d_j, d_s)
    d_m, d_j, d_s = float(d_m), float(d_j), float(d_s)  # validated by discrepancy()
    span = d_m - d_j
    whole = round((span - d_d) / d_s)  # an integer up to round-off, by construction of d_d
    if whole < n_s:
        raise HexleapError(
            f"d_m - d_j = {span!r} m is shorter than n_s d_s = {n_s * d_s!r} m "
            f"(n_s = {n_s}): too close to regulate; start at d_m >= {d_j + n_s * d_s!r} m")
    if whole - n_s > MAX_LEAD_STRIDES:
        raise HexleapError(
            f"d_m - d_j = {span!r} m is {span / d_s:.3g} strides of d_s = {d_s!r} m: a plan "
            f"runs at most {MAX_LEAD_STRIDES} ordinary strides before regulating (start "
            f"within d_m <= {d_j + (MAX_LEAD_STRIDES + n_s + 1) * d_s:.6g} m)")
    stride, count, increase = adjusted_stride(d_d, d_s, n_s, p_inc, p_dec)
    lead = whole - n_s
    if spread and lead:
        count += lead
        # a whole number of strides up to round-off (d_d == 0) stays exactly d_s, as unspread
        stride, lead = (d_s if d_d == 0.0 else span / count), 0
    angle = stride_map.angle_deg(stride)
    return StridePlan(
        n_s=n_s,
        d_d=d_d,
        adjusted_stride=stride,
        strides=[stride] * count,
        increase=increase,
        slow_swing_angle_deg=angle,
        lead_strides=lead,
    )
