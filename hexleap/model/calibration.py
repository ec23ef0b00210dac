"""Fit the parameters the paper does not give to the numbers it reports.

A calibration config names

* ``[free]``: ``"section.key" = [lo, hi]``, the parameters to fit, with physically plausible
  bounds the config states (and justifies in comments);
* ``[tied]``: ``"section.key" = "section.key"``, parameters that follow another (k_t = k_b);
* ``[protocol]``: the two-step leap the targets are measured on (touch-down heights, the
  second step's pitch, the sweeps of Figs. 3, 4 and 6);
* ``[targets]``: ``name = {value, scale, weight, kind}``, ``kind`` one of ``equal`` (residual
  (achieved - value) / scale), ``at_least`` and ``at_most`` (one-sided, zero when met);
* optionally ``base = "other.toml"``: start from that config; each table named here replaces
  the base's (a what-if study is the default plus a short diff).

:func:`observe` runs the protocol for one parameter set and returns every observable;
:func:`calibrate` fits with ``scipy.optimize.differential_evolution`` (global, within the
bounds) and polishes with ``scipy.optimize.least_squares``; :func:`write_report` writes the
Markdown + PNG report and the fitted parameter file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.leap import STANCE_TIME_LIMIT
from hexleap.model.two_step import SECOND_PITCH_DEG, SECOND_Z0, first_step, second_step
from hexleap.params import RobotParams, load_params
from hexleap.files import output_dir, read_toml

FAIL_RESIDUAL = 10.0
"""Residual of a target whose leap is not clean (the observable does not exist)."""
T_MAX = STANCE_TIME_LIMIT
"""Stance time limit during calibration [s]: the same as everywhere else."""

OBSERVABLES = {
    "first_liftoff_hind": "first step: hind (last) lift-off time [s]",
    "first_step_distance": "first step: touch-down to landing [m] (paper P_A->P_C 0.43)",
    "first_apex_rise": "first step: flight apex above the touch-down COM height [m]",
    "first_landing_pitch_deg": "first step: pitch at landing = second step's start [deg]",
    "first_speedup": "first step: take-off minus touch-down forward speed [m/s]",
    "first_pitch_rate_deg_s": "first step: pitch rate at take-off [deg/s] (< 0: head-up)",
    "first_pitch_rate_max_deg_s": "first step: largest take-off pitch rate over the touch-down "
                                  "height sweep [deg/s] (< 0: head-up from every height)",
    "voltage_pitch_gap_deg_s": "first step: pitch rate at low voltage minus at full [deg/s]",
    "voltage_distance_gap": "first step: step distance at full minus at low voltage [m]",
    "second_liftoff_front": "second step: front lift-off [s] (paper 0.037)",
    "second_liftoff_middle": "second step: middle lift-off [s] (paper 0.055)",
    "second_liftoff_hind": "second step: hind lift-off [s] (paper 0.067)",
    "second_step_distance": "second step: touch-down to landing [m] (paper P_C->P_E 0.74)",
    "second_apex_rise": "second step: flight apex above the touch-down COM height [m]",
    "second_landing_pitch_deg": "second step: landing pitch [deg] (paper: near level)",
    "second_speedup": "second step: take-off minus touch-down forward speed [m/s]",
    "landing_span_pitch_deg": "second step: landing-pitch change over the pitch sweep [deg] "
                              "(leaps whose legs all roll; a toe vault does not count)",
    "landing_span_height_deg": "second step: landing-pitch change over the height sweep [deg] "
                               "(likewise)",
    "peak_friction_ratio": "largest |f/N| any leap needs over the whole contact",
    "jam_time_s": "time legs roll on |f| > mu N because sliding is inconsistent (both steps, "
                  "all legs) [s]",
    "second_hurdle_clearance": "second flight: lowest point of the body and tucked legs "
                               "above a 0.095 m hurdle at the flight's best instant [m]",
}


@dataclass(frozen=True)
class Target:
    name: str
    value: float
    scale: float
    weight: float = 1.0
    kind: str = "equal"

    def residual(self, achieved: float) -> float:
        if not math.isfinite(achieved):
            return FAIL_RESIDUAL * self.weight
        d = (achieved - self.value) / self.scale
        if self.kind == "at_least":
            d = min(d, 0.0)
        elif self.kind == "at_most":
            d = max(d, 0.0)
        return d * self.weight


@dataclass(frozen=True)
class Protocol:
    """The two-step leap the targets are measured on; the first touch-down height is the
    parameter set's ``[running] touchdown_height``."""

    second_z0: float = SECOND_Z0
    second_pitch_deg: float = SECOND_PITCH_DEG
    low_voltage: float = 18.0
    first_height_sweep: tuple[float, float] = (0.09, 0.12)
    pitch_sweep_deg: tuple[float, float] = (-7.0, -12.0)
    height_sweep: tuple[float, float] = (0.085, 0.105)


