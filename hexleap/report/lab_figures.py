"""The lab report's figures (``hexleap report``), one function each (matplotlib, Agg): Figs.
10-12 of the paper's Sec. V and the outcomes against the drawn parameters. Each takes the
report's trials and returns what it measured (for the text) after writing its PNG; a figure
whose arrays are missing is not drawn and says so in what it returns."""

from __future__ import annotations

import math
from pathlib import Path
import numpy as np

from hexleap.files import save_figure
from hexleap.lab import analysis as A
from hexleap.report.trial_view import Trial

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "axes.spines.top": False, "axes.spines.right": False})
DPI = 130
MEAN_COLOR, MODEL_COLOR, REPLAY_COLOR = "tab:blue", "tab:red", "tab:green"
"""The robot (a mean), the three-leg model's design, the sagittal model's replay."""


def _save(fig, path: Path, tight: bool = True) -> Path:
    """Lay the figure out (``tight``; a figure made with a layout engine of its own keeps
    it) and write it."""
    if tight:
        fig.tight_layout()
    return save_figure(fig, path, dpi=DPI)


LABELS = {
    "forward_speed": "forward speed [m/s]", "stride_length": "stride length [m]",
    "pitch_range_deg": "pitch range [deg]", "flight_fraction": "flight fraction [-]",
    "mean_height": "mean COM height [m]", "d_j": "leap distance d_j [m]",
    "shell_touched_ground": "shell on the ground",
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


PAPER_COLOR = "tab:purple"
"""The paper's values, in every figure."""


def _paper(paper: dict | None, section: str, key: str) -> float | None:
    v = (paper or {}).get(section, {}).get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def fig10_distance(trials: list[Trial], path: Path, paper: dict | None = None) -> dict:
    """Distance to the obstacle over time per start distance; d_j against start distance,
    with the paper's spread of d_j (its std about our mean) beside ours."""
    series, source = [], None
    for tr in trials:
        s = tr.obstacle_distance()
        if s is not None:
            series.append((tr, *s[:2]))
            source = s[2]
    with_d_j = [tr for tr in trials
                if isinstance(tr.row.get("d_j"), (int, float)) and math.isfinite(tr.row["d_j"])
                and isinstance(tr.row.get("start_distance"), (int, float))]
    d_j = [(tr.row["start_distance"], tr.row["d_j"]) for tr in with_d_j]
    leads = [str(tr.row.get("lead_tripod") or "") for tr in with_d_j]
    # the d_j each plan regulated to (the record's ``regulation.target_d_j``, flattened)
    targets = [t if isinstance(t := tr.row.get("regulation_target_d_j"), (int, float))
               and math.isfinite(t) else None for tr in with_d_j]
    out = {"drawn": False, "source": source, "d_j": [d for _, d in d_j], "targets": targets}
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
        lead = np.array(leads)
        # each lead tripod's leap has its own target (d_j, d_j_b): mark who led
        for who, marker in (("A", "o"), ("B", "s"), ("", "o")):
            sel = lead == who
            if sel.any():
                ax.plot(sd[sel], dj[sel], marker, ls="none", color=MEAN_COLOR if who != "B"
                        else "tab:orange", label=f"led by {who}" if who else None)
        # the distance each lead's plan regulated to (dashed): the spread about it is the
        # regulation's; the raw spread also holds the targets' difference
        aims = sorted({t for t in targets if t is not None})
        for k, aim in enumerate(aims):
            ax.axhline(aim, ls="--", lw=0.9, color="0.35", label=(
                "the plans' targets: " + ", ".join(f"{a:.3f}" for a in aims) + " m")
                if k == 0 else None)
        ax.axhline(dj.mean(), color="k", lw=0.8)
        if len(dj) > 1:
            ax.axhspan(dj.mean() - dj.std(ddof=1), dj.mean() + dj.std(ddof=1), color="0.85",
                       label=f"these trials: ±{dj.std(ddof=1):.4f} m (std)")
        spread = _paper(paper, "stride_regulation", "d_j_std")
        if spread is not None:
            for sign in (-1, 1):
                ax.axhline(dj.mean() + sign * spread, color=PAPER_COLOR, ls=":", lw=1.2,
                           label=f"the paper's robot: ±{spread:.3f} m (std)" if sign > 0
                           else None)
        ax.legend(fontsize=7, loc="lower right")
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


def fig11_com(trials: list[Trial], path: Path, paper: dict | None = None) -> dict:
    """COM paths of every trial, their mean and spread, with the paper's spread of the COM
    height (its std about our mean, per step) and its second step's touch-down height; hip
    paths; one flight against its projectile fit."""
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
    # the paper's spread of the COM height across its five runs, per step, about our mean
    for (a, b), key in ((("P_A", "P_C"), "first_step"), (("P_C", "P_E"), "second_step")):
        std = _paper(paper, key, "vertical_std")
        if std is None or a not in marks or b not in marks:
            continue
        sel = ok & (profile.x >= marks[a]) & (profile.x <= marks[b])
        if sel.any():
            for sign in (-1, 1):
                ax.plot(profile.x[sel], profile.mean[sel] + sign * std, color=PAPER_COLOR,
                        ls=":", lw=1.1, label="the paper's spread (std, per step)"
                        if key == "first_step" and sign > 0 else None)
    z_c = _paper(paper, "second_step", "initial_com_height")
    if z_c is not None and "P_C" in marks:
        ax.plot([marks["P_C"]], [z_c], "D", color=PAPER_COLOR, ms=5,
                label=f"the paper's COM at P_C ({z_c:.3f} m)")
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


GRF_BEFORE_S = 0.02
"""Fig. 12's force panels start this long before the second touch-down [s] ..."""
GRF_AFTER_S = 0.04
"""... and end this long after the later of the two take-offs [s]."""
PLATE_LOAD_MIN_N = 1.0
"""A plate reading below this [N] throughout the force panels' window: it saw no contact."""
PLATE_COLOR = "0.15"


def _tolerances(paper: dict | None) -> dict:
    """The paper's model-robot tolerance per panel quantity (pitch in degrees)."""
    return {"vx": _paper(paper, "model_vs_robot", "final_velocity_difference"),
            "vz": _paper(paper, "model_vs_robot", "final_velocity_difference"),
            "pitch": _paper(paper, "model_vs_robot", "pitch_difference_deg"),
            "z": _paper(paper, "model_vs_robot", "vertical_com_difference")}


def _takeoffs(trial: Trial, robot: dict) -> list[dict]:
    """The robot's take-off states the tolerance is drawn about: each step's from the record
    (the simulator's, at the take-off's physics step), else the one take-off instant the
    trial knows, read off the robot's curves."""
    states = [s for step in ("first", "second") for s in [trial.robot_takeoff_state(step)]
              if s is not None]
    if states:
        return states
    to = trial.takeoff_time()
    if to is None:
        return []
    return [{"t": to[0], **{k: A.value_at(robot["t"], robot[k], to[0])
                            for k in ("vx", "vz", "pitch", "z", "x")}}]


def fig12_model(trial: Trial, path: Path, paper: dict | None = None) -> dict:
    """The model against the robot's trial, both models: the sagittal model's replay of the
    same leap (``replay_*``: each step from the robot's own state, the robot's control) and
    the design the leap came from (``model_*``, each step from the robot's touch-down of
    it). Velocities, pitch, pitch rate on the trial's clock and the COM path, the robot from
    the simulator's state where the trial has it; the paper's model-robot tolerance drawn
    about the robot's state at each take-off; the second step's vertical and fore-aft ground
    reaction forces, robot (force plate), replay and design, from the second touch-down.
    Returns what it drew and the impulses it measured."""
    robot = trial.robot_truth() or trial.robot_state()
    replay, design = trial.replay_state(), trial.model_state()
    if robot is None or (replay is None and design is None):
        return {"drawn": False}
    # the design runs this sequence from its own approach, or is another leap altogether
    design_label = ("model: the design (this sequence, from the design's own approach)"
                    if trial.row.get("model_design_is_sequence") is True
                    else "model: the design (another leap)")
    fig = plt.figure(figsize=(13, 7.6), layout="constrained")
    gs = fig.add_gridspec(2, 12)
    top = [fig.add_subplot(gs[0, 3 * k:3 * k + 3]) for k in range(4)]
    bottom = [fig.add_subplot(gs[1, 4 * k:4 * k + 4]) for k in range(3)]
    panels = [("vx", "forward velocity [m/s]", 1.0), ("vz", "vertical velocity [m/s]", 1.0),
              ("pitch", "pitch [deg] (+ head down)", 180 / math.pi),
              ("pitch_rate", "pitch rate [deg/s]", 180 / math.pi)]
    lines = [m for m in (replay, design) if m is not None]
    t0 = min(float(np.nanmin(m["t"])) for m in lines) - 0.05
    t1 = max(float(np.nanmax(m["t"])) for m in lines) + 0.05
    sel = (robot["t"] >= t0) & (robot["t"] <= t1)
    tol = _tolerances(paper)
    takeoffs = _takeoffs(trial, robot)
    tol_drawn = False
    robot_label = f"robot ({robot['source']})"
    for ax, (key, name, k) in zip(top, panels):
        ax.plot(robot["t"][sel], k * robot[key][sel], color=MEAN_COLOR, lw=2.8, alpha=0.55,
                label=robot_label)
        if replay is not None:
            ax.plot(replay["t"], k * replay[key], color=REPLAY_COLOR, lw=1.3,
                    label="model: its replay of this leap")
        if design is not None:
            ax.plot(design["t"], k * design[key], color=MODEL_COLOR, ls="--", lw=1.1,
                    label=design_label)
        for to in takeoffs:
            ax.axvline(to["t"], color="k", lw=0.6, ls=":")
            if tol.get(key) is not None and key in to:  # pitch's tolerance is in degrees
                ax.errorbar([to["t"]], [k * to[key]], yerr=[tol[key]], color=PAPER_COLOR,
                            capsize=4, lw=1.6, zorder=5,
                            label="the paper's model-robot tolerance at take-off")
                tol_drawn = True
        ax.set_xlim(t0, t1)
        ax.set_xlabel("trial time [s]")
        ax.set_ylabel(name)
    ax = bottom[0]
    ax.plot(robot["x"][sel], robot["z"][sel], color=MEAN_COLOR, lw=2.8, alpha=0.55,
            label="robot")
    if replay is not None:
        ax.plot(replay["x"], replay["z"], color=REPLAY_COLOR, lw=1.3, label="replay")
    if design is not None:
        ax.plot(design["x"], design["z"], color=MODEL_COLOR, ls="--", lw=1.1, label="design")
    if tol["z"] is not None:
        for to in takeoffs:
            x = to.get("x", A.value_at(robot["t"], robot["x"], to["t"]))
            ax.errorbar([x], [to["z"]], yerr=[tol["z"]], color=PAPER_COLOR, capsize=4, lw=1.6,
                        zorder=5)
    ax.set_xlabel("forward position [m]")
    ax.set_ylabel("COM height [m]")
    ax.set_title("COM path" + (f" (purple: ±{tol['z']:g} m at take-off)" if tol["z"] else ""),
                 fontsize=9)
    grf = _fig12_forces(trial, bottom[1], bottom[2], replay)
    handles, labels = top[0].get_legend_handles_labels()
    seen = dict(zip(labels, handles))
    fig.legend(seen.values(), seen.keys(), loc="outside lower center", ncol=len(seen),
               fontsize=8.5, frameon=False)
    seq = trial.row.get("leap_sequence")
    same = trial.row.get("model_design_is_sequence")
    ran = (f"the design is NOT the leap the robot ran ({seq}): design - robot = "
           "refinement + model error; the replay runs the robot's own leap" if same is False
           and seq else "the robot ran the design's own sequence" if same is True else "")
    fig.suptitle(f"Fig. 12: model against robot, trial {trial.index}; dotted: the robot's "
                 "take-offs" + (f"\n{ran}" if ran else ""), fontsize=10)
    _save(fig, path, tight=False)
    return {"drawn": True, "source": robot["source"], "rates": robot["rates"], "grf": grf,
            "tolerance": tol_drawn, "replay": replay is not None, "design": design is not None}


def _fig12_forces(trial: Trial, ax_z, ax_x, replay: dict | None = None) -> dict:
    """The second step's ground reaction forces on two axes (vertical, fore-aft), robot's
    plate solid, the replay's (the floor's whole force on the model) and the design's
    dashed, from the second touch-down P_C; what was drawn and measured."""
    g = trial.second_step_grf()
    if g is None:
        for ax in (ax_z, ax_x):
            ax.axis("off")
        ax_z.text(0.5, 0.5, "ground reaction forces not measured\nand not predicted in this "
                  "trial", ha="center", va="center", transform=ax_z.transAxes)
        return {"drawn": False}
    ends = [e for e in (g["robot_takeoff"], g["model_takeoff"]) if e is not None]
    lo, hi = -GRF_BEFORE_S, (max(ends) if ends else 0.1) + GRF_AFTER_S
    out: dict = {"drawn": True, "plate_sees": False, "model": g["model"] is not None}
    out.update({k: g[k] for k in ("plate_impulse", "needed_impulse", "model_impulse",
                                  "velocity_source") if k in g})
    plate = g["plate"]
    if plate is not None:
        tp, f = plate
        s = (tp >= lo) & (tp <= hi)
        out["plate_sees"] = bool(s.any() and np.abs(f[s, 2]).max() >= PLATE_LOAD_MIN_N)
    share = ""
    if out["plate_sees"]:
        rate = 1.0 / float(np.median(np.diff(tp)))
        share = f" ({rate:.0f} Hz, each sample its period's mean)"
        if g.get("needed_impulse"):
            out["plate_share"] = g["plate_impulse"] / g["needed_impulse"]
            share += (f"\nit weighed {100 * out['plate_share']:.0f} % of the step's vertical "
                      "impulse")
    weight = trial.mass() * A.G
    for ax, k, mk, name in ((ax_z, 2, 1, "vertical"), (ax_x, 0, 2, "fore-aft (+ forward)")):
        if out["plate_sees"]:
            ax.plot(1e3 * tp[s], f[s, k], color=PLATE_COLOR, lw=1.1,
                    label=f"robot: force plate{share}")
        if g["model"] is not None:
            tm = g["model"][0]
            # keep the NaN rows between the model's steps, so the line breaks there
            sm = ((tm >= lo) & (tm <= hi)) | np.isnan(tm)
            jump = g.get("model_touchdown_impulse", 0.0)
            impact = (f"\n+ {jump:.2f} N s at P_C: its legs' touch-down impact" if
                      k == 2 and jump > 0.0 else "")
            ax.plot(1e3 * tm[sm], g["model"][mk][sm], color=MODEL_COLOR, ls="--", lw=1.1,
                    label="model: the design's second step\n(sum of its legs' forces)" + impact)
        if replay is not None and "grf_vertical" in replay:
            tr = replay["t"] - g["t_c"]
            sr = ((tr >= lo) & (tr <= hi)) | np.isnan(tr)
            ax.plot(1e3 * tr[sr], replay["grf_vertical" if k == 2 else "grf_fore_aft"][sr],
                    color=REPLAY_COLOR, lw=1.2,
                    label="model: its replay (the floor's whole force,\nmean over each 2 ms "
                    "tick)")
            t_rep = trial._time("replay_takeoff_second_t")
            if t_rep is not None:
                ax.axvline(1e3 * (t_rep - g["t_c"]), color=REPLAY_COLOR, lw=0.6, ls=":")
        if g["robot_takeoff"] is not None:
            ax.axvline(1e3 * g["robot_takeoff"], color="k", lw=0.6, ls=":")
        if g["model_takeoff"] is not None:
            ax.axvline(1e3 * g["model_takeoff"], color=MODEL_COLOR, lw=0.6, ls=":")
        ax.axvline(0.0, color="0.5", lw=0.6)
        ax.set_xlim(1e3 * lo, 1e3 * hi)
        ax.set_xlabel("time from the second touch-down P_C [ms]")
        ax.set_ylabel(f"{name} ground reaction force [N]")
    top = max([weight] + [float(np.nanmax(line.get_ydata())) for line in ax_z.get_lines()
                          if len(line.get_ydata())])
    ax_z.set_ylim(top=1.8 * top)  # room for the legend (six lines) above the curves
    ax_z.axhline(weight, color="0.6", lw=0.6, ls="-.")
    # at the right, after the take-off: no curve there to cross the words
    ax_z.text(1e3 * hi, weight, "body weight ", fontsize=7, va="bottom", ha="right",
              color="0.4")
    ax_z.set_title("second step: vertical GRF on the robot", fontsize=9)
    ax_x.set_title("second step: fore-aft GRF on the robot (lines as left)", fontsize=9)
    ax_z.legend(fontsize=7, loc="upper right")
    if not out["plate_sees"]:
        where = ""
        if "plate_center_x" in trial.row and "plate_size_x" in trial.row:
            where = (f" (plate centred at x = {trial.row['plate_center_x']:.3f} m, "
                     f"{trial.row['plate_size_x']:.2f} m fore-aft)")
        msg = ("the force plate saw no contact in the second step" + where
               if plate is not None else "no force plate in this trial")
        for ax in (ax_z, ax_x):
            ax.text(0.5, 0.5, msg + ":\nonly the model is drawn", ha="center", va="center",
                    transform=ax.transAxes, fontsize=8, color="tab:red",
                    bbox=dict(fc="white", ec="tab:red", lw=0.6))
    return out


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
