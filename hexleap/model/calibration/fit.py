"""The fit: differential evolution within the bounds, a least-squares polish, a discrete
catalogue choice by one continuous fit per value, and the sensitivity at the fit."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field, fields

import numpy as np

from hexleap.config_tables import check_number, from_table
from hexleap.errors import HexleapError
from hexleap.model.calibration.config import (
    FAIL_RESIDUAL,
    CalibrationConfig,
    OptimiserSettings,
)
from hexleap.params import RobotParams
from hexleap.workers import ignore_ctrl_c


def residuals(cfg: CalibrationConfig, x) -> np.ndarray:
    try:
        _, obs = cfg.evaluate(x)
    except HexleapError:
        return np.full(len(cfg.targets), FAIL_RESIDUAL)
    return np.array([t.residual(obs[t.name]) for t in cfg.targets])


class _Cost:
    """Picklable objective for the optimiser's worker processes."""

    def __init__(self, cfg: CalibrationConfig):
        self.cfg = cfg

    def __call__(self, x) -> float:
        r = residuals(self.cfg, x)
        return float(r @ r)


@dataclass
class CalibrationResult:
    config: CalibrationConfig
    x: np.ndarray
    params: RobotParams
    cost: float
    observed: dict[str, float]
    residuals: np.ndarray
    evaluations: int
    choices: dict[float, float] = field(default_factory=dict)  # discrete value -> cost

    def on_bound(self, rel: float = 1e-3) -> list[str]:
        out = []
        for (name, (lo, hi)), v in zip(self.config.free.items(), self.x):
            if v - lo <= rel * (hi - lo):
                out.append(f"{name} (lower)")
            elif hi - v <= rel * (hi - lo):
                out.append(f"{name} (upper)")
        return out


def _count(name: str, given, configured: int) -> int:
    """A count the caller gives (checked like the config's) or the configured one."""
    if given is None:
        return configured
    meta = {f.name: f.metadata["setting"] for f in fields(OptimiserSettings)}[name]
    return int(check_number(name, given, integer=True, lo=meta.lo, hi=meta.hi))


def _optimiser(cfg: CalibrationConfig) -> OptimiserSettings:
    opt = cfg.optimiser
    if isinstance(opt, OptimiserSettings):
        return opt
    return from_table(OptimiserSettings, opt, "optimiser")


def calibration_generations(cfg: CalibrationConfig, maxiter: int | None = None) -> int:
    """Most global-search generations :func:`calibrate` runs (for a progress bar)."""
    per_fit = _count("maxiter", maxiter, _optimiser(cfg).maxiter)
    return per_fit * max(1, len(next(iter(cfg.discrete.values()), ())))


def calibrate(cfg: CalibrationConfig, **kw) -> CalibrationResult:
    """The fit; with a ``[discrete]`` parameter (a catalogue choice, e.g. the gear ratio),
    the continuous fit for each of its values, keeping the best (``choices`` holds each
    value's cost). ``progress()``, if given, is called after each global-search
    generation."""
    from dataclasses import replace as dc_replace

    if not cfg.discrete:
        return _calibrate_continuous(cfg, **kw)
    (key, values), = cfg.discrete.items()
    sec, name = key.split(".")
    best, choices = None, {}
    for v in values:
        sub = dc_replace(cfg, base=cfg.base.with_overrides({sec: {name: v}}), discrete={})
        r = _calibrate_continuous(sub, **kw)
        choices[v] = r.cost
        if best is None or r.cost < best.cost:
            best = r
    best.choices = choices
    return best


def _calibrate_continuous(cfg: CalibrationConfig, *, seed: int | None = None, x0=None,
                          maxiter: int | None = None, popsize: int | None = None,
                          workers: int | None = None,
                          global_search: bool = True, progress=None) -> CalibrationResult:
    """Global search within the bounds, then a bounded least-squares polish."""
    from scipy.optimize import differential_evolution, least_squares

    opt = _optimiser(cfg)
    bounds = list(cfg.free.values())
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    nev = 0
    if global_search:
        with _worker_map(_count("workers", workers, opt.workers)) as mapper:
            de = differential_evolution(
                _Cost(cfg), bounds, seed=opt.seed if seed is None else seed,
                maxiter=_count("maxiter", maxiter, opt.maxiter),
                popsize=_count("popsize", popsize, opt.popsize),
                tol=1e-6, polish=False, workers=mapper,
                updating="deferred", x0=x0, init="sobol",
                callback=None if progress is None else _each_generation(progress))
        start, nev = de.x, de.nfev
    else:
        if x0 is None:
            raise HexleapError("a local calibration needs a starting point x0")
        start = np.clip(np.asarray(x0, float), lo, hi)
    ls = least_squares(lambda x: residuals(cfg, x), start, bounds=(lo, hi),
                       x_scale=hi - lo, diff_step=1e-3, max_nfev=opt.polish_nfev)
    x = ls.x if ls.cost * 2 <= _Cost(cfg)(start) else start
    p, obs = cfg.evaluate(x)
    r = residuals(cfg, x)
    return CalibrationResult(cfg, x, p, float(r @ r), obs, r, nev + ls.nfev)


@contextmanager
def _worker_map(workers: int):
    """What ``differential_evolution(workers=...)`` takes: 1, or the map of a pool whose
    workers leave Ctrl-C to this process (scipy's own pool prints a traceback from each)."""
    if workers == 1:
        yield 1
        return
    import multiprocessing


    with multiprocessing.Pool(workers, initializer=ignore_ctrl_c) as pool:
        yield pool.map


def _each_generation(progress):
    """A differential-evolution callback calling ``progress()``; it returns None (a true
    return value would stop the search)."""
    def callback(intermediate_result) -> None:
        progress()
    return callback


def sensitivity(res: CalibrationResult, rel_step: float = 0.02) -> np.ndarray:
    """d(observable)/d(parameter) at the fit, each parameter stepped by ``rel_step`` of its
    bound width (central differences). Rows: targets; columns: free parameters; units: the
    observable's unit per 10 % of the parameter's bound width."""
    cfg = res.config
    out = np.full((len(cfg.targets), len(cfg.free)), np.nan)
    for j, (lo, hi) in enumerate(cfg.free.values()):
        h = rel_step * (hi - lo)
        xp, xm = res.x.copy(), res.x.copy()
        xp[j] = min(hi, xp[j] + h)
        xm[j] = max(lo, xm[j] - h)
        op = cfg.evaluate(xp)[1]
        om = cfg.evaluate(xm)[1]
        for i, t in enumerate(cfg.targets):
            out[i, j] = (op[t.name] - om[t.name]) / ((xp[j] - xm[j]) / (0.1 * (hi - lo)))
    return out
