"""Refining a leap sequence on the robot: many short rollouts of the leap from real approaches.

A sequence can be refined on the robot itself, starting from the model's design; the report
shows how far each knot moved. This module is that refinement, reproducible from a config
(``experiments/refine_hurdle.toml``): a leap experiment (its ``base``, e.g. ``base =
"hurdle.toml"``, and any changes to its tables: the targets ``[leap] d_j`` / ``d_j_b`` the
approaches regulate to, the ``[leap] sequence`` or ``sequence_b`` the search starts from)
with a ``[refine]`` table (:class:`RefineSettings`).

1. **Approaches.** For each (start distance, seed) the full autonomous trial runs once up to
   the leap's trigger (rangefinder, regulation, the real running state), and the state just
   before the trigger tick is kept (:meth:`LeapTrial.snapshot`).
2. **Rollouts.** A candidate is a set of knots of the sequence
   (:class:`~hexleap.planning.leap_sequence.SequenceKnots`, the ``free`` ones; the others
   stay as in the starting sequence) and a shift of the obstacle along x (nearly the same as
   asking the regulation for a larger ``d_j``: a new ``d_j`` also changes the strides the
   regulation plans, so the trial starts its leap from a slightly different state: always
   rerun with ``hexleap sim run``). From every approach the leap runs to
   :data:`ROLLOUT_AFTER_RESUME_S` past the sequence's resume, with the trial's own contact
   sensors at every physics step.
3. **Loss** per rollout (:func:`rollout_loss`), the obstacle a ghost that does not collide
   (:meth:`Approaches.rollouts`): the clearance short of ``clearance_target`` (signed
   distance of the robot's geoms to the obstacle: how deep an unhindered leap would go into
   it), plus one for
   each failed criterion of ``cleared`` (passed in the second flight, landed upright), plus
   landing pitch beyond ``pitch_limit_deg`` and the heading change. A candidate's loss is the
   mean over the approaches plus the worst one (robust, not lucky).
4. **Search.** scipy's differential evolution within the stated bounds, seeded with the
   starting sequence, its rollouts in ``workers`` processes.

The result is a sequence file (knots, table, a note of how it was made) and the obstacle shift
to add to ``[leap] d_j``; the best candidate's rollouts are rerun with the real obstacle for
the verdict. Its trials are then run the ordinary way (``hexleap sim run``), so nothing here is
trusted on its own.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, fields, replace
from multiprocessing import get_context
from pathlib import Path
from typing import Mapping

import numpy as np

from hexleap.config_tables import check_fields, from_table, setting
from hexleap.control.leap_controller import sequence_from_knots
from hexleap.errors import HexleapError
from hexleap.files import check_output_file, read_config, write_text
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.sim.approaches import robot_approach
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings, leap_config_from_dict, leap_sequence
from hexleap.sim.leap_trial import LeapTrial
from hexleap.workers import ignore_ctrl_c

ROLLOUT_AFTER_RESUME_S = 0.3
"""A rollout runs this long past the sequence's resume [s]: the landing and a stride."""
FAILED_LOSS = 20.0
"""Loss of a candidate whose knots are not a sequence (times out of order) [-]."""
KNOT_NAMES = tuple(f.name for f in fields(SequenceKnots))


