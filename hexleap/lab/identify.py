"""Identify the sagittal model against the robot (``hexleap lab identify DIR``).

The sagittal model is a planar copy of the MuJoCo robot and reads every number the robot is
built from (masses, geometry, motor, rim springs, contact softness) from the robot's own
sources; fitting any of those would make it a copy of another robot. What it cannot know is how
the robot's 3-D contacts act in its plane: each leg's friction cone is partly spent sideways
(the rims roll and slide across as a tripod touches down one side first, the body rolls and
yaws a few degrees), and the shell's tail strike opens the second stance. That is the
**effective friction of each stance**, ``[sagittal] friction_first_step`` and
``friction_second_step``, each bounded to :data:`~hexleap.model.sagittal.settings.FRICTION_BOUNDS`
(a planar stand-in for the robot's friction of 1.0: below it, never far above it). Each stance's
replay starts from the robot's own state, so each friction moves only its own stance's replay:
two independent one-dimensional fits. (``friction_landing`` is not identifiable here: no replay
reaches a landing.)

The fit minimises, over the trials of a batch, the mean of the squared errors at take-off,
each quantity in units of its tolerance (:data:`~hexleap.lab.replay.QUANTITIES`: COM vx, vz,
pitch, height, stance time): a grid over the bounds, then a bounded Brent search around its
best point. :func:`write_identification` writes the fitted values with their provenance (the
batch's config name and hash, its trials' seeds and start distances, the residual errors) to
the file the model's defaults read (:data:`~hexleap.model.sagittal.settings.IDENTIFIED_FILE`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from hexleap.errors import HexleapError
from hexleap.files import write_toml
from hexleap.lab.model_replay import StoredBatch, replay_batch
from hexleap.lab.replay import QUANTITIES, STEPS, run_step
from hexleap.model.sagittal import SagittalModel
from hexleap.model.sagittal.settings import FRICTION_BOUNDS, IDENTIFIED_KEYS

FITTED = dict(zip(STEPS, IDENTIFIED_KEYS))
"""The setting each step's replays identify."""
GRID_STEP = 0.05
"""The first search's grid over the bounds [-]."""
XATOL = 1e-3
"""The Brent search's tolerance on the friction [-]."""
NO_TAKEOFF_COST = 1e4
"""The cost of a replay that did not take off (in squared tolerances)."""
DIGITS = 3
"""Fitted values are written to this many decimals."""
OBJECTIVE = ("mean over the trials of the sum of (|model - robot| / tolerance)^2 over COM vx, "
             "vz, pitch, height and stance time at the step's take-off")


@dataclass
class Identification:
    values: dict[str, float]
    """The fitted settings (:data:`FITTED`'s names)."""
    cost: dict[str, float]
    """Each step's objective at its fitted value."""
    grid: dict[str, list[tuple[float, float]]]
    """Each step's objective over the first search's grid: (friction, objective) pairs, how
    sharply the trials pin the friction down."""
    evaluations: int
    batch: StoredBatch
    tolerance: dict[str, float]

    def model(self, model: SagittalModel) -> SagittalModel:
        return replace(model, settings=replace(model.settings, **self.values))


def _cost(model: SagittalModel, batch: StoredBatch, step: str, tol: dict) -> float:
    total = 0.0
    for trial in batch.trials:
        rep = run_step(model, trial.inputs[step])
        if rep.error is None:
            total += NO_TAKEOFF_COST
        else:
            total += sum((rep.error[q] / tol[q]) ** 2 for q in QUANTITIES)
    return total / max(len(batch.trials), 1)


def identify(batch: StoredBatch, tolerance: dict[str, float],
             bounds: tuple[float, float] = FRICTION_BOUNDS) -> Identification:
    """Each stance's effective friction fitted on ``batch``'s trials (see the module)."""
    if not batch.trials:
        raise HexleapError(f"{batch.results}: no trial to identify on")
    lo, hi = bounds
    values, costs, grids, n = {}, {}, {}, 0
    for step, key in FITTED.items():
        def cost(mu: float) -> float:
            nonlocal n
            n += 1
            m = replace(batch.model, settings=replace(batch.model.settings, **{key: float(mu)}))
            return _cost(m, batch, step, tolerance)

        grid = np.arange(lo, hi + 1e-9, GRID_STEP)
        on_grid = [cost(mu) for mu in grid]
        k = int(np.argmin(on_grid))
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        res = minimize_scalar(cost, bounds=(a, b), method="bounded",
                              options={"xatol": XATOL})
        best, best_cost = ((float(res.x), float(res.fun)) if res.fun <= on_grid[k]
                           else (float(grid[k]), float(on_grid[k])))
        values[key] = round(min(max(best, lo), hi), DIGITS)
        costs[step] = best_cost
        grids[step] = [(round(float(mu), 3), float(c)) for mu, c in zip(grid, on_grid)]
    return Identification(values, costs, grids, n, batch, tolerance)


def residuals(ident: Identification) -> dict[str, dict[str, dict[str, float]]]:
    """The replay errors on the identification's own trials at the fitted values: per step
    the median and the worst |model - robot| of each quantity."""
    rep = replay_batch(ident.batch, ident.model(ident.batch.model))
    return {"median": rep.medians(), "worst": rep.worst()}


def _rounded(d: dict, digits: int = 5) -> dict:
    return {k: (_rounded(v, digits) if isinstance(v, dict) else
                (round(v, digits) if isinstance(v, float) and math.isfinite(v) else v))
            for k, v in d.items()}


def write_identification(path: str | Path, ident: Identification, command: str,
                         git_revision: str = "") -> Path:
    """The identified values and their provenance as the model's identification file."""
    batch, m = ident.batch, ident.batch.manifest
    res = residuals(ident)
    data = {
        "sagittal": dict(ident.values),
        "identification": {
            "command": command,
            "batch": str(m.get("config_name", "")),
            "config_hash": str(m.get("config_hash", "")),
            "master_seed": int(m.get("seed", 0)),
            "batch_git_revision": str(m.get("git_revision") or ""),
            "mujoco_version": str(m.get("mujoco_version") or ""),
            "identified_at_git_revision": git_revision,
            "objective": OBJECTIVE,
            "bounds": list(FRICTION_BOUNDS),
            "tolerance": dict(ident.tolerance),
            "cost": _rounded(ident.cost),
            "cost_grid": {step: [[mu, round(c, 4)] for mu, c in pairs]
                          for step, pairs in ident.grid.items()},
            "residual_median": _rounded(res["median"]),
            "residual_worst": _rounded(res["worst"]),
            "trials": [{"trial": t.index, "seed": t.seed,
                        "start_distance": round(t.start_distance, 9)} for t in batch.trials],
            "skipped": [{"trial": i, "reason": why} for i, why in batch.skipped],
        },
    }
    header = ("The sagittal model's identified parameters: what the planar copy of the robot\n"
              "cannot know (each stance's effective friction), fitted on the MuJoCo robot's\n"
              "own leaps by `hexleap lab identify DIR --write` (hexleap/lab/identify.py).\n"
              "hexleap.model.sagittal.settings reads [sagittal] as its defaults;\n"
              "[identification] says where the values come from: the batch, its trials (seed,\n"
              "start distance), the fit's objective over the friction and its residual\n"
              "|model - robot| on those trials (median and worst per step).")
    write_toml(path, data, header=header)
    return Path(path)


__all__ = ["identify", "residuals", "write_identification", "Identification", "FITTED"]
