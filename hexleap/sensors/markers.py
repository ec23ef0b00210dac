"""GTMS-style marker logger: three LEDs on the shell, seen by cameras at 250 Hz, and the
rigid-body fit the lab uses to rebuild the body's pose, COM path and hip paths from them.

The paper's ground-truth measurement system (Sec. V, Fig. 8) reconstructs the 3-D positions of
three LED markers on top of the robot at 250 Hz with a resolution "within +-1 cm". We read that
as a per-axis error that stays inside +-1 cm about 95 % of the time, i.e. independent Gaussian
noise of ``NOISE_SIGMA_M`` = 5 mm per coordinate (+-2 sigma = +-1 cm). A marker the cameras lose
is NaN (a dropout).

The pose is rebuilt by the Kabsch/Umeyama least-squares rigid fit of the markers' body-frame
layout (known to the lab, as from the robot's CAD) to the measured positions; never read from
the simulator. With one marker lost, two markers fix the pose only up to a rotation about the
line through them: we take the rotation closest to the previous frame's (the smallest rotation
that takes its marker axis onto the measured one). With two or more lost, the frame is NaN.

Velocities from the markers (``markers_vx``, ``markers_vz``, ``markers_pitch_rate``) are a
Savitzky-Golay derivative (11 frames, quadratic): differencing 5 mm noise at 250 Hz directly
would give metres per second of noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexleap.config_tables import check_fields, setting
from hexleap.robot import constants as C

RATE_HZ = 250.0
"""Camera frame rate of the GTMS [Hz] (paper Sec. V)."""
NOISE_SIGMA_M = 0.005
"""Per-axis marker position noise [m]: +-1 cm resolution read as +-2 sigma (see module doc)."""
VELOCITY_WINDOW = 11
"""Savitzky-Golay window [frames] for the velocities from the markers: 44 ms at 250 Hz, a
fraction of a leap's ~0.1 s stance (ours)."""
VELOCITY_POLYORDER = 2
"""Savitzky-Golay polynomial order: exact for constant acceleration (ours)."""


SECTION = "instruments.markers"
"""The marker logger's config table (``[instruments.markers]`` of an experiment)."""


@dataclass(frozen=True)
class MarkerSpec:
    """How the marker logger samples (the trial's seed drives its noise)."""

    rate: float = setting(RATE_HZ, "Camera frame rate.", unit="Hz", lo=0.0, lo_open=True)
    noise: float = setting(NOISE_SIGMA_M, "Per-axis marker position noise (std).", unit="m",
                           lo=0.0)
    dropout: float = setting(0.0, "Probability that the cameras lose a marker in a frame.",
                             lo=0.0, hi=1.0, hi_open=True)

    def __post_init__(self) -> None:
        check_fields(self, SECTION)


def kabsch(ref: np.ndarray, meas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising sum |R ref_i + t - meas_i|^2 (points (k, 3))."""
    cr, cm = ref.mean(axis=0), meas.mean(axis=0)
    h = (ref - cr).T @ (meas - cm)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0  # no reflections
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, cm - r @ cr


def _align(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b``."""
    v = np.cross(a, b)
    c = float(a @ b)
    s = np.linalg.norm(v)
    if s < 1e-12:
        return np.eye(3)  # (antiparallel cannot happen frame to frame at 250 Hz)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k * ((1 - c) / s ** 2)


def pitch_of(r: np.ndarray) -> np.ndarray:
    """Pitch [rad] of rotation matrices (..., 3, 3), positive = head down (about +y)."""
    return np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))


@dataclass
class RigidFit:
    """Per-frame rebuilt poses: rotation (m, 3, 3), translation (m, 3), NaN where unknown."""

    rotation: np.ndarray
    translation: np.ndarray

    def point(self, p_body: np.ndarray) -> np.ndarray:
        """World path (m, 3) of a body-fixed point."""
        return self.rotation @ np.asarray(p_body, float) + self.translation

    @property
    def pitch(self) -> np.ndarray:
        return pitch_of(self.rotation)


def fit_poses(layout: np.ndarray, measured: np.ndarray) -> RigidFit:
    """Rebuild the body pose of every frame from markers ``measured`` (m, k, 3) (NaN: lost),
    given their body-frame ``layout`` (k, 3)."""
    m, k = measured.shape[0], layout.shape[0]
    rot = np.full((m, 3, 3), np.nan)
    trans = np.full((m, 3), np.nan)
    seen = ~np.isnan(measured).any(axis=2)
    prev = None
    for i in range(m):
        ok = seen[i]
        n = int(ok.sum())
        if n == k:
            r, t = kabsch(layout, measured[i])
        elif n == 2 and prev is not None:
            a, b = layout[ok]
            pa, pb = measured[i][ok]
            u_body = prev @ (b - a)
            u_meas = pb - pa
            r = _align(u_body / np.linalg.norm(u_body), u_meas / np.linalg.norm(u_meas)) @ prev
            t = 0.5 * (pa + pb) - r @ (0.5 * (a + b))
        else:
            continue
        rot[i], trans[i], prev = r, t, r
    return RigidFit(rot, trans)


