"""The lab report's figures (``hexleap report``), one function each (matplotlib, Agg): Figs.
10-12 of the paper's Sec. V and the outcomes against the drawn parameters. Each takes the report's trials and
returns what it measured (for the text) after writing its PNG; a figure whose arrays are
missing is not drawn and says so in what it returns."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hexleap.lab import analysis as A

if TYPE_CHECKING:
    from hexleap.lab.report import Trial  # noqa: F401 -- for the annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "axes.spines.top": False, "axes.spines.right": False})
DPI = 130
MEAN_COLOR, MODEL_COLOR = "tab:blue", "tab:red"


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


LABELS = {
    "forward_speed": "forward speed [m/s]", "stride_length": "stride length [m]",
    "pitch_range_deg": "pitch range [deg]", "flight_fraction": "flight fraction [-]",
    "mean_height": "mean COM height [m]", "d_j": "leap distance d_j [m]",
    "first_step_distance": "first step distance [m]",
    "second_step_distance": "second step distance [m]",
    "landing_pitch_deg": "landing pitch [deg]", "second_flight_s": "second flight [s]",
    "heading_change_deg": "heading change, trigger to end [deg] (+ left)",
    "params.ground.friction": "friction coefficient [-]",
    "params.motor.voltage": "supply voltage [V]",
    "params.leg.spring_stiffness": "leg spring stiffness [N m/rad]",
    "trial.start_distance": "start distance [m]", "start_distance": "start distance [m]",
    "hurdle.height": "hurdle height [m]",
}
"""Axis labels with units for the row keys and drawn names the lab knows."""


def label(name: str) -> str:
    return LABELS.get(name, name)


def _colors(values):
    v = np.asarray(values, float)
    lo, hi = np.nanmin(v), np.nanmax(v)
    norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1e-9)
    return plt.cm.viridis(norm(v)), norm


# -- Fig. 10: distance to the obstacle -------------------------------------------------------------


def fig10_distance(trials: list["Trial"], path: Path) -> dict:
    """Distance to the obstacle over time per start distance; d_j against start distance."""
    series, source = [], None
    for tr in trials:
        s = tr.obstacle_distance()
        if s is not None:
            series.append((tr, *s[:2]))
            source = s[2]
    d_j = [(tr.row["start_distance"], tr.row["d_j"]) for tr in trials
           if isinstance(tr.row.get("d_j"), (int, float)) and math.isfinite(tr.row["d_j"])
           and isinstance(tr.row.get("start_distance"), (int, float))]
    out = {"drawn": False, "source": source, "d_j": [d for _, d in d_j]}
    if not series:
        return out
    if d_j:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [2, 1]})
    else:  # nothing to put beside it: the caption and the report's note say d_j is missing
        fig, ax0 = plt.subplots(figsize=(7, 3.6))
        axes = [ax0]
    starts = np.array([tr.row.get("start_distance", np.nan) for tr, _, _ in series], float)
    varied = np.nanmax(starts) > np.nanmin(starts)
    if varied:
        colors, norm = _colors(starts)
    else:  # one start distance: tell the trials apart by colour and a legend
        colors, norm = [plt.cm.tab10(k % 10) for k in range(len(series))], None
    ax = axes[0]
    for (tr, t, d), c in zip(series, colors):
        reach = np.flatnonzero(d <= 0)  # drawn until the obstacle is reached
        end = reach[0] + 1 if len(reach) else len(d)
        ax.plot(t[:end], d[:end], color=c, lw=1.2,
                label=None if varied else f"trial {tr.index}")
        td = tr.row.get("first_touchdown_s")
        if isinstance(tr.row.get("d_j"), (int, float)) and isinstance(td, (int, float)):
            ax.plot([td], [tr.row["d_j"]], "o", color=c, ms=5, mec="k", mew=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance to the obstacle [m]")
    ax.set_ylim(bottom=0)
    how = {"front, markers": "front of the robot to the obstacle, from the markers",
           "rangefinder": "from the rangefinder",
           "COM, markers": "start distance minus the markers' COM travel",
           "COM, simulator state": "start distance minus the true COM travel"}.get(source, source)
    ax.set_title(f"distance to the obstacle, {len(series)} trials\n({how})", fontsize=10)
    if varied:
        sm = plt.cm.ScalarMappable(norm=norm, cmap="viridis")
        fig.colorbar(sm, ax=ax, label="start distance [m]")
    elif len(series) <= 10:
        ax.legend(fontsize=8, loc="upper right")
    if d_j:
        ax = axes[1]
        sd, dj = np.array(d_j).T
        ax.plot(sd, dj, "o", color=MEAN_COLOR)
        ax.axhline(dj.mean(), color="k", lw=0.8)
        if len(dj) > 1:
            ax.axhspan(dj.mean() - dj.std(ddof=1), dj.mean() + dj.std(ddof=1), color="0.85")
        ax.set_xlabel("start distance [m]")
        ax.set_ylabel("leap distance d_j [m]")
        ax.set_title("d_j (mean, ±1 std)")
    _save(fig, path)
    out.update(drawn=True, varied=bool(varied))
    return out


# -- Fig. 11: COM paths, repeatability, flight -----------------------------------------------------

LEAP_VIEW_BEFORE_M = 0.5
"""Fig. 11 of a leap shows the COM from this far before P_A [m] ..."""
LEAP_VIEW_AFTER_M = 0.6
"""... to this far after P_E [m]."""


def fig11_com(trials: list["Trial"], path: Path) -> dict:
    paths, hips, source = [], [], None
    for tr in trials:
        c = tr.com()
        if c is None:
            continue
        t, com, source = c
        paths.append((com[:, 0] - tr.x_reference(t, com), com[:, 2]))
        h = tr.hips()
        if h is not None:
            hips.append((h[1][:, 0] - tr.x_reference(t, com), h[1][:, 2],
                         h[2][:, 0] - tr.x_reference(t, com), h[2][:, 2]))
    out: dict = {"drawn": False, "source": source, "trials": len(paths)}
    if not paths:
        return out
    profile = A.binned_profile(paths)
    out["profile"] = profile
    fits = [(tr, f) for tr in trials for f in [tr.flight_fit()] if f is not None]
    out["fits"] = fits
    ncol = 3 if fits else 2
    fig, axes = plt.subplots(1, ncol, figsize=(4.2 * ncol, 3.6))
    ax = axes[0]
    for x, z in paths:
        ax.plot(x, z, color="0.6", lw=0.6)
    ok = profile.common
    ax.plot(profile.x[ok], profile.mean[ok], color=MEAN_COLOR, lw=1.8, label="mean")
    ax.fill_between(profile.x[ok], (profile.mean - profile.std)[ok],
                    (profile.mean + profile.std)[ok], color=MEAN_COLOR, alpha=0.3,
                    label="±1 std")
    marks = {}
    for k, (key, label) in enumerate((("first_touchdown_s", "P_A"),
                                      ("second_touchdown_s", "P_C"), ("landing_s", "P_E"))):
        xs = [tr.x_at(tr.row[key]) for tr in trials if isinstance(tr.row.get(key), float)]
        xs = [x for x in xs if math.isfinite(x)]
        if xs:
            marks[label] = float(np.mean(xs))
            ax.axvline(marks[label], color="k", lw=0.6, ls=":")
            # staggered: P_A and P_C lie a first step (~0.1-0.3 m) apart
            ax.text(marks[label], 0.02 + 0.08 * k, f" {label}", ha="left", va="bottom",
                    fontsize=8, transform=ax.get_xaxis_transform())
    # the hurdle, where it stands relative to each trial's P_A (mean over the trials)
    rel = [tr.row["obstacle_x"] - tr.x_reference(*tr.com()[:2]) for tr in trials
           if all(isinstance(tr.row.get(k), float) for k in
                  ("obstacle_x", "obstacle_height", "obstacle_depth")) and tr.com() is not None]
    rel = [x for x in rel if math.isfinite(x)]
    if rel:
        tr0 = next(tr for tr in trials if isinstance(tr.row.get("obstacle_height"), float))
        h, w = tr0.row["obstacle_height"], tr0.row["obstacle_depth"]
        ax.add_patch(plt.Rectangle((float(np.mean(rel)), 0.0), w, h, color="tab:red",
                                   alpha=0.6, label=f"hurdle ({100 * h:.1f} cm)"))
        ax.set_ylim(bottom=0.0)
    # a leap: show it, not the whole run-up (P_A is 0 on this axis)
    window = ((-LEAP_VIEW_BEFORE_M, marks["P_E"] + LEAP_VIEW_AFTER_M) if "P_E" in marks
              else None)
    if window:
        ax.set_xlim(*window)
    ax.set_xlabel(trials[0].x_reference_label())
    ax.set_ylabel("COM height [m]")
    ax.set_title(f"COM of {len(paths)} trials ({source.split(',')[0]})")
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[1]
    if hips:
        for k, (name, color) in enumerate((("front", "tab:orange"), ("rear", "tab:green"))):
            these = [(h[2 * k], h[2 * k + 1]) for h in hips]
            for x, z in these:
                ax.plot(x, z, color=color, lw=0.4, alpha=0.35)
            hp = A.binned_profile(these)
            ok = hp.common
            ax.plot(hp.x[ok], hp.mean[ok], color=color, lw=1.8, label=f"{name} hips, mean")
        ax.legend(loc="upper left", fontsize=8)
        if window:
            ax.set_xlim(*window)
        ax.set_xlabel(trials[0].x_reference_label())
        ax.set_ylabel("hip height [m]")
        ax.set_title("front and rear hip paths (thin: each trial)")
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, "hip paths not measured in these trials", ha="center", va="center",
                transform=ax.transAxes)
    if fits:
        ax = axes[2]
        tr, f = fits[0]
        t, com, _ = tr.com()
        sel = (t >= f.t0 - 0.05) & (t <= f.t1 + 0.05)
        ax.plot(t[sel], com[sel, 2], ".", color="0.4", ms=3, label="measured")
        tau = np.linspace(0, f.t1 - f.t0, 100)
        c0, c1, c2 = f.coefficients
        ax.plot(f.t0 + tau, c0 + c1 * tau + c2 * tau ** 2, color=MODEL_COLOR,
                label=f"projectile fit (R = {f.r:.4f})")
        ax.axvspan(f.t0, f.t1, color="0.9", zorder=0)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("COM height [m]")
        ax.set_title(f"flight of trial {tr.index}: g from the fit {f.gravity:.2f} m/s²")
        ax.legend(loc="lower center", fontsize=8)
    _save(fig, path)
    out.update(drawn=True, hips=bool(hips))
    return out


# -- Fig. 12: model against robot ------------------------------------------------------------------


def fig12_model(trial: "Trial", path: Path) -> dict:
    robot = trial.robot_state()
    model = trial.model_state()
    if robot is None or model is None:
        return {"drawn": False}
    t_to = trial.takeoff_time()
    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    panels = [("vx", "forward velocity [m/s]", 1.0), ("vz", "vertical velocity [m/s]", 1.0),
              ("pitch", "pitch [deg] (+ head down)", 180 / math.pi),
              ("pitch_rate", "pitch rate [deg/s]", 180 / math.pi)]
    t0, t1 = model["t"][0] - 0.05, model["t"][-1] + 0.05
    sel = (robot["t"] >= t0) & (robot["t"] <= t1)
    for ax, (key, label, k) in zip(axes.flat, panels):
        ax.plot(robot["t"][sel], k * robot[key][sel], color=MEAN_COLOR, label="robot")
        ax.plot(model["t"], k * model[key], color=MODEL_COLOR, ls="--", label="model")
        if t_to is not None:
            ax.axvline(t_to[0], color="k", lw=0.6, ls=":")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
    axes.flat[0].legend(fontsize=8)
    ax = axes.flat[4]
    ax.plot(robot["x"][sel], robot["z"][sel], color=MEAN_COLOR, label="robot")
    ax.plot(model["x"], model["z"], color=MODEL_COLOR, ls="--", label="model")
    ax.set_xlabel("forward position [m]")
    ax.set_ylabel("COM height [m]")
    ax.set_title("COM path")
    ax = axes.flat[5]
    plate = trial.plate()
    if plate is not None:
        tp, f = plate
        s = (tp >= t0) & (tp <= t1)
        ax.plot(tp[s], f[s, 2], color="k", lw=1, label="vertical")
        ax.plot(tp[s], f[s, 0], color="tab:purple", lw=1, label="fore-aft")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("ground reaction force [N]")
        ax.set_title("force plate (robot)")
        ax.legend(fontsize=8)
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, "ground reaction forces\nnot measured in this trial", ha="center",
                va="center", transform=ax.transAxes)
    fig.suptitle(f"model against robot, trial {trial.index} (robot: {robot['source']}; "
                 "dotted line: the robot's take-off)", fontsize=10)
    _save(fig, path)
    return {"drawn": True, "source": robot["source"], "rates": robot["rates"]}


# -- outcomes against the drawn parameters ---------------------------------------------------------


def fig_parameters(rows: list[dict], drawn: list[str], outcomes: list[str], path: Path) -> bool:
    drawn = [d for d in drawn if any(isinstance(r.get(d), (int, float)) for r in rows)]
    outcomes = [o for o in outcomes if any(isinstance(r.get(o), (int, float)) for r in rows)]
    if not drawn or not outcomes:
        return False
    fig, axes = plt.subplots(len(outcomes), len(drawn), squeeze=False,
                             figsize=(max(3.2 * len(drawn), 6.0), 2.6 * len(outcomes)))
    for i, o in enumerate(outcomes):
        for j, d in enumerate(drawn):
            ax = axes[i, j]
            pts = [(r[d], float(r[o]), r.get("failed")) for r in rows
                   if isinstance(r.get(d), (int, float)) and isinstance(r.get(o), (int, float))]
            ok = [(x, y) for x, y, f in pts if not f]
            bad = [(x, y) for x, y, f in pts if f]
            if ok:
                ax.plot(*zip(*ok), "o", color=MEAN_COLOR, ms=4)
            if bad:
                ax.plot(*zip(*bad), "x", color=MODEL_COLOR, ms=5, label="failed")
                ax.legend(fontsize=7)
            ax.set_xlabel(label(d))
            ax.set_ylabel(label(o))
            ax.ticklabel_format(useOffset=False, axis="both", style="plain")
    fig.suptitle(f"outcomes against the values drawn per trial ({len(rows)} trials, one dot "
                 "each)", fontsize=10)
    _save(fig, path)
    return True
