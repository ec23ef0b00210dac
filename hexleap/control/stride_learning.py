"""Learning the stride map as the robot runs (beyond the paper's Sec. IV).

Eq. (20)'s map d_s = k phi_s + b is measured once, on one floor; on another floor (friction
0.7 instead of 1.0) the same slow swing pushes the body less far, and a regulation planned
with the shipped map arrives late. :class:`StrideMapLearner` re-estimates (k, b) from the
strides the robot actually runs toward the obstacle: each observation is the drop of the
measured distance to the obstacle between two touch-downs (:func:`eq19 estimates
<hexleap.control.leap_controller.eq19_estimate>` at the end of two windows) together with the
slow-swing angles of the strides run in between.

The fit is recursive least squares with the shipped map as its prior: the prior counts as
``prior_strides`` strides of evidence, half of them at each end of the map's valid range of
slow-swing angles; an observation of n strides at angles phi_1..phi_n covering ``length`` is
one of n strides' weight, stride length / n at the mean angle. With no observation the map
is exactly the prior; with many consistent ones it tends to the floor's own least-squares
map (along the angles the robot ran: strides all at one angle pin the stride there, and the
prior keeps the slope). The recursion is the closed-form prior-weighted fit, computed one
observation at a time (the 2 x 2 covariance updated by Sherman-Morrison).

An observation whose length is more than ``gate_m`` from what the current map predicts is
left out (a stray or folded reading, not the floor); so is any update that would make the
map's slope non-positive (the map would no longer be invertible). The learned map keeps the
prior's valid range of *angles* (where the map was measured), so its valid range of strides
moves with it.

:class:`StrideScaleLearner` learns less: one factor by which every stride of this floor differs
from the map (d_s = s (k phi_s + b)), from the closed-loop re-plans' own re-measurements: the
ratio of the distance run between two accepted distance estimates to what the map predicted for
the strides run in between, with the map counting as ``prior_strides`` nominal strides at
s = 1. Its estimate after n observations is (W + sum of measured lengths) / (W + sum of
predicted lengths), W = prior_strides x the nominal stride: the running ratio from the plan's
measurement to the latest, so each estimate's noise enters once, not per window. One factor
fits a floor that slips or grips by the same share at every angle (the MuJoCo robot on 0.7:
its strides 5-6 % short over the map's angles), and the re-plans' few, noisy observations
pin it where they would leave a slope and an offset loose.

Every bad argument is a one-line :class:`~hexleap.errors.HexleapError` naming the value.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.planning.stride_regulator import StrideMap

__all__ = ["GATE_M", "StrideMapLearner", "StrideScaleLearner"]

GATE_M = 0.05
"""An observation is left out when its length is farther than this from the current map's
prediction [m] (as a closed-loop re-plan ignores a re-measurement 5 cm off its plan)."""

MAX_STRIDES_PER_OBSERVATION = 50
"""More strides than this between two distance estimates is a caller's bug, not a drop."""


def _observation(angles_deg: Sequence[float], length_m: float) -> tuple[list[float], float]:
    """``angles_deg`` and ``length_m`` checked: one slow-swing angle per stride, and the
    length [m] those strides covered."""
    try:
        if isinstance(angles_deg, (str, bytes)):
            raise TypeError
        angles = [float(check_number(f"angles_deg[{i}]", a, unit="deg"))
                  for i, a in enumerate(angles_deg)]
    except TypeError:
        raise HexleapError(f"angles_deg = {angles_deg!r} must be a list of "
                           f"slow-swing angles") from None
    n = len(angles)
    if not 1 <= n <= MAX_STRIDES_PER_OBSERVATION:
        raise HexleapError(f"angles_deg has {n} strides; an observation has 1 to "
                           f"{MAX_STRIDES_PER_OBSERVATION}")
    if isinstance(length_m, (str, bytes)):
        raise HexleapError(f"length_m = {length_m!r} must be a number")
    length = float(check_number("length_m", length_m, lo=0.0, lo_open=True, unit="m"))
    return angles, length


def _prior_weight(name: str, prior: StrideMap, prior_strides: float, gate_m: float
                  ) -> tuple[float, float]:
    """The checked (prior_strides, gate_m)."""
    if not isinstance(prior, StrideMap):
        raise HexleapError(f"prior must be a StrideMap, got {prior!r}")
    for what, value in ((name, prior_strides), ("gate_m", gate_m)):
        if isinstance(value, (str, bytes)):  # a quoted number is a typo, not a number
            raise HexleapError(f"{what} = {value!r} must be a number")
    return (float(check_number(name, prior_strides, lo=0.0, lo_open=True, hi=1e6,
                               unit="strides")),
            float(check_number("gate_m", gate_m, lo=0.0, lo_open=True, unit="m")))