@dataclass
class CalibrationConfig:
    base: RobotParams
    free: dict[str, tuple[float, float]]
    tied: dict[str, str]
    protocol: Protocol
    targets: list[Target]
    optimiser: dict[str, Any] = field(default_factory=dict)
    discrete: dict[str, tuple[float, ...]] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return list(self.free)

    def params_for(self, x) -> RobotParams:
        over: dict[str, dict[str, float]] = {}
        values = dict(zip(self.free, map(float, x)))
        for dst, src in self.tied.items():
            values[dst] = values[src] if src in values else _get(self.base, src)
        for key, v in values.items():
            sec, name = key.split(".")
            over.setdefault(sec, {})[name] = v
        return self.base.with_overrides(over)

    def evaluate(self, x) -> tuple[RobotParams, dict[str, float]]:
        p = self.params_for(x)
        return p, observe(p, self.protocol)


def _get(p: RobotParams, key: str) -> float:
    sec, name = key.split(".")
    return getattr(getattr(p, sec), name)


def _read(path: Path, depth: int = 0) -> dict[str, Any]:
    """A config as a dict; ``base = "other.toml"`` inherits that config's tables, and each
    table this file names replaces the base's table of the same name."""
    cfg = read_toml(path, "calibration config")
    base = cfg.pop("base", None)
    if base is None:
        return cfg
    if depth > 4:
        raise HexleapError(f"{path}: base configs nest too deep")
    merged = _read(path.parent / base, depth + 1)
    merged.update(cfg)
    return merged


def load_config(path: str | Path) -> CalibrationConfig:
    path = Path(path)
    cfg = _read(path)
    known = {"params", "free", "tied", "protocol", "targets", "optimiser", "discrete"}
    if set(cfg) - known:
        raise HexleapError(f"{path}: unknown table(s) {sorted(set(cfg) - known)}")
    pfile = cfg.get("params", {}).get("file")
    base = load_params(None if pfile is None else path.parent / pfile)
    free = {}
    for key, b in cfg.get("free", {}).items():
        _check_key(base, key, path)
        if not (isinstance(b, list) and len(b) == 2 and all(_is_number(v) for v in b)
                and b[0] < b[1]):
            raise HexleapError(f"{path}: [free] {key} = {b!r} must be [lo, hi] with lo < hi")
        free[key] = (float(b[0]), float(b[1]))
    if not free:
        raise HexleapError(f"{path}: [free] names no parameter to fit")
    tied = {}
    for dst, src in cfg.get("tied", {}).items():
        _check_key(base, dst, path)
        _check_key(base, src, path)
        tied[dst] = src
    prot_cfg = cfg.get("protocol", {})
    for k, v in prot_cfg.items():
        vals = v if isinstance(v, list) else [v]
        if not all(_is_number(x) for x in vals):
            raise HexleapError(f"{path}: [protocol] {k} = {v!r} must be a number or numbers")
    try:
        prot = Protocol(**{k: (tuple(v) if isinstance(v, list) else v)
                           for k, v in prot_cfg.items()})
    except TypeError as exc:
        raise HexleapError(f"{path}: [protocol]: {exc}") from None
    targets = []
    for name, t in cfg.get("targets", {}).items():
        if name not in OBSERVABLES:
            raise HexleapError(f"{path}: [targets] {name!r} is not an observable; known: "
                               f"{', '.join(OBSERVABLES)}")
        try:
            tg = Target(name=name, **t)
        except TypeError as exc:
            raise HexleapError(f"{path}: [targets] {name}: {exc}") from None
        if not all(_is_number(v) for v in (tg.value, tg.scale, tg.weight)):
            raise HexleapError(f"{path}: [targets] {name}: value, scale and weight must be "
                               f"numbers (got {tg.value!r}, {tg.scale!r}, {tg.weight!r})")
        if tg.kind not in ("equal", "at_least", "at_most") or not tg.scale > 0:
            raise HexleapError(f"{path}: [targets] {name}: kind must be equal/at_least/"
                               f"at_most and scale > 0 (got {tg.kind!r}, {tg.scale})")
        targets.append(tg)
    if not targets:
        raise HexleapError(f"{path}: [targets] is empty")
    discrete = {}
    for key, vals in cfg.get("discrete", {}).items():
        _check_key(base, key, path)
        if key in free:
            raise HexleapError(f"{path}: {key} is both [free] and [discrete]")
        if not (isinstance(vals, list) and vals and all(_is_number(v) for v in vals)):
            raise HexleapError(f"{path}: [discrete] {key} = {vals!r} must be a list of numbers")
        discrete[key] = tuple(float(v) for v in vals)
    if len(discrete) > 1:
        raise HexleapError(f"{path}: [discrete] may name one parameter (a catalogue choice)")
    return CalibrationConfig(base, free, tied, prot, targets, cfg.get("optimiser", {}),
                             discrete)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_key(p: RobotParams, key: str, path: Path) -> None:
    try:
        sec, name = key.split(".")
        _get(p, key)
    except (ValueError, AttributeError):
        raise HexleapError(f"{path}: {key!r} is not a parameter 'section.key'") from None


