"""The paper's Sec. III studies of the three-leg model, run from a TOML config.

Two kinds of study:

* ``leap_sweep`` (Figs. 3, 4, 6): one base touch-down state, one key varied over a list; every
  leap is simulated, a CSV gets one row per case and a PNG shows forward and vertical velocity,
  pitch and the COM trajectory against time, with take-off (red) and landing (magenta) dots
  as in the paper's figures.
* ``leg_forces`` (Fig. 5): horizontal and vertical hip force of one leg against its absolute
  leg angle, at fixed spring deflections and a fixed motor torque (the leg statics alone).

A config is the default plus a short diff, for example::

    [study]
    kind = "leap_sweep"
    title = "Fig. 4: second step, initial pitch varied"
    step = 2
    [study.base]
    z0 = 0.095
    pitch_deg = -10.0
    [study.vary]
    pitch_deg = [-7.0, -8.0, -9.0, -10.0, -11.0, -12.0]

The parameter file, if not the package default, is named as in every config: a top-level
``params = "path"`` (relative to the config) before the first table.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexleap.config_tables import check_number, params_file
from hexleap.errors import HexleapError
from hexleap.model.leap import LeapResult, simulate_leap, touchdown_state
from hexleap.model.leg import LegGeometry, ground_force
from hexleap.params import RobotParams, load_params
from hexleap.files import output_dir, read_toml

_BASE_KEYS = {"z0", "pitch_deg", "vx", "vz", "pitch_rate_deg_s", "voltage"}
_STUDY_KEYS = {
    "leap_sweep": {"kind", "title", "step", "mode", "base", "vary"},
    "leg_forces": {"kind", "title", "leg_angle_deg_range", "deflections_deg", "torque",
                   "legs_per_model_leg"},
}
"""The keys each kind of [study] table takes; any other key is an error, never ignored."""


@dataclass(frozen=True)
class LeapCase:
    z0: float
    pitch_deg: float
    vx: float
    vz: float
    pitch_rate_deg_s: float = 0.0
    voltage: float | None = None

    def run(self, params: RobotParams, step: int, mode: str = "physical") -> LeapResult:
        td = touchdown_state(self.z0, self.pitch_deg, self.vx, self.vz, self.pitch_rate_deg_s)
        return simulate_leap(params, td, step=step, voltage=self.voltage, mode=mode)


def _chained(case: LeapCase, first: LeapResult, keep_rate: bool) -> LeapCase:
    """``case`` with the velocity (and, unless the config sets it, the pitch rate) the first
    flight brings to the case's own touch-down height."""
    from dataclasses import replace

    from hexleap.model.two_step import second_touchdown_state
    td = second_touchdown_state(first, case.z0, case.pitch_deg)
    rate = case.pitch_rate_deg_s if keep_rate else math.degrees(td.pitch_rate)
    return replace(case, vx=td.vx, vz=td.vz, pitch_rate_deg_s=rate)