class StrideMapLearner:
    """Recursive least squares of eq. (20)'s (k, b), the shipped map as prior."""

    def __init__(self, prior: StrideMap, prior_strides: float, gate_m: float = GATE_M,
                 name: str = "stride_map_prior_strides") -> None:
        """``name``: how the prior weight is called in an error (the config key)."""
        self.prior_strides, self.gate_m = _prior_weight(name, prior, prior_strides, gate_m)
        self.prior = prior
        self.angle_range_deg = prior.angle_range_deg
        a_lo, a_hi = self.angle_range_deg
        half = self.prior_strides / 2.0
        info = half * (np.outer([a_lo, 1.0], [a_lo, 1.0]) + np.outer([a_hi, 1.0], [a_hi, 1.0]))
        self._p = np.linalg.inv(info)
        self._theta = np.array([prior.slope_m_per_deg, prior.offset_m])
        self.strides = 0
        """Strides in the accepted observations."""
        self.accepted = 0
        self.rejected = 0

    @property
    def slope(self) -> float:
        return float(self._theta[0])

    @property
    def offset(self) -> float:
        return float(self._theta[1])

    def predict(self, angles_deg: Sequence[float]) -> float:
        """The length [m] the current map gives for strides at ``angles_deg``."""
        return float(sum(self._theta[0] * a + self._theta[1] for a in angles_deg))

    def observe(self, angles_deg: Sequence[float], length_m: float) -> bool:
        """One observation: strides at ``angles_deg`` [deg] (one per stride) covered
        ``length_m`` [m]. Returns whether it was used (False: outside the gate, or it would
        make the slope non-positive)."""
        angles, length = _observation(angles_deg, length_m)
        n = len(angles)
        if abs(length - self.predict(angles)) > self.gate_m:
            self.rejected += 1
            return False
        x = np.array([sum(angles) / n, 1.0])
        y = length / n
        px = self._p @ x
        gain = px / (1.0 / n + x @ px)
        theta = self._theta + gain * (y - x @ self._theta)
        if not theta[0] > 0.0:
            self.rejected += 1
            return False
        self._theta = theta
        self._p = self._p - np.outer(gain, px)
        self.strides += n
        self.accepted += 1
        return True

    @property
    def map(self) -> StrideMap:
        """The current map: the prior's until an observation is accepted; valid over the
        prior's slow-swing angles."""
        if not self.accepted:
            return self.prior
        k, b = self.slope, self.offset
        a_lo, a_hi = self.angle_range_deg
        lo, hi = k * a_lo + b, k * a_hi + b
        if not (lo > 0.0 and math.isfinite(hi)):  # strides no longer lengths: keep the prior
            return self.prior
        return StrideMap(k, b, (lo, hi))


class StrideScaleLearner:
    """One factor s for every stride of this floor over the given map: d_s = s (k phi + b)."""

    def __init__(self, prior: StrideMap, prior_strides: float, nominal_angle_deg: float,
                 gate_m: float = GATE_M, name: str = "stride_map_prior_strides") -> None:
        """``nominal_angle_deg``: the gait's slow swing, whose stride weighs the prior."""
        self.prior_strides, self.gate_m = _prior_weight(name, prior, prior_strides, gate_m)
        self.prior = prior
        self._weight = self.prior_strides * prior.stride(nominal_angle_deg)
        self._measured = 0.0
        self._predicted = 0.0
        self.strides = 0
        """Strides in the accepted observations."""
        self.accepted = 0
        self.rejected = 0

    @property
    def predicted_m(self) -> float:
        """What the given map predicts for the accepted observations' strides [m]."""
        return self._predicted

    @property
    def scale(self) -> float:
        """The floor's strides over the map's (1 before any observation)."""
        return (self._weight + self._measured) / (self._weight + self._predicted)

    def observe(self, angles_deg: Sequence[float], length_m: float) -> bool:
        """Strides at ``angles_deg`` [deg] (one per stride, by the given map) covered
        ``length_m`` [m]. Returns whether it was used (False: farther than ``gate_m`` from
        what the current scale predicts)."""
        angles, length = _observation(angles_deg, length_m)
        predicted = float(sum(self.prior.slope_m_per_deg * a + self.prior.offset_m
                              for a in angles))
        if abs(length - self.scale * predicted) > self.gate_m:
            self.rejected += 1
            return False
        self._measured += length
        self._predicted += predicted
        self.strides += len(angles)
        self.accepted += 1
        return True

    @property
    def map(self) -> StrideMap:
        """The given map scaled by :attr:`scale` (the same valid slow-swing angles)."""
        if not self.accepted:
            return self.prior
        s, p = self.scale, self.prior
        lo, hi = p.valid_range
        return StrideMap(s * p.slope_m_per_deg, s * p.offset_m, (s * lo, s * hi))
