"""A synthetic trial kind (``[trial] kind = "synthetic"``): no physics, known answers.

The body runs level at ``speed`` toward an obstacle ``start_distance`` ahead, starts its leap
when the obstacle is ``d_j`` away (P_A), takes off ``takeoff_delay`` later and flies a
projectile (gravity ``G``) until it is back at the running height. Markers see the COM with
Gaussian noise; the force plate the ground's force (weight, and the push's acceleration); the
"model" is the true state plus stated offsets, its ground force the push's scaled. So the batch
and the report can be tested against closed forms: a projectile fit of the flight gives R close
to 1, the model-robot differences at take-off are the offsets, the plate weighs the push's
whole impulse, the success count is what the config says.

Settings come from the experiment table ``[synthetic]`` (``[set] "synthetic.KEY"`` or
``[vary]``); every key has a default (:class:`SyntheticSettings`).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from hexleap.config_tables import check_fields, check_number, from_table, setting
from hexleap.errors import HexleapError
from hexleap.lab.trial import TrialOutcome, TrialSpec

G = 9.81  # m/s^2
SECTION = "synthetic"


@dataclass(frozen=True)
class SyntheticSettings:
    """The ``[synthetic]`` table: what the synthetic trial is made of, with known answers."""

    speed: float = setting(1.0, "Running speed.", unit="m/s", lo=0.0, lo_open=True)
    height: float = setting(0.145, "COM height while running.", unit="m", lo=0.0)
    d_j: float = setting(0.5, "Distance to the obstacle where the leap starts.", unit="m")
    d_j_std: float = setting(0.0, "Trial-to-trial spread of d_j.", unit="m", lo=0.0)
    takeoff_delay: float = setting(0.2, "P_A to take-off.", unit="s", lo=0.0)
    vz: float = setting(1.2, "Vertical take-off speed.", unit="m/s", lo=0.0, lo_open=True)
    vz_std: float = setting(0.0, "Its trial-to-trial spread.", unit="m/s", lo=0.0)
    push: float = setting(0.07, "The last stance: vertical speed ramps from 0 to vz.",
                          unit="s", lo=0.0, lo_open=True)
    pitch_rate: float = setting(0.5, "Pitch rate in flight.", unit="rad/s")
    marker_noise: float = setting(0.001, "Std of each marker coordinate.", unit="m", lo=0.0)
    marker_rate: float = setting(250.0, "Marker rate.", unit="Hz", lo=0.0, lo_open=True)
    sim_rate: float = setting(500.0, "Simulator-state rate.", unit="Hz", lo=0.0, lo_open=True)
    mass: float = setting(6.2, "What the force plate weighs.", unit="kg", lo=0.0)
    model_dvx: float = setting(0.1, "Model minus robot forward speed at take-off.", unit="m/s")
    model_dpitch_deg: float = setting(3.0, "Model minus robot pitch at take-off.", unit="deg")
    model_dz: float = setting(0.01, "Model minus robot COM height at take-off.", unit="m")
    model_grf_scale: float = setting(1.2, "Model's vertical ground reaction force over the "
                                     "robot's.", lo=0.0)
    sleep_s: float = setting(0.0, "Wall seconds per trial (to test killing a batch).",
                             unit="s", lo=0.0)

    def __post_init__(self) -> None:
        check_fields(self, SECTION)


_INDEX_LISTS = ("not_cleared", "raise_in")
"""Trial-index lists of the table: trials that hit the obstacle, trials whose run raises."""


def settings(spec: TrialSpec) -> dict:
    """The spec's ``[synthetic]`` table checked, as a dict with every key (defaults filled)."""
    table = dict(spec.experiment.get(SECTION, {}))
    lists = {k: table.pop(k, []) for k in _INDEX_LISTS}
    for key, value in lists.items():
        if not isinstance(value, list):
            raise HexleapError(f"[{SECTION}] {key} = {value!r} must be a list of trial indices")
        for i, v in enumerate(value):
            check_number(f"[{SECTION}] {key}[{i}]", v, lo=0, integer=True)
    return {**asdict(from_table(SyntheticSettings, table, SECTION)), **lists}


def validate(spec: TrialSpec) -> None:
    if spec.params_overrides:
        section = next(iter(spec.params_overrides))
        key = next(iter(spec.params_overrides[section]), "")
        raise HexleapError(f"'params.{section}.{key}': a synthetic trial has no robot, its "
                           f"parameters change nothing (its settings are '{SECTION}.KEY')")
    settings(spec)