def read_config(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    cfg = read_toml(path, "study config")
    if "study" not in cfg:
        raise HexleapError(f"{path}: missing [study] table")
    unknown = set(cfg) - {"study", "params"}
    if unknown:
        raise HexleapError(f"{path}: unknown table(s) {sorted(unknown)}; known: study, "
                           'and a top-level params = "file"')
    return cfg


def run_study(config: str | Path, out_dir: str | Path) -> dict[str, Path]:
    """Run the study in ``config``; write ``<name>.csv`` and ``<name>.png`` in ``out_dir``."""
    config = Path(config)
    cfg = read_config(config)
    try:
        params = load_params(params_file(cfg, config.parent))
    except HexleapError as exc:
        raise HexleapError(f"{config}: {exc}") from None
    study = _table("[study]", cfg["study"])
    kind = study.get("kind")
    known = _STUDY_KEYS.get(kind)
    if known is not None and set(study) - known:
        raise HexleapError(f"{config}: unknown key(s) {sorted(set(study) - known)} in [study] "
                           f"(kind {kind!r}); known: {sorted(known)}")
    out = output_dir(out_dir)
    name = config.stem
    if kind == "leap_sweep":
        return _leap_sweep(params, study, out, name)
    if kind == "leg_forces":
        return _leg_forces(params, study, out, name)
    raise HexleapError(f"{config}: [study] kind = {kind!r}; known: 'leap_sweep', 'leg_forces'")


def _number(where: str, v) -> float:
    return float(check_number(where, v))


def _table(where: str, v) -> dict:
    if not isinstance(v, dict):
        raise HexleapError(f"{where} must be a table, got {v!r}")
    return v


def _leap_sweep(params: RobotParams, study: dict, out: Path, name: str) -> dict[str, Path]:
    step = study.get("step", 1)
    if step not in (1, 2) or isinstance(step, bool):
        raise HexleapError(f"[study] step = {step!r} must be 1 or 2")
    from hexleap.model.stance_dynamics import MODES
    mode = study.get("mode", "physical")
    if mode not in MODES:
        raise HexleapError(f"[study] mode = {mode!r}; known: {', '.join(MODES)}")
    base = {k: _number(f"[study.base] {k}", v)
            for k, v in _table("[study.base]", study.get("base", {})).items()}
    bad = set(base) - _BASE_KEYS
    if bad:
        raise HexleapError(f"[study.base] unknown key(s) {sorted(bad)}; known: {sorted(_BASE_KEYS)}")
    first = None
    if step == 2 and not {"vx", "vz"} & set(base):
        # the second step of the two-step leap: each case's body arrives with the first
        # flight's velocity and pitch rate where its COM falls to that case's z0
        # (hexleap.model.two_step.second_touchdown_state)
        from hexleap.model.two_step import first_step
        first = first_step(params, mode=mode)
        if not first.ok:
            raise HexleapError(f"the first step of the two-step leap is not clean "
                               f"({first.reason}): give [study.base] vx and vz")
    if first is not None:
        from hexleap.model.two_step import second_touchdown_state
        td = second_touchdown_state(first, base.get("z0", 0.095))
        base["vx"], base["vz"] = td.vx, td.vz   # for the title; each case is chained itself
    base.setdefault("vx", params.running.forward_speed)
    base.setdefault("vz", params.running.vertical_speed)
    base.setdefault("pitch_deg", 0.0)
    vary = _table("[study.vary]", study.get("vary", {}))
    if len(vary) != 1:
        raise HexleapError("[study.vary] must name exactly one key with a list of values")
    (key, values), = vary.items()
    if not isinstance(values, list) or not values:
        raise HexleapError(f"[study.vary] {key} = {values!r} must be a non-empty list")
    values = [_number(f"[study.vary] {key}", v) for v in values]
    if key not in _BASE_KEYS:
        raise HexleapError(f"[study.vary] {key!r} is not a touch-down key; known: {sorted(_BASE_KEYS)}")
    if "z0" not in base and key != "z0":
        raise HexleapError("[study.base] needs z0 (COM height at touch-down, m)")
    rows, results = [], []
    for v in values:
        case = LeapCase(**{**base, key: float(v)})
        try:
            if first is not None:
                case = _chained(case, first, "pitch_rate_deg_s" in base or
                                key == "pitch_rate_deg_s")
            res = case.run(params, step, mode)
        except Exception as exc:  # a failing case is recorded with its reason, never fatal
            reason = str(exc) if isinstance(exc, HexleapError) else f"{type(exc).__name__}: {exc}"
            rows.append({key: v, "ok": False, "reason": reason})
            results.append((v, None))
            continue
        s = res.summary()
        row = {key: v, "mode": mode, "ok": s["ok"], "reason": s["reason"]}
        row.update({f"liftoff_{k}_s": val for k, val in s["liftoff_s"].items()})
        row.update({f"takeoff_{k}": val for k, val in s["takeoff"].items()})
        for k in ("apex_z", "flight_distance", "step_distance", "landing_pitch_deg",
                  "motor_work_j", "peak_friction_ratio"):
            row[k] = s[k]
        rows.append(row)
        results.append((v, res))
    csv_path = out / f"{name}.csv"
    _write_csv(csv_path, rows)
    png_path = out / f"{name}.png"
    _plot_sweep(png_path, study.get("title", name) + f" [{mode} mode] (touch-down vx "
                f"{base['vx']:.2f}, vz {base['vz']:.2f} m/s)", key, results, step)
    return {"csv": csv_path, "png": png_path}


def _write_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


_UNITS = {"z0": "m", "pitch_deg": "deg", "vx": "m/s", "vz": "m/s", "voltage": "V",
          "pitch_rate_deg_s": "deg/s"}


def _plot_sweep(path: Path, title: str, key: str, results, step: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    cmap = plt.get_cmap("viridis")
    n = max(1, len(results) - 1)
    for j, (v, res) in enumerate(results):
        if res is None or len(res.t) == 0:
            continue
        col = cmap(j / n)
        tf, yf = res.flight(60)
        t = np.concatenate([res.t, tf]) * 1e3
        y = np.vstack([res.y, yf]) if len(yf) else res.y
        label = f"{key} = {v:g} {_UNITS.get(key, '')}" + ("" if res.ok else " (not clean)")
        ax[0, 0].plot(t, y[:, 3], color=col, label=label)
        ax[0, 1].plot(t, y[:, 4], color=col)
        ax[1, 0].plot(t, np.degrees(y[:, 2]), color=col)
        ax[1, 1].plot(y[:, 0], y[:, 1], color=col)
        k = len(res.t) - 1
        # red dot: take-off; black cross: the stance stopped without one (see the CSV reason)
        mk, mc = ("o", "red") if res.takeoff else ("x", "black")
        for a, yy in ((ax[0, 0], y[:, 3]), (ax[0, 1], y[:, 4]),
                      (ax[1, 0], np.degrees(y[:, 2]))):
            a.plot(t[k], yy[k], mk, color=mc, ms=5)
            if res.ok:
                a.plot(t[-1], yy[-1], "o", color="magenta", ms=5)
        ax[1, 1].plot(y[k, 0], y[k, 1], mk, color=mc, ms=5)
        if res.ok:
            ax[1, 1].plot(y[-1, 0], y[-1, 1], "o", color="magenta", ms=5)
    ax[0, 0].set(xlabel="time from touch-down [ms]", ylabel="forward velocity [m/s]")
    ax[0, 1].set(xlabel="time from touch-down [ms]", ylabel="vertical velocity [m/s]")
    ax[1, 0].set(xlabel="time from touch-down [ms]", ylabel="body pitch [deg] (negative = head up)")
    ax[1, 1].set(xlabel="COM x [m]", ylabel="COM z [m]")
    for a in ax.flat:
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    fig.suptitle(f"{title}\n(step {step}; red: take-off, magenta: landing = COM back at its "
                 "touch-down height; black x: stance ended without a clean take-off)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def leg_forces(params: RobotParams, leg_angles_deg, deflection_deg: float,
               torque: float, legs: int = 1) -> np.ndarray:
    """Hip force (f, N) of one leg held at absolute angle beta with deflection delta.

    Rows: [beta_deg, f, N]. Fig. 5's question: how the split between horizontal and vertical
    force changes with the leg's absolute angle (so with body pitch and COM height).
    """
    g = LegGeometry.from_params(params).as_array()
    k = legs * params.leg.spring_stiffness
    d = math.radians(deflection_deg)
    rows = []
    for b in leg_angles_deg:
        beta = math.radians(b)
        f, n = ground_force(g, beta, beta + d, torque, k, 0.0)
        rows.append((b, f, n))
    return np.array(rows)


def _leg_forces(params: RobotParams, study: dict, out: Path, name: str) -> dict[str, Path]:
    rng = study.get("leg_angle_deg_range", [-70.0, 0.1, 1.0])
    if not (isinstance(rng, list) and len(rng) == 3):
        raise HexleapError(f"[study] leg_angle_deg_range = {rng!r} must be [start, stop, step]")
    start, stop, inc = (_number("[study] leg_angle_deg_range", v) for v in rng)
    if inc <= 0 or stop <= start:
        raise HexleapError(f"[study] leg_angle_deg_range = {rng!r} must rise: start < stop, "
                           "step > 0")
    angles = np.arange(start, stop, inc)
    deflections = study.get("deflections_deg", [5.0, 10.0, 20.0])
    if not isinstance(deflections, list) or not deflections:
        raise HexleapError(f"[study] deflections_deg = {deflections!r} must be a non-empty list")
    deflections = [_number("[study] deflections_deg", d) for d in deflections]
    torque = _number("[study] torque", study.get("torque", 0.0))
    legs = study.get("legs_per_model_leg", 1)
    if legs not in (1, 2) or isinstance(legs, bool):
        raise HexleapError(f"[study] legs_per_model_leg = {legs!r} must be 1 or 2")
    rows = []
    curves = {}
    for d in deflections:
        data = leg_forces(params, angles, d, torque, legs)
        curves[d] = data
        for b, f, n in data:
            rows.append({"deflection_deg": d, "leg_angle_deg": b, "f": f, "N": n})
    csv_path = out / f"{name}.csv"
    _write_csv(csv_path, rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    cmap = plt.get_cmap("viridis")
    for j, (d, data) in enumerate(curves.items()):
        col = cmap(j / max(1, len(curves) - 1))
        ax.plot(data[:, 0], np.abs(data[:, 1]), "--", color=col,
                label=f"|horizontal|, compression {d:g} deg")
        ax.plot(data[:, 0], np.abs(data[:, 2]), "-", color=col,
                label=f"|vertical|, compression {d:g} deg")
    ax.set(xlabel="absolute leg angle phi + alpha [deg] (negative = leg reaching forward)",
           ylabel="force magnitude [N]")
    ax.set_title(study.get("title", name) + f"\n(motor torque {torque:g} N m)", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png_path = out / f"{name}.png"
    fig.savefig(png_path, dpi=110)
    plt.close(fig)
    return {"csv": csv_path, "png": png_path}
