"""Every figure (PNG) of the robot side: the leg calibration (Fig. 9) and the stride map
(eq. 20). Each function takes measured results and a path, and only draws."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hexleap.files import save_figure

if TYPE_CHECKING:  # results only; drawing needs no simulation
    from hexleap.sim.plate_test import PlateTest
    from hexleap.sim.stride_map import StrideMeasurement


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_leg_calibration(tests: dict[str, "PlateTest"], path) -> None:
    """Plate force against leg deflection, MuJoCo (o) vs the three-leg model (-), one panel
    per leg variant."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(tests), figsize=(5.5 * len(tests), 4.2), squeeze=False)
    first = next(iter(tests.values()))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(first.contacts_deg)))
    for ax, (name, t) in zip(axes[0], tests.items()):
        for i, c in enumerate(t.contacts_deg):
            ax.plot(1000 * t.deflection[i], t.model_force[i], "-", color=colors[i],
                    label=f"model, {c:.0f} deg")
            ax.plot(1000 * t.deflection[i], t.force[i], "o", color=colors[i], mfc="none")
        ax.set_title(f"{name} leg in MuJoCo (o) vs three-leg model (-)\n"
                     f"on the rim: rms {100 * t.rms_error_on_rim:.1f} %, "
                     f"max {100 * t.max_error_on_rim:.1f} %", fontsize=9)
        off = ~t.on_rim
        ax.plot(1000 * t.deflection[off], t.force[off], "x", color="red", ms=5,
                label="model contact off the toe")
        ax.set_xlabel("leg deflection toward the hip [mm]")
        ax.set_ylabel("frictionless plate force [N]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, title="contact from toe", title_fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_stride_map(meas: "StrideMeasurement", path, valid_range=(0.11, 0.17)) -> None:
    """Stride length against slow-swing angle: the measurement, its fit and eq. (20)."""
    from hexleap.planning.stride_regulator import PAPER_STRIDE_MAP

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    a = np.linspace(meas.angles_deg.min(), meas.angles_deg.max(), 50)
    ax.axhspan(*valid_range, color="0.92",
               label=f"valid range {valid_range[0]:g}-{valid_range[1]:g} m")
    ax.plot(a, PAPER_STRIDE_MAP.slope_m_per_deg * a + PAPER_STRIDE_MAP.offset_m, "k--",
            label="paper eq. (20): 0.176 phi_s + 4.565 cm")
    ax.plot(a, meas.slope_m_per_deg * a + meas.offset_m, "C0-",
            label=f"MuJoCo fit: {100 * meas.slope_m_per_deg:.3f} phi_s + "
                  f"{100 * meas.offset_m:.3f} cm (R^2 {meas.r_squared:.3f})")
    ax.plot(meas.angles_deg[meas.used], meas.strides[meas.used], "o", color="C0",
            label="MuJoCo, fitted")
    ax.plot(meas.angles_deg[~meas.used], meas.strides[~meas.used], "x", color="C3",
            label="MuJoCo, not fitted")
    ax.set_xlabel("slow-swing angle phi_s [deg]")
    ax.set_ylabel("stride length [m]")
    ax.set_title("Stride length vs slow-swing angle (plain running)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