@dataclass(frozen=True)
class RefineSettings:
    """The ``[refine]`` table."""

    start_distances: tuple[float, ...] = setting((2.92, 3.0, 3.08), "Start distances of the approaches.",
                                     unit="m")
    seeds: tuple[float, ...] = setting((0, 1, 2), "One seed per start distance (sensor noise, initial "
                           "pose noise).")
    free: str = setting("a_release1 t_release1 touchdown2 t_touchdown2 release2 t_release2 "
                        "hold2 release2_front release2_hind land_angle",
                        "Knots the search varies, separated by spaces (the others keep the "
                        "starting values).")
    half_width: tuple[float, ...] = setting((8.0, 0.015, 6.0, 0.015, 8.0, 0.015, 0.015, 8.0, 8.0, 8.0),
                                "Search half-width of each free knot around its starting value "
                                "(deg for angles, s for times).")
    tripod: str = setting("both", "Whose leaps are refined, starting from which [leap] "
                          "sequence: both (one sequence for leaps led by either tripod, from "
                          "sequence), A (from sequence) or B (from sequence_b, else sequence). "
                          "With A or B every approach must end on a touch-down of that "
                          "tripod.", choices=("both", "A", "B"))
    start_knots: str | None = setting(
        None, "Knots changed from the starting sequence before the search starts, as "
        "name=value pairs separated by spaces (for example a new landing: 'land_backward=2 "
        "land_stagger=0.07'); not set: none.")
    max_shift: float = setting(0.04, "The obstacle shift is searched in +- this.", unit="m",
                               lo=0.0, hi=0.2)
    clearance_target: float = setting(0.01, "Clearance the loss asks for.", unit="m", lo=0.0,
                                      hi=0.1)
    pitch_limit_deg: float = setting(10.0, "Landing pitch beyond this costs.", unit="deg",
                                     lo=0.0, hi=45.0)
    clearance_weight: float = setting(40.0, "Loss per metre of clearance short of the target.",
                                      unit="1/m", lo=0.0)
    heading_weight: float = setting(0.15, "Loss per 45 deg of heading change.", lo=0.0)
    generations: int = setting(10, "Differential-evolution generations.", lo=1, hi=1000)
    popsize: int = setting(4, "Population per free parameter (scipy's popsize).", lo=2, hi=50)
    seed: int = setting(0, "The search's random seed.", lo=0)

    def __post_init__(self) -> None:
        check_fields(self, "refine")
        if len(self.start_distances) != len(self.seeds) or not self.seeds:
            raise HexleapError(f"[refine] start_distances {list(self.start_distances)} and "
                               f"seeds {list(self.seeds)} need one seed per start distance")
        if any(sd != int(sd) or sd < 0 for sd in self.seeds):
            raise HexleapError(f"[refine] seeds {list(self.seeds)} must be whole numbers >= 0")
        unknown = [k for k in self.free_knots if k not in KNOT_NAMES]
        if unknown:
            raise HexleapError(f"[refine] free: unknown knot(s) {unknown}; known: "
                               f"{', '.join(KNOT_NAMES)}")
        self.start_changes  # checked here: a bad pair fails before any approach runs
        if len(self.half_width) != len(self.free_knots):
            raise HexleapError(f"[refine] half_width has {len(self.half_width)} values for "
                               f"{len(self.free_knots)} free knots")
        if any(not w > 0 for w in self.half_width):
            raise HexleapError(f"[refine] half_width {list(self.half_width)} must be > 0")

    @property
    def free_knots(self) -> tuple[str, ...]:
        return tuple(self.free.split())

    @property
    def start_changes(self) -> dict[str, float]:
        out = {}
        for pair in (self.start_knots or "").split():
            name, eq, value = pair.partition("=")
            try:
                if not eq or name not in KNOT_NAMES:
                    raise ValueError
                out[name] = float(value)
            except ValueError:
                raise HexleapError(f"[refine] start_knots: {pair!r} is not knot=number (knots: "
                                   f"{', '.join(KNOT_NAMES)})") from None
        return out


_OLD_REFINE_KEYS = {
    "experiment": 'base = "{value}" at the top of the refine config (its tables then change '
                  "the base's)",
    "d_j": "[leap] d_j = {value} in the refine config (it changes its base's)",
    "d_j_b": "[leap] d_j_b = {value} in the refine config (it changes its base's)",
    "start_sequence": "[leap] sequence = \"{value}\" (tripod A or both) or sequence_b = "
                      "\"{value}\" (tripod B) in the refine config",
}
"""Keys of the old [refine] table, and the form that says the same now."""


