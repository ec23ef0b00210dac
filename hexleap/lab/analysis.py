"""The numbers of a lab report, as plain functions of measured arrays (no plotting, no files).

* :func:`success_interval`: a success rate's 95 % confidence interval, exact (Clopper-Pearson)
  and Wilson's score interval;
* :func:`projectile_fit`: how well a flight's COM height follows a projectile (the paper's
  R = 0.9982), with the gravity the fit implies;
* :func:`binned_profile` / :func:`repeatability`: COM height against forward position across
  trials, and its spread as a percentage of the COM height (the paper's 1.2 % and 3.3 %);
* :func:`smooth_derivative`: velocities from noisy positions (a named filter);
* :func:`ballistic_start`: where a predicted trajectory becomes a free flight (its take-off);
* :func:`impulse` / :func:`vertical_impulse_needed`: a force's time integral over a window, and
  the vertical ground impulse a body's own velocity change needs (m dvz + m g T), so a force
  plate can be checked for seeing the whole of a stance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G = 9.81  # m/s^2
CONFIDENCE = 0.95
MIN_FLIGHT_S = 0.05
"""Shortest flight a projectile fit is made of [s]: 12 marker samples at 250 Hz."""
BIN_M = 0.01
"""Forward-position bin of the COM profiles [m]: the marker system's resolution."""
SAVGOL_WINDOW_S = 0.044
"""Savitzky-Golay window for velocities from positions [s] (11 samples at 250 Hz, cubic)."""
SAVGOL_ORDER = 3
BALLISTIC_TOL = 0.5
"""|a_z + g| and |a_x| below this [m/s^2] count as free flight in a predicted trajectory."""


# -- success rate ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Interval:
    successes: int
    trials: int
    low: float
    high: float
    wilson_low: float
    wilson_high: float

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else math.nan


def success_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> Interval:
    """Clopper-Pearson (exact binomial) and Wilson score intervals of ``successes/trials``."""
    from scipy.stats import beta, norm

    if not 0 <= successes <= trials:
        raise ValueError(f"{successes} successes of {trials} trials")
    if trials == 0:
        return Interval(0, 0, 0.0, 1.0, 0.0, 1.0)
    a = 1 - confidence
    k, n = successes, trials
    low = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    high = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    z = float(norm.ppf(1 - a / 2))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return Interval(k, n, low, high, max(0.0, centre - half), min(1.0, centre + half))


# -- flight --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ProjectileFit:
    r: float
    """Pearson correlation of the measured heights with the fitted parabola."""
    gravity: float
    """The downward acceleration the fitted parabola implies [m/s^2]."""
    samples: int
    t0: float
    t1: float
    coefficients: tuple[float, float, float]
    """z = c0 + c1 (t - t0) + c2 (t - t0)^2."""


def projectile_fit(t: np.ndarray, z: np.ndarray, t0: float, t1: float) -> ProjectileFit | None:
    """Least-squares parabola z(t) over the flight [t0, t1] (NaN samples left out); None if
    the flight is shorter than :data:`MIN_FLIGHT_S` or has fewer than 5 samples."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    keep = (t >= t0) & (t <= t1) & np.isfinite(z)
    if t1 - t0 < MIN_FLIGHT_S or keep.sum() < 5:
        return None
    tau = t[keep] - t0
    c2, c1, c0 = np.polyfit(tau, z[keep], 2)
    fit = c0 + c1 * tau + c2 * tau ** 2
    r = float(np.corrcoef(z[keep], fit)[0, 1]) if np.ptp(z[keep]) > 0 else math.nan
    return ProjectileFit(r, float(-2 * c2), int(keep.sum()), float(t0), float(t1),
                         (float(c0), float(c1), float(c2)))


def longest_flight(t: np.ndarray, n_contacts: np.ndarray) -> tuple[float, float] | None:
    """The longest interval with no contact (from a contact count per sample)."""
    air = np.asarray(n_contacts) == 0
    if not air.any():
        return None
    edges = np.flatnonzero(np.diff(np.r_[0, air.astype(int), 0]))
    starts, ends = edges[::2], edges[1::2] - 1
    k = int(np.argmax(t[ends] - t[starts]))
    return float(t[starts[k]]), float(t[ends[k]])


# -- COM profiles across trials --------------------------------------------------------------------


@dataclass(frozen=True)
class Profile:
    x: np.ndarray
    """Bin centres [m]."""
    z: np.ndarray
    """(trials, bins) mean height of each trial in each bin, NaN where a trial has no sample."""

    @property
    def common(self) -> np.ndarray:
        return np.all(np.isfinite(self.z), axis=0)

    @property
    def mean(self) -> np.ndarray:
        """Across-trial mean (NaN in a bin no trial reached)."""
        n = np.isfinite(self.z).sum(axis=0)
        out = np.full(self.z.shape[1], np.nan)
        out[n > 0] = np.nanmean(self.z[:, n > 0], axis=0)
        return out

    @property
    def std(self) -> np.ndarray:
        """Across-trial sample standard deviation (NaN where fewer than two trials)."""
        n = np.isfinite(self.z).sum(axis=0)
        out = np.full(self.z.shape[1], np.nan)
        ok = n > 1
        out[ok] = np.nanstd(self.z[:, ok], axis=0, ddof=1)
        return out


def binned_profile(paths: list[tuple[np.ndarray, np.ndarray]], bin_m: float = BIN_M) -> Profile:
    """Each trial's (x, z) averaged in forward-position bins of ``bin_m``: the trials' mean
    and spread at the same place (noisy, non-monotonic x is fine)."""
    xs = np.concatenate([x[np.isfinite(x)] for x, _ in paths])
    lo, hi = math.floor(xs.min() / bin_m), math.ceil(xs.max() / bin_m)
    edges = np.arange(lo, hi + 1) * bin_m
    out = np.full((len(paths), len(edges) - 1), np.nan)
    for i, (x, z) in enumerate(paths):
        ok = np.isfinite(x) & np.isfinite(z)
        k = np.clip(np.searchsorted(edges, x[ok], side="right") - 1, 0, len(edges) - 2)
        count = np.bincount(k, minlength=len(edges) - 1)
        total = np.bincount(k, weights=z[ok], minlength=len(edges) - 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[i] = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return Profile(0.5 * (edges[:-1] + edges[1:]), out)


@dataclass(frozen=True)
class Repeatability:
    std_m: float
    """Mean over the range of the across-trial standard deviation of the COM height [m]."""
    height_m: float
    """Mean COM height over the range [m]."""
    bins: int

    @property
    def percent(self) -> float:
        return 100 * self.std_m / self.height_m


def repeatability(profile: Profile, x0: float = -math.inf,
                  x1: float = math.inf) -> Repeatability | None:
    """The spread of the trials' COM heights over [x0, x1], where every trial has a sample."""
    sel = profile.common & (profile.x >= x0) & (profile.x <= x1)
    if sel.sum() < 1 or len(profile.z) < 2:
        return None
    return Repeatability(float(profile.std[sel].mean()), float(profile.mean[sel].mean()),
                         int(sel.sum()))


