"""The robot's running state at tripod touch-down: the three-leg model's initial condition.

The model's first step starts from the running touch-down state (``[running]`` of the
parameter set). For robot and model to share one running state, that state is measured on
the robot: at every tripod touch-down of the Buehler clock (the start of a slow swing, the
instant a leap is triggered at) in steady running, the COM height, forward and vertical speed, body pitch and pitch rate,
averaged (with their spread) over the strides after ``measure_after``. Written as data
(``hexleap/data/robot_running_state.toml``) for the planner (``hexleap plan leap
--running-state``) and for the lead to feed into the model's ``[running]`` section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import write_text
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.simulation import RobotSim

TRIPOD_KEYS = ("forward_speed", "vertical_speed", "touchdown_height", "pitch_deg",
               "pitch_rate_deg_s", "roll_rate_deg_s", "lateral_speed")
"""The per-tripod touch-down means (SI; deg, deg/s; roll + = right side down)."""


@dataclass(frozen=True)
class RunningState:
    forward_speed: float
    vertical_speed: float
    touchdown_height: float
    """COM height at touch-down [m]."""
    pitch_deg: float
    pitch_rate_deg_s: float
    touchdowns: int
    std: dict
    by_tripod: dict | None = None
    """Per tripod, the mean at its own touch-downs (:data:`TRIPOD_KEYS`): the gait alternates
    between two touch-down states (a period-2 gait; docs/leap.md), so the overall mean lies
    between them."""

    def to_toml(self, source: str) -> str:
        s = self.std
        tripods = "".join(
            f"\n[tripod_{name}]   # mean at tripod {name}'s touch-downs\n"
            + "".join(f"{k} = {v:.4g}\n" for k, v in row.items())
            for name, row in (self.by_tripod or {}).items())
        return (
            "# The MuJoCo robot's running state at tripod touch-down (the clock's slow-swing start),\n"
            f"# measured by hexleap.sim.running_state from {source}.\n"
            f"# Mean over {self.touchdowns} touch-downs; std in the [std] table.\n"
            "[running]\n"
            f"forward_speed = {self.forward_speed:.4f}      # m/s\n"
            f"vertical_speed = {self.vertical_speed:.4f}    # m/s\n"
            f"touchdown_height = {self.touchdown_height:.4f}  # m, COM\n"
            f"pitch_deg = {self.pitch_deg:.3f}            # paper sign: + = head down\n"
            f"pitch_rate_deg_s = {self.pitch_rate_deg_s:.2f}\n\n[std]\n"
            + "".join(f"{k} = {v:.4g}\n" for k, v in s.items()) + tripods)


MEASURE_AFTER_S = 2.0
"""Running settles for this long before touch-downs are measured [s]."""


def min_running_duration(config: ExperimentConfig,
                         measure_after: float = MEASURE_AFTER_S) -> float:
    """The least run :func:`measure_running_state` can measure [s]: the settling time and a
    whole gait period after it, so each tripod touches down at least once."""
    return measure_after + config.gait.period


def check_running_duration(config: ExperimentConfig, duration: float,
                           measure_after: float = MEASURE_AFTER_S,
                           name: str = "--duration") -> None:
    """A one-line error, before the run, when ``duration`` is too short to measure."""
    least = min_running_duration(config, measure_after)
    if not duration >= least:
        raise HexleapError(f"{name} = {duration:g} s is too short to measure the running state: "
                           f"touch-downs are measured after {measure_after:g} s of running, so "
                           f"it must be at least {least:g} s (one gait period, "
                           f"{config.gait.period:g} s, more)")


def measure_running_state(config: ExperimentConfig, duration: float = 6.0,
                          measure_after: float = MEASURE_AFTER_S) -> RunningState:
    check_running_duration(config, duration, measure_after, "duration")
    sim = RobotSim(config)
    m, d = sim.model, sim.data
    n = int(round(duration / sim.control_dt))
    cycles = {"A": sim.clock.a.cycles, "B": sim.clock.b.cycles}
    rows, extra, whose = [], [], []
    for _ in range(n):
        sim.step()
        for name in ("A", "B"):
            tc = sim.clock.tripod(name)
            tc.advance(d.time)
            if tc.cycles != cycles[name]:
                cycles[name] = tc.cycles
                if d.time >= measure_after:
                    mujoco.mj_subtreeVel(m, d)  # the whole robot's COM velocity
                    v = d.subtree_linvel[sim.index.chassis]
                    rows.append((v[0], v[2], sim.com_position()[2],
                                 math.degrees(sim.pitch()), math.degrees(sim.pitch_rate())))
                    # roll rate about the body's forward axis (the free joint's angular
                    # velocity is in the body frame), lateral speed in the world
                    extra.append((math.degrees(d.qvel[sim.index.root_dof + 3]), v[1]))
                    whose.append(name)
    if not rows:  # guarded above; a robot that stopped running would get here
        raise HexleapError(f"no tripod touch-down in {duration:g} s of running after "
                           f"{measure_after:g} s: no running state to measure")
    a = np.array(rows)
    names = ("forward_speed", "vertical_speed", "touchdown_height", "pitch_deg",
             "pitch_rate_deg_s")
    mean = a.mean(axis=0)
    std = dict(zip(names, a.std(axis=0)))
    both = np.hstack([a, np.array(extra)])
    whose = np.array(whose)
    by_tripod = {n: {k: float(x) for k, x in zip(TRIPOD_KEYS, both[whose == n].mean(axis=0))}
                 for n in ("A", "B") if (whose == n).any()}
    return RunningState(*[float(x) for x in mean], touchdowns=len(a), std=std,
                        by_tripod=by_tripod)


def write_running_state(state: RunningState, path: str | Path, source: str) -> Path:
    return write_text(path, state.to_toml(source), "--write")


STRIDE_MAP_ANGLES_DEG = (45.0, 50.0, 55.0, 60.0, 65.0, 70.0)
"""Slow-swing angles of the leap gait's stride map [deg] (the eq. 20 range around 60)."""


@dataclass(frozen=True)
class LeapStrideMap:
    """Stride length vs slow-swing angle of the leap's robot (current limit applied)."""

    angles_deg: tuple
    strides: tuple
    slope_m_per_deg: float
    offset_m: float
    r_squared: float


LEAP_STRIDE_MAP_S = 7.0
"""Running per slow-swing angle of the leap gait's stride map [s]."""


def measure_leap_stride_map(config: ExperimentConfig, angles_deg=STRIDE_MAP_ANGLES_DEG,
                            duration: float = LEAP_STRIDE_MAP_S,
                            measure_after: float = MEASURE_AFTER_S) -> LeapStrideMap:
    """Plain running at each angle; stride = speed x half period (as ``sim stride-map``)."""
    strides = []
    for a in angles_deg:
        c = config.with_changes(gait={"slow_angle_deg": float(a)})
        sim = RobotSim(c)
        tr = sim.run(duration)
        s = tr.time > measure_after
        x, t = tr.root_qpos[s, 0], tr.time[s]
        strides.append(float((x[-1] - x[0]) / (t[-1] - t[0]) * c.gait.period / 2))
    a, d = np.array(angles_deg, float), np.array(strides)
    k, b = np.polyfit(a, d, 1)
    r2 = 1.0 - float(np.var(d - (k * a + b)) / np.var(d))
    return LeapStrideMap(tuple(angles_deg), tuple(strides), float(k), float(b), r2)
