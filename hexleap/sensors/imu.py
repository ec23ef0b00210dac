"""A simulated MEMS IMU at the control rate: MuJoCo's ideal gyro and accelerometer (sites
``imu_gyro`` / ``imu_accel`` at the shell's centre) plus white noise, a constant per-trial bias
and full-scale saturation.

Defaults are an InvenSense MPU-6000 class part (product specification PS-MPU-6000A rev. 3.4):

* gyro rate noise spectral density 0.005 deg/s/sqrt(Hz); accelerometer 400 ug/sqrt(Hz);
* white noise std = density x sqrt(bandwidth), with the bandwidth the 500 Hz sample rate's
  Nyquist 250 Hz (no digital low-pass): 0.079 deg/s = 1.4e-3 rad/s and 0.062 m/s^2;
* zero-rate offset +-20 deg/s and zero-g offset +-50 mg before calibration; a robot calibrates
  both at power-up, so our default bias is the *residual* after a still-start calibration,
  drawn once per trial from N(0, sigma) with sigma 0.1 deg/s and 5 mg (ours: 1/200 of the
  raw tolerance for the gyro, 1/10 for the accelerometer);
* full scale +-2000 deg/s and +-16 g (the widest ranges: a leap's landing is several g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexleap.config_tables import check_fields, setting

G = 9.80665
"""Standard gravity [m/s^2] (datasheet units of g)."""
RATE_HZ = 500.0
"""Sampling rate [Hz]: the control loop's (paper: 500 Hz sbRIO)."""
GYRO_NOISE_DENSITY = math.radians(0.005)
"""Gyro rate noise spectral density [rad/s/sqrt(Hz)] (MPU-6000)."""
ACCEL_NOISE_DENSITY = 400e-6 * G
"""Accelerometer noise spectral density [m/s^2/sqrt(Hz)] (MPU-6000)."""
GYRO_BIAS_SIGMA = math.radians(0.1)
"""Residual gyro bias after power-up calibration, std [rad/s] (ours)."""
ACCEL_BIAS_SIGMA = 5e-3 * G
"""Residual accelerometer bias after calibration, std [m/s^2] (ours)."""
GYRO_RANGE = math.radians(2000.0)
"""Gyro full scale [rad/s] (MPU-6000's widest)."""
ACCEL_RANGE = 16 * G
"""Accelerometer full scale [m/s^2] (MPU-6000's widest)."""


SECTION = "instruments.imu"
"""The IMU's config table (``[instruments.imu]`` of an experiment)."""


@dataclass(frozen=True)
class ImuSpec:
    """The IMU's rate, noise, residual bias and full scale (defaults: MPU-6000, module doc)."""

    rate: float = setting(RATE_HZ, "Sampling rate.", unit="Hz", lo=0.0, lo_open=True)
    gyro_noise_density: float = setting(GYRO_NOISE_DENSITY, "Gyro rate noise density.",
                                        unit="rad/s/sqrt(Hz)", lo=0.0)
    accel_noise_density: float = setting(ACCEL_NOISE_DENSITY, "Accelerometer noise density.",
                                         unit="m/s^2/sqrt(Hz)", lo=0.0)
    gyro_bias_sigma: float = setting(GYRO_BIAS_SIGMA, "Residual gyro bias, std per trial.",
                                     unit="rad/s", lo=0.0)
    accel_bias_sigma: float = setting(ACCEL_BIAS_SIGMA, "Residual accelerometer bias, std per "
                                      "trial.", unit="m/s^2", lo=0.0)
    gyro_range: float = setting(GYRO_RANGE, "Gyro full scale.", unit="rad/s", lo=0.0,
                                lo_open=True)
    accel_range: float = setting(ACCEL_RANGE, "Accelerometer full scale.", unit="m/s^2",
                                 lo=0.0, lo_open=True)

    def __post_init__(self) -> None:
        check_fields(self, SECTION)

    @property
    def gyro_sigma(self) -> float:
        """White noise std per sample [rad/s]: density x sqrt(Nyquist bandwidth)."""
        return self.gyro_noise_density * math.sqrt(self.rate / 2)

    @property
    def accel_sigma(self) -> float:
        return self.accel_noise_density * math.sqrt(self.rate / 2)


class Imu:
    """Turns ideal readings into measured ones; keeps its own sample list."""

    prefix = "imu"

    def __init__(self, spec: ImuSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        self.gyro_bias = rng.normal(0.0, spec.gyro_bias_sigma, 3)
        self.accel_bias = rng.normal(0.0, spec.accel_bias_sigma, 3)
        self.period = 1.0 / spec.rate
        self.next_time = self.period  # the first sample one period after t = 0, on the grid
        self.times: list[float] = []
        self.gyro: list[np.ndarray] = []
        self.accel: list[np.ndarray] = []

    def due(self, t: float) -> bool:
        return t >= self.next_time - 1e-9

    def measure(self, gyro: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One noisy, biased, saturated reading of the ideal (3,) gyro and accelerometer."""
        s = self.spec
        g = gyro + self.gyro_bias + self.rng.normal(0.0, s.gyro_sigma, 3)
        a = accel + self.accel_bias + self.rng.normal(0.0, s.accel_sigma, 3)
        return np.clip(g, -s.gyro_range, s.gyro_range), np.clip(a, -s.accel_range, s.accel_range)

    def sample(self, t: float, gyro: np.ndarray,
               accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g, a = self.measure(gyro, accel)
        self.times.append(t)
        self.gyro.append(g)
        self.accel.append(a)
        self.next_time += self.period
        while self.next_time <= t:
            self.next_time += self.period
        return g, a

    def arrays(self) -> dict[str, np.ndarray]:
        """``imu_time_s``, ``imu_gyro`` (n, 3) [rad/s], ``imu_accel`` (n, 3) [m/s^2], IMU frame
        (the chassis' axes)."""
        return {"imu_time_s": np.array(self.times),
                "imu_gyro": np.array(self.gyro).reshape(-1, 3),
                "imu_accel": np.array(self.accel).reshape(-1, 3)}