def run(spec: TrialSpec) -> TrialOutcome:
    s = settings(spec)
    if s["sleep_s"]:
        time.sleep(s["sleep_s"])
    if spec.index in s["raise_in"]:
        raise RuntimeError(f"synthetic failure in trial {spec.index}")
    rng = np.random.default_rng(spec.seed)
    v, h = s["speed"], s["height"]
    d_j = s["d_j"] + s["d_j_std"] * rng.standard_normal()
    vz = s["vz"] + s["vz_std"] * rng.standard_normal()
    t_a = (spec.start_distance - d_j) / v
    t_to = t_a + s["takeoff_delay"]
    push = s["push"]
    a_push = vz / push  # constant upward acceleration of the last stance
    z_to = h + 0.5 * vz * push  # height at take-off
    t_land = t_to + (vz + math.sqrt(vz * vz + 2 * G * (z_to - h))) / G
    t_end = min(spec.duration, t_land + 0.3)

    def truth(t):
        """x, z, pitch, vz, airborne at times t."""
        fly = (t > t_to) & (t < t_land)
        pushing = (t > t_to - push) & (t <= t_to)
        tau = np.where(fly, t - t_to, 0.0)
        tp = np.where(pushing, t - (t_to - push), 0.0)
        x = v * t
        z = np.where(fly, z_to + vz * tau - 0.5 * G * tau ** 2,
                     np.where(pushing, h + 0.5 * a_push * tp ** 2, h))
        vzt = np.where(fly, vz - G * tau, np.where(pushing, a_push * tp, 0.0))
        pitch = np.where(fly, s["pitch_rate"] * tau, 0.0)
        return x, z, pitch, vzt, fly

    ts = np.arange(1, int(t_end * s["sim_rate"]) + 1) / s["sim_rate"]
    x, z, pitch, vz_s, fly = truth(ts)
    tm = np.arange(0, int(t_end * s["marker_rate"]) + 1) / s["marker_rate"]
    xm, zm, pm, _, _ = truth(tm)
    com_m = np.stack([xm, np.zeros_like(xm), zm], axis=1)
    com_m = com_m + s["marker_noise"] * rng.standard_normal(com_m.shape)
    tp = np.arange(0, int(t_end * 1000) + 1) / 1000.0
    fly_p = truth(tp)[4]
    pushing_p = (tp > t_to - push) & (tp <= t_to)
    plate = np.zeros((len(tp), 3))
    # the ground carries the weight, and during the push the vertical acceleration too
    plate[:, 2] = np.where(fly_p, 0.0, s["mass"] * (G + np.where(pushing_p, a_push, 0.0)))
    tmod = ts[(ts >= t_to - push) & (ts <= t_land)]
    xo, zo, po, vzo, flo = truth(tmod)
    row = {**spec.row(), "cleared": spec.index not in s["not_cleared"], "d_j": float(d_j),
           "first_touchdown_s": float(t_a), "second_touchdown_s": float(t_to - push),
           "second_takeoff_s": float(t_to), "landing_s": float(t_land), "takeoff_vz": float(vz),
           "duration": float(t_end), "robot_mass": float(s["mass"]),
           "design_takeoff_second_t": float(push)}
    arrays = {
        "sim_time_s": ts, "sim_com": np.stack([x, 0 * x, z], axis=1), "sim_pitch": pitch,
        "sim_contacts": np.where(fly, 0, 3),
        "sim_vx": np.full_like(ts, v), "sim_vz": vz_s,
        "markers_time_s": tm, "markers_com": com_m, "markers_pitch": pm,
        "markers_hip_front": com_m + [0.15, 0, 0], "markers_hip_rear": com_m - [0.15, 0, 0],
        "plate_time_s": tp, "plate_force": plate,
        "range_time_s": ts, "range_m": np.maximum(spec.start_distance - x, 0.0),
        "model_time_s": tmod, "model_x": xo, "model_z": zo + s["model_dz"],
        "model_pitch": po + math.radians(s["model_dpitch_deg"]),
        "model_vx": np.full_like(tmod, v + s["model_dvx"]), "model_vz": vzo,
        "model_pitch_rate": np.where(flo, s["pitch_rate"], 0.0),
        # the model's force: the push's (from P_C, where the model's step starts) scaled
        "model_grf_time_s": tmod,
        "model_grf_vertical": np.where(flo, 0.0, s["model_grf_scale"] * s["mass"] * (G + a_push)),
        "model_grf_fore_aft": np.zeros_like(tmod),
    }
    return TrialOutcome(row, arrays)