def smoothed_rate(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d/dt of samples ``x`` (m, ...) taken every ``t`` step, by the Savitzky-Golay filter
    (``VELOCITY_WINDOW`` frames, order ``VELOCITY_POLYORDER``), centred windows only: NaN
    within half a window of either end or of a lost frame."""
    from scipy.signal import savgol_coeffs

    x = np.asarray(x, float)
    out = np.full(x.shape, np.nan)
    n, h = len(t), VELOCITY_WINDOW // 2
    if n < VELOCITY_WINDOW:
        return out
    dt = float(np.median(np.diff(t)))
    c = savgol_coeffs(VELOCITY_WINDOW, VELOCITY_POLYORDER, deriv=1, delta=dt, use="dot")
    windows = np.lib.stride_tricks.sliding_window_view(x, VELOCITY_WINDOW, axis=0)
    out[h:n - h] = windows @ c  # NaN anywhere in a window gives NaN
    return out


class MarkerLogger:
    """Samples the three LEDs on its own clock and rebuilds the pose at the end.

    ``layout`` (3, 3) is the markers' body-frame positions, ``com_body`` / ``hip_front_body`` /
    ``hip_rear_body`` the body-frame points whose paths the lab reports (the robot's nominal COM
    and the front and hind hip axes' midpoints)."""

    prefix = "markers"

    def __init__(self, spec: MarkerSpec, layout: np.ndarray, com_body: np.ndarray,
                 hip_front_body: np.ndarray, hip_rear_body: np.ndarray,
                 rng: np.random.Generator) -> None:
        self.spec = spec
        self.layout = np.asarray(layout, float)
        self.com_body = np.asarray(com_body, float)
        self.hip_front_body = np.asarray(hip_front_body, float)
        self.hip_rear_body = np.asarray(hip_rear_body, float)
        self.rng = rng
        self.period = 1.0 / spec.rate
        self.next_time = self.period  # the first sample one period after t = 0, on the grid
        self.times: list[float] = []
        self.frames: list[np.ndarray] = []

    def due(self, t: float) -> bool:
        return t >= self.next_time - 1e-9

    def sample(self, t: float, true_positions: np.ndarray) -> None:
        """Record one camera frame of the (3, 3) true LED positions at time ``t``."""
        pos = np.array(true_positions, float)
        if self.spec.noise:
            pos += self.rng.normal(0.0, self.spec.noise, pos.shape)
        if self.spec.dropout:
            pos[self.rng.random(pos.shape[0]) < self.spec.dropout] = np.nan
        self.times.append(t)
        self.frames.append(pos)
        self.next_time += self.period
        while self.next_time <= t:  # never sample twice for one late call
            self.next_time += self.period

    def arrays(self) -> dict[str, np.ndarray]:
        """``markers_*`` arrays (see :mod:`hexleap.lab.trial`)."""
        pos = np.array(self.frames).reshape(-1, 3, 3)
        fit = fit_poses(self.layout, pos)
        t = np.array(self.times)
        com = fit.point(self.com_body)
        v = smoothed_rate(t, com)
        return {"markers_time_s": t, "markers_pos": pos,
                "markers_com": com, "markers_pitch": fit.pitch,
                "markers_vx": v[:, 0], "markers_vz": v[:, 2],
                "markers_pitch_rate": smoothed_rate(t, fit.pitch),
                "markers_hip_front": fit.point(self.hip_front_body),
                "markers_hip_rear": fit.point(self.hip_rear_body),
                "markers_rotation": fit.rotation}


def marker_logger(sim, spec: MarkerSpec, rng: np.random.Generator) -> MarkerLogger:
    """A logger for ``sim``'s robot: the layout from the model's marker sites (chassis frame),
    the nominal COM and hip axes from the parameter set."""

    m, p = sim.model, sim.config.params
    layout = np.array([m.site_pos[m.site(name).id] for name in C.MARKERS])
    com = np.array([p.body.com_ahead_of_mid_hip, 0.0, -p.body.com_below_hips])
    lh = p.body.hip_spacing
    return MarkerLogger(spec, layout, com, np.array([lh, 0.0, 0.0]), np.array([-lh, 0.0, 0.0]),
                        rng)