# -- derivatives and take-off ----------------------------------------------------------------------


def smooth_derivative(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """dy/dt by a Savitzky-Golay filter (:data:`SAVGOL_WINDOW_S`, cubic) on a uniform clock;
    NaN samples are filled by linear interpolation first."""
    from scipy.signal import savgol_filter

    t, y = np.asarray(t, float), np.asarray(y, float)
    if len(t) < 2:
        return np.full_like(y, np.nan)
    ok = np.isfinite(y)
    if ok.sum() < 2:
        return np.full_like(y, np.nan)
    y = np.interp(t, t[ok], y[ok])
    dt = float(np.median(np.diff(t)))
    window = max(SAVGOL_ORDER + 2, int(round(SAVGOL_WINDOW_S / dt)) | 1)
    if window > len(t):
        return np.gradient(y, t)
    return savgol_filter(y, window, SAVGOL_ORDER, deriv=1, delta=dt)


def ballistic_start(t: np.ndarray, vx: np.ndarray, vz: np.ndarray) -> float | None:
    """The start of the longest stretch where a (noise-free) trajectory accelerates as a free
    body: |dvz/dt + g| and |dvx/dt| below :data:`BALLISTIC_TOL`."""
    if len(t) < 3:
        return None
    az, ax = np.gradient(vz, t), np.gradient(vx, t)
    free = (np.abs(az + G) < BALLISTIC_TOL) & (np.abs(ax) < BALLISTIC_TOL)
    span = longest_flight(t, (~free).astype(int))
    return None if span is None or span[1] - span[0] < MIN_FLIGHT_S / 2 else span[0]


def value_at(t: np.ndarray, y: np.ndarray, when: float) -> float:
    """Linear interpolation of y at ``when`` (NaN outside the samples)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y)
    if ok.sum() < 2 or not t[ok][0] <= when <= t[ok][-1]:
        return math.nan
    return float(np.interp(when, t[ok], y[ok]))


def impulse(t: np.ndarray, f: np.ndarray, t0: float, t1: float) -> float:
    """Time integral [N s] of the force samples ``f`` (at times ``t``) over [t0, t1]
    (trapezoids; NaN samples, the gaps between a model's steps, are left out)."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    sel = (t >= t0) & (t <= t1) & np.isfinite(t) & np.isfinite(f)
    return float(np.trapezoid(f[sel], t[sel])) if sel.sum() > 1 else 0.0


def vertical_impulse_needed(t: np.ndarray, vz: np.ndarray, mass: float, t0: float,
                            t1: float) -> float:
    """The vertical ground impulse [N s] that takes a body of ``mass`` from its vertical COM
    velocity at t0 to that at t1 under gravity: m (vz(t1) - vz(t0)) + m g (t1 - t0)."""
    return mass * (value_at(t, vz, t1) - value_at(t, vz, t0)) + mass * G * (t1 - t0)
