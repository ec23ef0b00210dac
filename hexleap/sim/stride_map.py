"""Stride length against slow-swing angle on the simulated robot, and its affine fit.

The paper's eq. (20), d_s [cm] = 0.176 phi_s [deg] + 4.565, valid for 0.11-0.17 m strides, is
an empirical fit on the real robot; :func:`measure_stride_map` makes the same measurement on
the MuJoCo robot (plain running at each slow-swing angle, stride = forward speed x half the
period, i.e. tripod vertical to the other tripod vertical) and fits the affine map over the
angles whose strides fall in the valid range (:func:`fitted_angles`). :func:`write_data`
stores the result as data, ``hexleap/data/robot_stride_map.toml`` (``hexleap sim stride-map
--write``), which the planner reads (:mod:`hexleap.planning.stride_map_file`) without running
or importing the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import write_toml
from hexleap.planning.stride_map_file import ROBOT_STRIDE_MAP_FILE, read_stride_map
from hexleap.planning.stride_regulator import StrideMap
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import run_trial

VALID_RANGE = (0.11, 0.17)
DEFAULT_ANGLES_DEG = tuple(float(a) for a in range(30, 121, 5))


@dataclass(frozen=True)
class StrideMeasurement:
    angles_deg: np.ndarray
    strides: np.ndarray
    speeds: np.ndarray
    min_upright: np.ndarray
    slope_m_per_deg: float
    offset_m: float
    r_squared: float
    used: np.ndarray
    """Which angles were fitted (:func:`fitted_angles`)."""

    def stride_map(self) -> StrideMap:
        return StrideMap(self.slope_m_per_deg, self.offset_m, VALID_RANGE)


def _one(args):
    config, angle, duration = args
    r = run_trial(config.with_changes(gait={"slow_angle_deg": angle}), duration)
    nan = float("nan")  # a run too short to measure, or diverged before its window
    return ((nan if r.stride_length is None else r.stride_length),
            (nan if r.forward_speed is None else r.forward_speed),
            (r.min_upright if not r.failed else -1.0))


STRIDE_DROP_TOLERANCE_M = 0.01
"""A stride this much shorter than the previous angle's ends the map's rising branch (1 cm, the
margin the valid range gets; smaller dips are stride-to-stride scatter)."""


def fitted_angles(angles_deg, strides, min_upright) -> np.ndarray:
    """Which angles enter the affine fit: the longest run of consecutive angles (ascending)
    whose strides lie within 1 cm of the valid range, whose runs stayed upright (min upright
    > 0.9, not failed) and along which the stride keeps growing (a drop of more than
    ``STRIDE_DROP_TOLERANCE_M`` ends the run). Beyond ~90-100 deg the gait changes character
    (the stride saturates, collapses or jumps from one angle to the next); an isolated angle
    there whose stride happens to fall in the range is not part of the map the planner
    inverts."""
    angles = np.asarray(angles_deg, dtype=float)
    strides = np.asarray(strides, dtype=float)
    ups = np.asarray(min_upright, dtype=float)
    lo, hi = VALID_RANGE
    ok = (strides >= lo - 0.01) & (strides <= hi + 0.01) & (ups > 0.9)
    order = np.argsort(angles)
    best: list[int] = []
    run: list[int] = []
    for i in order:
        if ok[i] and (not run or strides[i] >= strides[run[-1]] - STRIDE_DROP_TOLERANCE_M):
            run.append(i)
        else:
            run = [i] if ok[i] else []
        if len(run) > len(best):
            best = list(run)
    used = np.zeros(len(angles), dtype=bool)
    used[best] = True
    return used


def measure_stride_map(config: ExperimentConfig | None = None, angles_deg=DEFAULT_ANGLES_DEG,
                       duration: float = 8.0, processes: int = 2,
                       on_angle=None) -> StrideMeasurement:
    """``on_angle()``, if given, is called in this process as each angle's run finishes."""
    config = config or ExperimentConfig()
    jobs = [(config, float(a), duration) for a in angles_deg]
    out = []
    if processes > 1:
        from multiprocessing import get_context

        from hexleap.workers import ignore_ctrl_c
        with get_context("fork").Pool(processes, initializer=ignore_ctrl_c) as pool:
            for res in pool.imap(_one, jobs):  # in order, each as it is done
                out.append(res)
                if on_angle is not None:
                    on_angle()
    else:
        for j in jobs:
            out.append(_one(j))
            if on_angle is not None:
                on_angle()
    strides, speeds, ups = (np.array(x) for x in zip(*out))
    angles = np.array(angles_deg, dtype=float)
    lo, hi = VALID_RANGE
    used = fitted_angles(angles, strides, ups)
    if used.sum() < 3:
        raise HexleapError(f"only {used.sum()} slow-swing angles gave strides near "
                           f"{lo}-{hi} m: {np.round(strides, 3).tolist()}")
    slope, offset = np.polyfit(angles[used], strides[used], 1)
    pred = slope * angles[used] + offset
    ss = ((strides[used] - strides[used].mean()) ** 2).sum()
    r2 = 1.0 - ((strides[used] - pred) ** 2).sum() / ss
    return StrideMeasurement(angles, strides, speeds, ups, float(slope), float(offset),
                             float(r2), used)


def measured_stride_map() -> StrideMap:
    """The simulated robot's eq. (20), from the package's data file (no simulation)."""
    return read_stride_map(ROBOT_STRIDE_MAP_FILE)


def write_data(path, meas: StrideMeasurement, config: ExperimentConfig) -> None:
    """Write the measurement as a stride map file (:mod:`hexleap.planning.stride_map_file`)."""
    g = config.gait
    write_toml(path, {
        "fit": {"slope_m_per_deg": float(f"{meas.slope_m_per_deg:.6g}"),
                "offset_m": float(f"{meas.offset_m:.6g}"),
                "r_squared": round(meas.r_squared, 4), "valid_range_m": list(VALID_RANGE)},
        "measured_with": {"leg_variant": config.model.leg_variant, "period": g.period,
                          "slow_duration": g.slow_duration, "offset_deg": g.offset_deg,
                          "kp": g.kp, "kd": g.kd},
        "measurement": {"angles_deg": [round(float(a), 3) for a in meas.angles_deg],
                        "strides_m": [round(float(x), 5) for x in meas.strides],
                        "speeds_m_per_s": [round(float(x), 4) for x in meas.speeds],
                        "used": [bool(u) for u in meas.used]},
    }, header=(
        "Measured stride map of the simulated robot (written by `hexleap sim stride-map "
        "--write`).\nPlain running with the gait in [measured_with], the slow-swing angle "
        "varied; stride =\nforward speed x half the period. [fit] is the affine fit over the "
        "angles marked used\n(hexleap.sim.stride_map.fitted_angles); the planner reads only "
        "[fit]."))