def _quietly(fn, *args, **kw):
    """A leap, or None when its initial condition is out of reach."""
    try:
        return fn(*args, **kw)
    except HexleapError:
        return None


def _rolling_leap(r) -> bool:
    """A clean leap in which no leg reached its toe."""
    return r is not None and r.ok and not any(math.isfinite(v) for v in r.on_toe_s.values())


def observe(p: RobotParams, prot: Protocol = Protocol()) -> dict[str, float]:
    """Run the two-step protocol (:mod:`hexleap.model.two_step`) for ``p``, physical mode,
    by two batch calls (first steps, then second steps); NaN for what a non-clean leap
    cannot give. Sweeps vary the first touch-down height and the second step's pitch and
    height."""
    from hexleap.model.batch import LeapSpec, simulate_batch
    from hexleap.model.leap import touchdown_state
    from hexleap.model.two_step import hurdle_clearance, second_touchdown_state

    nan = float("nan")
    obs = {k: nan for k in OBSERVABLES}
    r = p.running
    vx0, z1 = r.forward_speed, r.touchdown_height

    def first(z, voltage=None):
        return LeapSpec(p, touchdown_state(z, 0.0, vx0, r.vertical_speed), 1, voltage)

    try:
        specs = [first(z1), first(z1, prot.low_voltage)] + [first(z) for z in
                                                             prot.first_height_sweep]
    except HexleapError:
        return obs
    r1, low, *sweep = simulate_batch(specs, t_max=T_MAX)
    ratios, jam = [], 0.0
    if r1.takeoff:
        obs["first_pitch_rate_deg_s"] = r1.takeoff["pitch_rate_deg_s"]
        obs["first_speedup"] = r1.takeoff["vx"] - vx0
        obs["first_liftoff_hind"] = r1.liftoff_s["hind"]
        ratios.append(r1.peak_friction_ratio)
        jam += sum(r1.jam_time_s.values())
    if not r1.ok:
        return obs
    obs["first_step_distance"] = r1.step_distance
    obs["first_apex_rise"] = r1.apex_z - z1
    obs["first_landing_pitch_deg"] = r1.landing_pitch_deg
    if low.ok:
        obs["voltage_pitch_gap_deg_s"] = (low.takeoff["pitch_rate_deg_s"]
                                          - r1.takeoff["pitch_rate_deg_s"])
        obs["voltage_distance_gap"] = r1.step_distance - low.step_distance
    rates = [rz.takeoff["pitch_rate_deg_s"] if rz.takeoff else nan for rz in sweep]
    rates.append(r1.takeoff["pitch_rate_deg_s"])
    obs["first_pitch_rate_max_deg_s"] = nan if any(math.isnan(x) for x in rates) else max(rates)
    vx1 = r1.takeoff["vx"]
    cases = [(prot.second_z0, prot.second_pitch_deg)]
    cases += [(prot.second_z0, a) for a in prot.pitch_sweep_deg]
    cases += [(z, prot.second_pitch_deg) for z in prot.height_sweep]
    specs2 = []
    for z, a in cases:
        try:
            touchdown_state(z, a, 0.0, 0.0)
            specs2.append(LeapSpec(p, second_touchdown_state(r1, z, a), 2))
        except HexleapError:
            return obs
    r2, lp0, lp1, lh0, lh1 = simulate_batch(specs2, t_max=T_MAX)
    if r2.takeoff:
        for leg in ("front", "middle", "hind"):
            obs[f"second_liftoff_{leg}"] = r2.liftoff_s[leg]
        obs["second_speedup"] = r2.takeoff["vx"] - vx1
        ratios.append(r2.peak_friction_ratio)
        jam += sum(r2.jam_time_s.values())
        obs["jam_time_s"] = jam
    if r2.ok:
        obs["second_step_distance"] = r2.step_distance
        obs["second_apex_rise"] = r2.apex_z - prot.second_z0
        obs["second_landing_pitch_deg"] = r2.landing_pitch_deg
        obs["second_hurdle_clearance"] = hurdle_clearance(p, r2.takeoff)
        # the sweeps count only leaps whose legs all roll: a leg that rolls onto its toe and
        # vaults is another regime, and a jump into it is not the smooth dependence of
        # Figs. 4 and 6.
        if _rolling_leap(lp0) and _rolling_leap(lp1):
            obs["landing_span_pitch_deg"] = abs(lp0.landing_pitch_deg - lp1.landing_pitch_deg)
        if _rolling_leap(lh0) and _rolling_leap(lh1):
            obs["landing_span_height_deg"] = abs(lh0.landing_pitch_deg - lh1.landing_pitch_deg)
    finite = [x for x in ratios if math.isfinite(x)]
    if finite:
        obs["peak_friction_ratio"] = max(finite)
    return obs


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