def load_refine_config(path: str | Path
                       ) -> tuple[RefineSettings, ExperimentConfig, LeapSettings, Path]:
    """A refine config: a leap experiment (its base and changes) with a ``[refine]`` table.
    Returns (the refinement's settings, the robot config, the leap settings, the folder the
    leap's relative paths start from)."""
    path = Path(path)
    data = read_config(path, "refine config")
    try:
        if "refine" not in data:
            raise HexleapError('no [refine] table (a refine config is a leap experiment, '
                               'e.g. base = "hurdle.toml", with a [refine] table)')
        table = data.pop("refine")
        if isinstance(table, Mapping):
            for key, form in _OLD_REFINE_KEYS.items():
                if key in table:
                    raise HexleapError(f"[refine] {key} is the old form; write "
                                       + form.format(value=table[key]))
        settings = from_table(RefineSettings, table, "refine")
        config, leap = leap_config_from_dict(data, path.parent)
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None
    return settings, config, leap, path.parent


@dataclass(frozen=True)
class RolloutScore:
    loss: float
    clearance: float
    cleared: bool
    landing_pitch_deg: float | None
    heading_change_deg: float | None


def rollout_loss(res, s: RefineSettings) -> RolloutScore:
    """The loss of one rollout's :class:`~hexleap.sim.leap_trial.LeapTrialResult`."""
    c = res.obstacle_clearance if res.obstacle_clearance is not None else -0.1
    loss = s.clearance_weight * max(0.0, s.clearance_target - c)
    if res.failed or res.second_flight_s is None:
        loss += 3.0
    loss += 1.0 if res.touched_obstacle else 0.0
    loss += 0.0 if res.passed_in_flight else 1.0
    loss += 0.0 if res.landed_upright else 2.0
    if res.landing_pitch_deg is not None:
        loss += max(0.0, abs(res.landing_pitch_deg) - s.pitch_limit_deg) / 10.0
    if res.heading_change_deg is not None:
        loss += s.heading_weight * abs(res.heading_change_deg) / 45.0
    return RolloutScore(loss, c, bool(res.cleared), res.landing_pitch_deg,
                        res.heading_change_deg)


