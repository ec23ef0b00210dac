"""Numbers as the report writes them: "–" for what was not measured, mean ± std over trials."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def fmt(v: Any, digits: int = 3) -> str:
    if isinstance(v, bool) or v is None:
        return "–" if v is None else str(v)
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)


def mean_std(values: list[float], digits: int = 3) -> str:
    v = np.array([x for x in values if math.isfinite(x)])
    if not len(v):
        return "–"
    return (f"{v.mean():.{digits}g} ± {v.std(ddof=1):.2g}" if len(v) > 1
            else f"{v[0]:.{digits}g}")


def percent(shares: list[float]) -> str:
    """Shares as percentages: mean ± std and the range over trials."""
    v = 100 * np.array(shares, float)
    return (f"{v.mean():.0f} ± {v.std(ddof=1):.0f} %, {v.min():.0f}–{v.max():.0f} %"
            if len(v) > 1 else f"{v[0]:.0f} %")