def _count(name: str, given, configured) -> int:
    v = configured if given is None else given
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise HexleapError(f"{name} = {v!r} must be a whole number >= 1")
    return v


def calibrate(cfg: CalibrationConfig, **kw) -> CalibrationResult:
    """The fit; with a ``[discrete]`` parameter (a catalogue choice, e.g. the gear ratio),
    the continuous fit for each of its values, keeping the best (``choices`` holds each
    value's cost)."""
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
                          global_search: bool = True) -> CalibrationResult:
    """Global search within the bounds, then a bounded least-squares polish."""
    from scipy.optimize import differential_evolution, least_squares

    opt = cfg.optimiser
    bounds = list(cfg.free.values())
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    nev = 0
    if global_search:
        de = differential_evolution(
            _Cost(cfg), bounds, seed=opt.get("seed", 1) if seed is None else seed,
            maxiter=_count("maxiter", maxiter, opt.get("maxiter", 40)),
            popsize=_count("popsize", popsize, opt.get("popsize", 10)),
            tol=1e-6, polish=False, workers=_count("workers", workers, opt.get("workers", 1)),
            updating="deferred", x0=x0, init="sobol")
        start, nev = de.x, de.nfev
    else:
        if x0 is None:
            raise HexleapError("a local calibration needs a starting point x0")
        start = np.clip(np.asarray(x0, float), lo, hi)
    ls = least_squares(lambda x: residuals(cfg, x), start, bounds=(lo, hi),
                       x_scale=hi - lo, diff_step=1e-3, max_nfev=opt.get("polish_nfev", 200))
    x = ls.x if ls.cost * 2 <= _Cost(cfg)(start) else start
    p, obs = cfg.evaluate(x)
    r = residuals(cfg, x)
    return CalibrationResult(cfg, x, p, float(r @ r), obs, r, nev + ls.nfev)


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


def params_toml(p: RobotParams, header: str) -> str:
    """A complete parameter file for ``p`` (loadable with ``--params``)."""
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    for sec, values in p.to_dict().items():
        lines.append(f"\n[{sec}]")
        lines += [f"{k} = {v!r}" for k, v in values.items()]
    return "\n".join(lines) + "\n"