class Approaches:
    """The approaches of one refinement: each trial stopped just before its leap's trigger."""

    def __init__(self, s: RefineSettings, config: ExperimentConfig, leap: LeapSettings,
                 base: Path) -> None:
        self.settings = s
        self.config, self.leap, self.base = config, leap, Path(base)
        self._start_sequence()
        self.trials: list[tuple[LeapTrial, dict, float]] = []
        for d0, seed in zip(s.start_distances, s.seeds):
            self.trials.append(self._approach(float(d0), int(seed)))

    def _start_sequence(self) -> None:
        """The leap's sequence of the refined tripod with the ``start_knots`` changes: where
        the search starts."""
        s = self.settings
        tripod = "B" if s.tripod == "B" else "A"
        name = self.leap.sequence_file(tripod)
        key = "sequence_b" if tripod == "B" and self.leap.sequence_b else "sequence"
        where = f"[leap] {key} = {name!r}" if name is not None else "[leap] knots"
        try:
            self.start = leap_sequence(self.config, self.leap, self.base, tripod)
        except HexleapError as exc:
            raise HexleapError(f"{where}: {exc}") from None
        if not self.start.knots:
            raise HexleapError(f"{where}: its sequence has no knots to refine")
        if s.start_changes:
            knots = SequenceKnots(**(self._start_knots() | s.start_changes))
            knots.check()
            self.start = sequence_from_knots(knots, self.config.gait).as_saved()

    def _start_knots(self) -> dict[str, float]:
        """Every knot of the start sequence (defaults for knots newer than its file)."""
        return asdict(SequenceKnots()) | dict(self.start.knots)

    def _approach(self, start_distance: float, seed: int):
        app, trial = robot_approach(self.config, self.leap, self.base, start_distance, seed)
        if self.settings.tripod != "both" and app.lead != self.settings.tripod:
            raise HexleapError(f"approach from {start_distance} m (seed {seed}): its leap is "
                               f"led by tripod {app.lead}, and [refine] tripod = "
                               f"{self.settings.tripod!r}: choose approaches whose regulation "
                               f"ends on a {self.settings.tripod} touch-down")
        return trial, trial.snapshot(), trial.obstacle_x

    def knots(self, x: np.ndarray) -> tuple[SequenceKnots, float]:
        """Candidate vector (free knots..., obstacle shift) -> knots, shift [m]."""
        k = self._start_knots()
        for name, v in zip(self.settings.free_knots, x[:-1]):
            k[name] = float(v)
        return SequenceKnots(**{n: k[n] for n in KNOT_NAMES}), float(x[-1])

    def x0(self) -> np.ndarray:
        k = self._start_knots()
        return np.array([k[n] for n in self.settings.free_knots] + [0.0])

    def bounds(self) -> list[tuple[float, float]]:
        s = self.settings
        return ([(v - w, v + w) for v, w in zip(self.x0()[:-1], s.half_width)]
                + [(-s.max_shift, s.max_shift)])

    def rollouts(self, x: np.ndarray, ghost: bool = False) -> list:
        """One trial result per approach for the candidate ``x`` ([] if it is no sequence).

        ``ghost``: the obstacle does not collide (the robot passes through it), so its
        clearance is the signed distance of an unhindered leap -- how deep the robot would
        go into the obstacle -- a measure that keeps falling as a leap gets worse, where a
        real touch always reads about -0.5 mm (the contact stops the robot)."""
        knots, shift = self.knots(np.asarray(x, dtype=float))
        try:
            knots.check()
            seq = sequence_from_knots(knots, self.config.gait).as_saved()
        except HexleapError:
            return []
        out = []
        for trial, snap, x_obst in self.trials:
            trial.restore(snap, seq, self.settings.tripod)
            trial.move_obstacle(x_obst + shift)
            m, obst = trial.sim.model, trial.obstacle
            saved = m.geom_contype[obst].copy(), m.geom_conaffinity[obst].copy()
            if ghost:
                m.geom_contype[obst] = m.geom_conaffinity[obst] = 0
            try:
                trial.advance(int(round((seq.resume_time + ROLLOUT_AFTER_RESUME_S)
                                        / trial.sim.control_dt)))
            finally:
                m.geom_contype[obst], m.geom_conaffinity[obst] = saved
            out.append(trial.result())
        return out

    def loss(self, x: np.ndarray) -> float:
        """The search's loss: ghost rollouts (:meth:`rollouts`)."""
        scores = [rollout_loss(r, self.settings) for r in self.rollouts(x, ghost=True)]
        if not scores:
            return FAILED_LOSS
        losses = [sc.loss for sc in scores]
        return float(np.mean(losses) + max(losses))


_WORKER: Approaches | None = None


def _init_worker(s: RefineSettings, config: ExperimentConfig, leap: LeapSettings,
                 base: Path) -> None:
    global _WORKER
    ignore_ctrl_c()  # a Ctrl-C stops the refinement in the parent, quietly
    _WORKER = Approaches(s, config, leap, base)


def _worker_loss(x) -> float:
    assert _WORKER is not None
    return _WORKER.loss(np.asarray(x))


