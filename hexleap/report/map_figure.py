"""The success map's figure (``hexleap lab map``): the cleared share of every cell as a heat
map, each cell's ``k/n`` (and its failed trials) written in it, the cells at the paper's 80 %
or more framed."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hexleap.files import save_figure

if TYPE_CHECKING:
    from hexleap.lab.success_map import Cell, SuccessMap

PAPER_RATE = 0.8
"""The paper's success rate (4 of 5), marked on the colour bar."""
_CMAP = "RdYlGn"


def _label(v: float) -> str:
    return f"{v:.4g}"


def plot_success_map(smap: "SuccessMap", cells: list["Cell"], path, title: str = "") -> None:
    """Cleared share per cell (red 0, green 1; grey: no trial yet) with ``k/n`` in each cell,
    the x axis's values along the bottom, y's up the side; the colour bar marks the paper's
    80 %, and the cells at 80 % or more are framed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nx, ny = smap.x.n, smap.y.n
    share = np.full((ny, nx), np.nan)
    for c in cells:
        if c.trials:
            share[c.iy, c.ix] = c.share
    width = min(16.0, max(5.5, 1.0 + 0.95 * nx))
    height = min(12.0, max(4.2, 1.4 + 0.6 * ny))
    fig, ax = plt.subplots(figsize=(width, height))
    cmap = plt.get_cmap(_CMAP).with_extremes(bad="0.85")
    im = ax.imshow(share, origin="lower", cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto",
                   interpolation="nearest")
    size = 11 if max(nx, ny) <= 8 else 9 if max(nx, ny) <= 14 else 6
    for c in cells:
        text = f"{c.cleared}/{c.trials}" if c.trials else "–"
        if c.failed:
            text += f"\n{c.failed} failed"
        value = share[c.iy, c.ix]
        dark = np.isfinite(value) and (value < 0.2 or value > 0.85)
        ax.text(c.ix, c.iy, text, ha="center", va="center", fontsize=size,
                color="white" if dark else "black",
                fontweight="bold" if c.trials else "normal")
    ax.set_xticks(range(nx), [_label(v) for v in smap.x.values],
                  rotation=45 if nx > 8 else 0, ha="right" if nx > 8 else "center")
    ax.set_yticks(range(ny), [_label(v) for v in smap.y.values])
    ax.set_xlabel(smap.x.key)
    ax.set_ylabel(smap.y.key)
    ax.set_xticks(np.arange(-0.5, nx), minor=True)
    ax.set_yticks(np.arange(-0.5, ny), minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="minor", length=0)
    from matplotlib.patches import Rectangle

    for c in cells:  # the cells at the paper's rate or above, framed
        if c.trials and c.share >= PAPER_RATE:
            ax.add_patch(Rectangle((c.ix - 0.46, c.iy - 0.46), 0.92, 0.92, fill=False,
                                   edgecolor="black", linewidth=2.0, zorder=3))
    bar = fig.colorbar(im, ax=ax, fraction=0.05, pad=0.03)
    bar.set_label("cleared share (framed cells: 80 % or more)")
    ticks = [0.0, 0.2, 0.4, 0.6, PAPER_RATE, 1.0]
    bar.set_ticks(ticks, labels=[f"{100 * t:.0f} %" + (" (paper)" if t == PAPER_RATE else "")
                                 for t in ticks])
    bar.ax.axhline(PAPER_RATE, color="black", linewidth=1.2)
    total = sum(c.trials for c in cells)
    cleared = sum(c.cleared for c in cells)
    failed = sum(c.failed for c in cells)
    ax.set_title((title + "\n" if title else "")
                 + f"cleared {cleared} of {total} trials, {smap.per_cell} a cell"
                 + (f" ({failed} failed: counted not cleared)" if failed else ""),
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, "success map figure", dpi=120)