def write_report(res: CalibrationResult, out: str | Path, sens: np.ndarray | None = None,
                 config_name: str = "calibration") -> dict[str, Path]:
    """Markdown report, PNG figure and the fitted parameter file in ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hexleap.model.energy_budget import energy_budget

    out = output_dir(out)
    cfg = res.config
    names = cfg.names
    on_bound = res.on_bound()
    md = [f"# Calibration of the three-leg model ({config_name})", "",
          f"Cost (sum of squared weighted residuals): **{res.cost:.3f}** after "
          f"{res.evaluations} model evaluations (each one runs the whole two-step protocol).",
          "", "## Targets", "",
          "| target | kind (scale) | weight | paper | achieved | misfit [scales] | met |",
          "|---|---|---|---|---|---|---|"]
    for t, r in zip(cfg.targets, res.residuals):
        a = res.observed[t.name]
        sym = {"equal": "=", "at_least": ">=", "at_most": "<="}[t.kind]
        d = r / t.weight if t.weight else 0.0
        met = "yes" if abs(d) <= 1 else "no"
        md.append(f"| {t.name} | {sym} (±{t.scale:g}) | {t.weight:g} | {t.value:g} | "
                  f"{a:.4g} | {d:+.2f} | {met} |")
    md += ["", "Misfit = (achieved - target) / scale (zero for a one-sided target that is met); "
           "the cost sums (weight x misfit)^2. A target is met within one scale. "
           "Observables: " + "; ".join(f"`{k}`: {v}" for k, v in OBSERVABLES.items()
                                        if k in {t.name for t in cfg.targets}) + ".", "",
           "## Fitted parameters", "", "| parameter | lower | upper | fitted | on a bound |",
           "|---|---|---|---|---|"]
    for (name, (lo, hi)), v in zip(cfg.free.items(), res.x):
        b = next((s for s in on_bound if s.startswith(name + " ")), "")
        md.append(f"| {name} | {lo:g} | {hi:g} | {v:.5g} | {b.split(' ')[-1] if b else ''} |")
    for dst, src in cfg.tied.items():
        md.append(f"| {dst} | | | = {src} | |")
    p = res.params
    first = energy_budget(p, step_distance=0.43, rise=0.1, stance_time=0.08, motors=3)
    vx1 = p.running.forward_speed + max(0.0, res.observed.get("first_speedup", 0.0) or 0.0)
    second = energy_budget(p, step_distance=0.74, rise=0.1, stance_time=0.067, motors=6,
                           run_in_speed=vx1)
    m = p.motor
    from hexleap.model.motor import leg_inertia_about_hip, reflected_rotor_inertia, torque_limit
    md += ["", "## Motor", "",
           f"Class: Maxon RE 30, 24 V graphite-brush (60 W) with a GP 32 class gearhead "
           f"(0.238 kg each; six: 1.43 kg of the 6.2 kg robot). R = {m.resistance:g} ohm, "
           f"k_t = k_b = {m.torque_constant:g} N m/A, rotor + gearhead "
           f"{m.rotor_inertia * 1e7:.1f} g cm^2, gear ratio {m.gear_ratio:g} (E_g "
           f"{m.gear_efficiency:g}), driver limit {m.current_limit:g} A. "
           f"Peak power V^2/(4R) E_g = {m.voltage ** 2 / (4 * m.resistance) * m.gear_efficiency:.0f} W; "
           f"stall torque (unlimited) {p.stall_torque:.1f} N m, at the current limit "
           f"{torque_limit(p):.1f} N m; no-load speed {p.no_load_speed:.1f} rad/s. "
           f"The leg feels {reflected_rotor_inertia(p) * 1e4:.1f}e-4 kg m^2 of rotor "
           f"(N_g^2 J_r) and {leg_inertia_about_hip(p) * 1e4:.1f}e-4 kg m^2 of its own "
           f"inertia about the hip."]
    if res.choices:
        md += ["", "Gear ratio, a catalogue choice: the continuous fit was run for each; "
               "cost per ratio: " + ", ".join(f"{k:g}: {v:.2f}" for k, v in
                                               res.choices.items()) + "."]
    md += ["", "## Energy budget with the fitted motors", "",
           "| step | take-off vx, vz needed [m/s] | take-off KE [J] | brought in [J] | "
           "to add [J] | motors at peak power could add [J] |", "|---|---|---|---|---|---|"]
    for label, b in (("first (0.43 m, 80 ms, 3 motors)", first),
                     ("second (0.74 m, 67 ms, 6 motors)", second)):
        md.append(f"| {label} | {b.takeoff_vx:.2f}, {b.takeoff_vz:.2f} | "
                  f"{b.takeoff_kinetic_j:.1f} | {b.run_in_kinetic_j:.1f} | "
                  f"{b.needed_from_motors_j:.1f} | {b.motor_max_work_j:.1f} |")
    md += ["", f"Peak power per motor: {first.motor_peak_power_w:.0f} W (V^2 k_t E_g / (4 R k_b)).",
           ""]
    paths = {}
    if sens is not None:
        md += ["## Sensitivity", "", "Change of each observable, in units of its target scale, "
               "when a parameter moves by 10 % of its bound width (central differences at "
               "the fit): the right panel of `calibration.png`.", ""]
    fig, ax = plt.subplots(1, 2 if sens is not None else 1, figsize=(15 if sens is not None
                                                                       else 7, 6))
    ax = np.atleast_1d(ax)
    y = np.arange(len(cfg.targets))
    plain = np.array([r / t.weight if t.weight else 0.0
                      for r, t in zip(res.residuals, cfg.targets)])
    ax[0].barh(y, plain, color=["tab:green" if abs(r) <= 1 else "tab:red" for r in plain])
    labels = [t.name + ("" if t.weight == 1 else f" (weight {t.weight:g})") for t in cfg.targets]
    ax[0].set_yticks(y, labels, fontsize=8)
    ax[0].axvline(0, color="k", lw=0.8)
    for s in (-1, 1):
        ax[0].axvline(s, color="gray", ls=":", lw=0.8)
    lim = max(1.5, float(np.nanmax(np.abs(plain))) * 1.05)
    ax[0].set_xlim(-lim * 1.6, lim)
    for yi, t in zip(y, cfg.targets):
        sym = {"equal": "=", "at_least": ">=", "at_most": "<="}[t.kind]
        ax[0].text(-lim * 1.55, yi, f"{res.observed[t.name]:.3g} (target {sym} {t.value:g})",
                   va="center", fontsize=7, color="dimgray")
    ax[0].invert_yaxis()
    ax[0].set_xlabel("misfit (achieved - target) / scale; one-sided targets are 0 when met;\n"
                     "green: within one scale")
    ax[0].set_title("targets after calibration: achieved values at the left")
    if sens is not None:
        # in target scales; clipped at +-5 so that a target that jumps (a leg whose lift-off
        # switches, a one-sided bound) does not wash out the rest; grey: not computable
        norm = np.clip(sens / np.array([t.scale for t in cfg.targets])[:, None], -5, 5)
        cmap = plt.get_cmap("coolwarm").with_extremes(bad="lightgrey")
        im = ax[1].imshow(np.ma.masked_invalid(norm), cmap=cmap, vmin=-5, vmax=5,
                          aspect="auto")
        ax[1].set_xticks(range(len(names)), names, rotation=40, ha="right", fontsize=8)
        ax[1].set_yticks(y, [t.name for t in cfg.targets], fontsize=8)
        ax[1].set_title("sensitivity: change in target scales when a parameter moves 10 % of "
                        "its bound width\n(clipped at +-5; grey: a perturbed leap was not clean)",
                        fontsize=10)
        fig.colorbar(im, ax=ax[1])
    fig.tight_layout()
    png = out / "calibration.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    paths["png"] = png
    mdp = out / "calibration.md"
    mdp.write_text("\n".join(md) + "\n")
    paths["report"] = mdp
    tp = out / "calibrated_params.toml"
    tp.write_text(params_toml(p, f"hexleap parameter set fitted by `hexleap model calibrate "
                                 f"{config_name}`;\ncost {res.cost:.3f}. See calibration.md."))
    paths["params"] = tp
    return paths