def refine(s: RefineSettings, config: ExperimentConfig, leap: LeapSettings, base: Path,
           workers: int = 1, progress=None) -> dict:
    """Run the search from the leap experiment (``config``, ``leap``, its folder ``base``);
    the best candidate's sequence, its shift and per-approach scores."""
    from scipy.optimize import differential_evolution

    wall0 = time.perf_counter()
    local = Approaches(s, config, leap, base)
    x0 = local.x0()
    start_loss = local.loss(x0)
    evaluations = [0]

    def callback(intermediate_result):  # scipy passes an OptimizeResult to this name
        if progress is not None:
            progress(intermediate_result)

    kwargs = dict(bounds=local.bounds(), x0=x0, maxiter=s.generations, popsize=s.popsize,
                  seed=s.seed, polish=False, tol=0.0, init="latinhypercube",
                  updating="deferred", callback=callback)
    if workers > 1:
        ctx = get_context("spawn")
        with ctx.Pool(workers, initializer=_init_worker,
                      initargs=(s, config, leap, base)) as pool:
            result = differential_evolution(_worker_loss, workers=pool.map, **kwargs)
    else:
        result = differential_evolution(local.loss, **kwargs)
    evaluations[0] = int(result.nfev)
    best = result.x if result.fun < start_loss else x0
    knots, shift = local.knots(best)
    seq = sequence_from_knots(knots, local.config.gait).as_saved()
    # the verdict: the same rollouts with the real, colliding obstacle
    scores = [asdict(rollout_loss(r, s)) for r in local.rollouts(best)]
    start_scores = [asdict(rollout_loss(r, s)) for r in local.rollouts(x0)]
    moved = {n: round(getattr(knots, n) - local.start.knots[n], 6) for n in s.free_knots}
    # the shift moves the targets of the refined leaps (B's own d_j_b where it has one)
    leap = local.leap
    d_j_b = leap.d_j if leap.d_j_b is None else leap.d_j_b
    targets = {"d_j_b": d_j_b} if s.tripod == "B" else (
        {"d_j": leap.d_j} | ({"d_j_b": d_j_b} if s.tripod == "both" and leap.d_j_b is not None
                             else {}))
    targets = {k: round(v + shift, 4) for k, v in targets.items()}
    return {"sequence": seq, "knots": asdict(knots), "obstacle_shift_m": shift,
            "d_j": next(iter(targets.values())), "targets": targets,
            "start_distance": round(local.leap.start_distance + shift, 4),
            "trigger": local.leap.trigger, "loss": float(local.loss(best)),
            "start_loss": float(start_loss), "scores": scores, "start_scores": start_scores,
            "moved": moved, "evaluations": evaluations[0],
            "start_sequence": leap.sequence_file("B" if s.tripod == "B" else "A"),
            "approach_targets": {"d_j": leap.d_j, "d_j_b": d_j_b},
            "wall_time_s": time.perf_counter() - wall0}


def config_line(out: dict) -> str:
    """The config change the obstacle shift asks for: a range trigger regulates to d_j (an
    edge trigger leaps at the touch-down nearest it), a time trigger leaps where the start
    distance puts it."""
    if out["trigger"] in ("range", "ditch_edge"):
        pairs = out.get("targets") or {"d_j": out["d_j"]}
        return "[leap] " + ", ".join(f"{k} = {v}" for k, v in pairs.items())
    return f"[leap] start_distance = {out['start_distance']}"


def check_refine_out(path: str | Path) -> Path:
    """Say before the refinement if :func:`save_refined` could not write ``path`` (a ``.json``
    or ``.toml`` sequence) and its ``.refine.json`` summary beside it."""
    path = LeapSequence.check_path(path, "--out")
    check_output_file(path.with_suffix(".refine.json"), "--out summary")
    return path


def save_refined(out: dict, path: Path, s: RefineSettings, config_path: Path) -> Path:
    seq: LeapSequence = out["sequence"]
    whose = "either tripod" if s.tripod == "both" else f"tripod {s.tripod}"
    start = out.get("start_sequence") or "the experiment's knots"
    note = (f"leaps led by {whose}, "
            f"refined on the robot by `hexleap sim refine {config_path}`: differential "
            f"evolution ({s.generations} generations, popsize {s.popsize}, seed {s.seed}) over "
            f"{', '.join(s.free_knots)} and the obstacle shift, starting from {start}, "
            f"from {len(s.seeds)} approaches "
            f"(start {list(s.start_distances)} m, seeds {list(s.seeds)}); loss "
            f"{out['start_loss']:.3f} -> {out['loss']:.3f}; use {config_line(out)}")
    seq = replace(seq, note=note)
    seq.save(path)
    summary = {k: v for k, v in out.items() if k != "sequence"}
    write_text(path.with_suffix(".refine.json"), json.dumps(summary, indent=1), "--out summary")
    return path
