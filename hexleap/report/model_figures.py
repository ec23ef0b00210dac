"""Figures of the three-leg model's Sec. III studies (``hexleap model study``): Figs. 3, 4 and
6 (leap sweeps) and Fig. 5 (leg forces), drawn from what :mod:`hexleap.model.studies`
computed."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hexleap.files import save_figure  # noqa: E402
from hexleap.model.stance_integrator import DIVERGED_SPEED
from hexleap.model.stance_dynamics import PITCH_RATE, VX, VZ  # noqa: E402
from hexleap.model.studies import StudyOutput  # noqa: E402


def plot_study(study: StudyOutput) -> Path:
    """The study's figure, at ``study.png``."""
    c = study.curves
    if study.kind == "leap_sweep":
        return plot_leap_sweep(study.png, study.title, c["key"], c["unit"], c["results"],
                               c["step"])
    return plot_leg_forces(study.png, study.title, c["curves"])


def plot_leap_sweep(path: Path, title: str, key: str, unit: str, results, step: int) -> Path:
    """Figs. 3, 4, 6: forward and vertical velocity, pitch and the COM path of each case
    (``results``: (value, LeapResult or None)), take-off and landing marked."""
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    impacts = False
    cmap = plt.get_cmap("viridis")
    n = max(1, len(results) - 1)
    for j, (v, res) in enumerate(results):
        col = cmap(j / n)
        label = f"{key} = {v:g} {unit}"
        if res is None or len(res.t) == 0:
            ax[0, 0].plot([], [], color=col, ls=":", label=label + " (no stance: the CSV says why)")
            continue
        if np.abs(res.y[:, [VX, VZ, PITCH_RATE]]).max() > DIVERGED_SPEED:
            # a diverged stance (leap.DIVERGED_SPEED): drawn, it would flatten every curve
            ax[0, 0].plot([], [], color=col, label=label + " (diverged: not drawn)")
            continue
        tf, yf = res.flight(60)
        t = np.concatenate([res.t, tf]) * 1e3
        y = np.vstack([res.y, yf]) if len(yf) else res.y
        ax[0, 0].plot(t, y[:, 3], color=col, label=label + ("" if res.ok else " (not clean)"))
        ax[0, 1].plot(t, y[:, 4], color=col)
        if res.touchdown_impact["energy_lost_j"] > 0.0:
            # the velocity before the touch-down impact, joined to the first record (after)
            impacts = True
            for a, before, c in ((ax[0, 0], res.touchdown.vx, VX), (ax[0, 1], res.touchdown.vz, VZ)):
                a.plot([0.0, 0.0], [before, res.y[0, c]], ":", color=col, lw=1.0)
                a.plot(0.0, before, "o", mfc="none", color=col, ms=5)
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
    note = ("\nopen circle: the velocity before the touch-down impact (legs held), dotted to "
            "the velocity after it" if impacts else "")
    fig.suptitle(f"{title}\n(step {step}; red: take-off, magenta: landing = COM back at its "
                 f"touch-down height; black x: stance ended without a clean take-off{note})",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def plot_leg_forces(path: Path, title: str, curves: dict[float, np.ndarray]) -> Path:
    """Fig. 5: |horizontal| and |vertical| hip force against the absolute leg angle, one pair
    of curves per spring compression (rows of each curve: leg angle, f, N)."""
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
    ax.set_title(title, fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)
