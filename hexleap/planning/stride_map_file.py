"""A measured stride map (eq. 20 of a real or simulated robot) as a data file the planner reads.

The measurement is someone else's job (``hexleap sim stride-map --write`` runs the MuJoCo
robot and writes ``hexleap/data/robot_stride_map.toml``); the planner only reads the fitted
numbers, so planning never imports the simulation. The file:

```toml
[fit]            # what the planner uses
slope_m_per_deg = 0.00187
offset_m = 0.0449
r_squared = 0.973
valid_range_m = [0.11, 0.17]
[measured_with]  # the gait and leg it was measured with
[measurement]    # the raw angles, strides, speeds and which entered the fit
```
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hexleap.errors import HexleapError
from hexleap.files import read_toml
from hexleap.planning.stride_regulator import StrideMap

ROBOT_STRIDE_MAP_FILE = Path(__file__).resolve().parents[1] / "data" / "robot_stride_map.toml"
"""The simulated robot's measured stride map, shipped with the package."""


def read_stride_map_record(path: str | Path = ROBOT_STRIDE_MAP_FILE) -> dict[str, Any]:
    """The whole file (``fit``, ``measured_with``, ``measurement`` tables)."""
    data = read_toml(path, "stride map file")
    if not isinstance(data.get("fit"), dict):
        raise HexleapError(f"{path}: not a stride map file (no [fit] table)")
    return data


def read_stride_map(path: str | Path = ROBOT_STRIDE_MAP_FILE) -> StrideMap:
    """The file's fitted map as the planner's :class:`StrideMap` (no simulation)."""
    fit = read_stride_map_record(path)["fit"]
    try:
        return StrideMap(fit["slope_m_per_deg"], fit["offset_m"], tuple(fit["valid_range_m"]))
    except KeyError as exc:
        raise HexleapError(f"{path}: [fit] {exc.args[0]} is missing") from None


def robot_stride_map() -> StrideMap:
    """The MuJoCo robot's measured eq. (20), from the package's data file."""
    return read_stride_map(ROBOT_STRIDE_MAP_FILE)
