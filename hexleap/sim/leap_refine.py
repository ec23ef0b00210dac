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
   starting sequence (deterministic: its ``seed``, ``updating="deferred"``). With one worker
   the candidates are rolled out in this process; with more, or a ``scheduler``, on the
   Dask code path of a batch (:func:`hexleap.cluster.dask_client`: a local cluster of
   ``workers`` processes, or the running scheduler, whose workers need hexleap and the
   experiment's files at the same paths), each worker building the approaches once.
5. **Journal.** Every candidate's loss is appended, as it arrives, to a journal
   (:class:`LossJournal`, ``SEQ.refine-journal.jsonl`` beside ``--out``), one JSON line
   keyed by a hash of the candidate's float64 bytes, under a header naming what a loss
   depends on (:func:`loss_identity`: the experiment, its files, the [refine] settings but
   the search's own). A refinement killed and run again with the same command re-reads it:
   the search regenerates the same candidates and takes their losses from the journal, so
   no rollout is repeated and the result is an uninterrupted run's. A journal of another
   experiment or loss is refused (one line naming the file); one whose search settings
   (``generations``, ``popsize``, ``seed``, ``half_width``, ``max_shift``) differ still
   holds true losses and is used (more generations extend a finished search). Delete it to
   start afresh.

The result is a sequence file (knots, table, a note of how it was made) and the obstacle shift
to add to ``[leap] d_j``; the best candidate's rollouts are rerun with the real obstacle for
the verdict. Its trials are then run the ordinary way (``hexleap sim run``), so nothing here is
trusted on its own.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import threading
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Callable, Iterable, Iterator, Mapping

import numpy as np

from hexleap.config_tables import check_fields, from_table, setting
from hexleap.control.leap_controller import sequence_from_knots
from hexleap.errors import HexleapError, Interrupted
from hexleap.files import check_output_file, read_config, write_text
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.sim.approaches import robot_approach
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_config import LeapSettings, leap_config_from_dict, leap_sequence
from hexleap.sim.leap_trial import LeapTrial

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
    approach_frictions: tuple[float, ...] = setting(
        (), "Floor frictions ([ground] friction) the approaches run on, in turn (approach i "
        "on entry i mod n; each floor its own compiled scene), for a leap that holds on "
        "each; empty: the experiment's floor.", lo=0.1, hi=3.0)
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
        if leap.trigger == "ditch_edge" and settings.max_shift > 0:
            # the edge trigger leaps at whichever touch-down is nearest d_j: no setting moves
            # the ditch relative to that touch-down, so a shifted rollout is no trial
            raise HexleapError(f"[refine] max_shift = {settings.max_shift!r}: an edge trigger "
                               "leaps at the touch-down nearest d_j wherever the edge is, so "
                               "no setting can ask for the shift; set max_shift = 0")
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
        floors = s.approach_frictions or (None,)
        for i, (d0, seed) in enumerate(zip(s.start_distances, s.seeds)):
            self.trials.append(self._approach(float(d0), int(seed), floors[i % len(floors)]))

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

    def _approach(self, start_distance: float, seed: int, friction: float | None = None):
        config = self.config if friction is None else self.config.on_floor(friction)
        app, trial = robot_approach(config, self.leap, self.base, start_distance, seed)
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


# -- the journal ----------------------------------------------------------------------------------


JOURNAL_SUFFIX = ".refine-journal.jsonl"
JOURNAL_FORMAT = "hexleap refine journal 1"
SEARCH_ONLY = ("half_width", "max_shift", "generations", "popsize", "seed")
"""[refine] settings that choose candidates but not what a candidate's loss is."""


def journal_path(out: str | Path) -> Path:
    """The journal beside the sequence ``out`` (``hop.json`` -> ``hop.refine-journal.jsonl``)."""
    return Path(out).with_suffix(JOURNAL_SUFFIX)


def candidate_key(x) -> str:
    """A candidate's key: the hash of its exact float64 bytes."""
    return hashlib.sha256(np.ascontiguousarray(x, dtype="<f8").tobytes()).hexdigest()[:32]


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=repr).encode()).hexdigest()


def _named_files(value, base: Path) -> dict[str, str]:
    """The sha256 of every file a string in ``value`` names (relative to ``base``)."""
    out: dict[str, str] = {}
    if isinstance(value, dict):
        for v in value.values():
            out |= _named_files(v, base)
    elif isinstance(value, (list, tuple)):
        for v in value:
            out |= _named_files(v, base)
    elif isinstance(value, str) and value:
        path = base / value
        if path.is_file():
            out[value] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def loss_identity(s: RefineSettings, config: ExperimentConfig, leap: LeapSettings,
                  base: Path) -> dict[str, str]:
    """What a candidate's loss depends on besides its vector, as a hash per part: the
    ``[refine]`` settings but :data:`SEARCH_ONLY`'s (and the rollout's constants), the
    experiment (robot config and leap settings), and the files it names (the sequences)."""
    loss = {k: v for k, v in asdict(s).items() if k not in SEARCH_ONLY}
    loss |= {"rollout_after_resume_s": ROLLOUT_AFTER_RESUME_S, "failed_loss": FAILED_LOSS}
    experiment = {"config": asdict(config), "leap": asdict(leap)}
    return {"refine": _digest(loss), "experiment": _digest(experiment),
            "files": _digest(_named_files(experiment, Path(base)))}


_IDENTITY_PARTS = {"refine": "its [refine] settings", "experiment": "its experiment",
                   "files": "the files its experiment names"}


class LossJournal:
    """Candidate losses by :func:`candidate_key`, kept in memory and, with a ``path``,
    appended to a JSON-lines file as they arrive: a header line (the format,
    :func:`loss_identity`, the git revision), then one ``{"key", "x", "loss"}`` line per
    candidate, each written whole in one write and flushed to disk. A line a kill cut short
    is dropped on reading."""

    def __init__(self, path: str | Path | None, identity: Mapping[str, str]) -> None:
        self.path = None if path is None else Path(path)
        self.identity = dict(identity)
        self.losses: dict[str, float] = {}
        self.read = 0  # losses read from the file when it was opened
        if self.path is None:
            return
        from hexleap.cluster import git_revision

        self.revision = git_revision()
        try:
            header = self._load() if self.path.is_file() else None
            if header is None:
                self._append({"journal": JOURNAL_FORMAT, "identity": self.identity,
                              "git_revision": self.revision}, truncate=True)
        except OSError as exc:
            raise HexleapError(f"cannot write the refine journal {self.path}: "
                               f"{exc.strerror or exc}") from None
        if self.read and header.get("git_revision") != self.revision:
            print(f"hexleap: note: resuming {self.read} journalled losses made by git "
                  f"revision {header.get('git_revision') or 'unknown'} with "
                  f"{self.revision or 'unknown'}", file=sys.stderr)

    def _load(self) -> dict | None:
        """Read the file: its header (None: no whole header line yet), its losses; refuse one
        of another refinement."""
        data = self.path.read_bytes()
        whole = data[:data.rfind(b"\n") + 1]  # a last line without its newline: cut short
        if len(whole) != len(data):
            with open(self.path, "r+b") as fh:
                fh.truncate(len(whole))
        lines = whole.decode("utf-8", errors="replace").splitlines()
        if not lines:
            return None
        try:
            header = json.loads(lines[0])
            ok = isinstance(header, dict) and header.get("journal") == JOURNAL_FORMAT
        except json.JSONDecodeError:
            ok = False
        if not ok:
            raise HexleapError(f"{self.path} is not a refine journal; move it away or choose "
                               "another --out (nothing was deleted)")
        theirs = header.get("identity") or {}
        differ = [what for part, what in _IDENTITY_PARTS.items()
                  if theirs.get(part) != self.identity.get(part)]
        if differ:
            raise HexleapError(f"{self.path} is the journal of another refinement "
                               f"({' and '.join(differ)} differ); delete it to start afresh "
                               "or choose another --out (nothing was deleted)")
        for number, line in enumerate(lines[1:], start=2):
            try:
                entry = json.loads(line)
                self.losses[str(entry["key"])] = float(entry["loss"])
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                raise HexleapError(f"{self.path} line {number} is not a journalled loss; "
                                   "delete the journal to start afresh") from None
        self.read = len(self.losses)
        return header

    def _append(self, entry: dict, truncate: bool = False) -> None:
        line = (json.dumps(entry, sort_keys=True) + "\n").encode()
        with open(self.path, "wb" if truncate else "ab") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())

    def __contains__(self, key: str) -> bool:
        return key in self.losses

    def __getitem__(self, key: str) -> float:
        return self.losses[key]

    def __len__(self) -> int:
        return len(self.losses)

    def add(self, key: str, x, loss: float) -> None:
        self.losses[key] = float(loss)
        if self.path is not None:
            try:
                # json writes floats with repr: a loss and a vector read back bit for bit
                self._append({"key": key, "x": [float(v) for v in x], "loss": float(loss)})
            except OSError as exc:
                raise HexleapError(f"cannot write the refine journal {self.path}: "
                                   f"{exc.strerror or exc}") from None


Evaluate = Callable[[list[np.ndarray]], Iterable[tuple[int, float]]]
"""Losses of candidates: (index into the list, loss) pairs, in any order, as they finish."""


class CandidateLosses:
    """The search's map (scipy's ``workers``): each candidate's loss from the journal, the
    others evaluated by ``evaluate`` and journalled as each arrives (a kill loses only the
    candidates still running). Counts the candidates :attr:`rolled_out` and those taken
    :attr:`from_journal`."""

    def __init__(self, journal: LossJournal, evaluate: Evaluate) -> None:
        self.journal, self.evaluate = journal, evaluate
        self.rolled_out = 0
        self.from_journal = 0

    def __call__(self, func, candidates) -> list[float]:
        xs = [np.array(x, dtype=float) for x in candidates]
        keys = [candidate_key(x) for x in xs]
        todo: dict[str, np.ndarray] = {}
        for key, x in zip(keys, xs):
            if key not in self.journal and key not in todo:
                todo[key] = x
        self.from_journal += len(xs) - len(todo)
        order = list(todo)
        for i, loss in self.evaluate([todo[k] for k in order]):
            self.journal.add(order[i], todo[order[i]], loss)
            self.rolled_out += 1
        return [self.journal[k] for k in keys]

    def loss(self, x) -> float:
        return self(None, [x])[0]


def local_evaluator(approaches: Approaches) -> Evaluate:
    """Roll out in this process, one candidate after another."""
    def evaluate(xs: list[np.ndarray]) -> Iterator[tuple[int, float]]:
        for i, x in enumerate(xs):
            yield i, float(approaches.loss(x))
    return evaluate


@dataclass(frozen=True)
class RolloutSetup:
    """What a Dask worker builds its approaches from (sent once, to every worker)."""

    settings: RefineSettings
    config: ExperimentConfig
    leap: LeapSettings
    base: Path
    key: str
    """The refinement's :func:`loss_identity`, digested: a worker's approaches are reused
    for the tasks of the same key."""


_WORKER_APPROACHES = threading.local()
"""A Dask worker thread's approaches (a worker with threads has one set per thread: a
rollout changes its trials' state)."""


def worker_loss(setup: RolloutSetup, x) -> float:
    """A candidate's loss on a Dask worker, its approaches built on the first call."""
    cached = getattr(_WORKER_APPROACHES, "value", None)
    if cached is None or cached[0] != setup.key:
        cached = (setup.key, Approaches(setup.settings, setup.config, setup.leap, setup.base))
        _WORKER_APPROACHES.value = cached
    return float(cached[1].loss(np.asarray(x, dtype=float)))


def dask_evaluator(client, setup) -> Evaluate:
    """Roll out on the Dask ``client``'s workers (``setup``: a :class:`RolloutSetup` or its
    future), each candidate a task."""
    from distributed import as_completed

    def evaluate(xs: list[np.ndarray]) -> Iterator[tuple[int, float]]:
        futures = {client.submit(worker_loss, setup, x, pure=False): i
                   for i, x in enumerate(xs)}
        try:
            for future in as_completed(futures):
                yield futures[future], float(future.result())
                future.release()
        except BaseException:
            client.cancel(list(futures))  # a candidate that raised stops the search
            raise
    return evaluate


def search(losses: CandidateLosses, x0: np.ndarray, bounds, s: RefineSettings,
           progress=None):
    """Differential evolution from ``x0`` within ``bounds``, its candidates' losses from
    ``losses``: (scipy's result, the loss of ``x0``). Deterministic: the same settings give
    the same candidates, so a journal answers them on a rerun."""
    from scipy.optimize import differential_evolution

    start_loss = losses.loss(x0)

    def callback(intermediate_result):  # scipy passes an OptimizeResult to this name
        if progress is not None:
            progress(intermediate_result)

    result = differential_evolution(losses.loss, bounds=bounds, x0=x0, maxiter=s.generations,
                                    popsize=s.popsize, seed=s.seed, polish=False, tol=0.0,
                                    init="latinhypercube", updating="deferred",
                                    workers=losses, callback=callback)
    return result, start_loss


def refine(s: RefineSettings, config: ExperimentConfig, leap: LeapSettings, base: Path,
           workers: int = 1, progress=None, scheduler: str | None = None,
           journal: str | Path | None = None) -> dict:
    """Run the search from the leap experiment (``config``, ``leap``, its folder ``base``);
    the best candidate's sequence, its shift and per-approach scores. ``workers`` > 1 or a
    ``scheduler``: the rollouts on Dask. ``journal``: the journal file to resume from and
    append to (None: none kept)."""
    wall0 = time.perf_counter()
    if scheduler:  # a bounded look before the approaches: Dask's connect can hang
        from hexleap.cluster import check_scheduler
        scheduler = check_scheduler(scheduler)
    identity = loss_identity(s, config, leap, base)
    book = LossJournal(journal, identity)  # a wrong journal is refused before any approach
    local = Approaches(s, config, leap, base)
    x0 = local.x0()

    def interrupted() -> Interrupted:
        kept = f"{len(book)} candidates' losses kept in {book.path}; run the same command " \
               "again to resume" if book.path is not None else "nothing kept (no journal)"
        return Interrupted(f"interrupted: {kept}")

    if workers > 1 or scheduler:
        from hexleap.cluster import dask_client

        setup = RolloutSetup(s, config, leap, Path(base), _digest(identity))
        with dask_client(workers, scheduler, interrupted) as client:
            losses = CandidateLosses(book, dask_evaluator(
                client, client.scatter(setup, broadcast=True, hash=False)))
            result, start_loss = search(losses, x0, local.bounds(), s, progress)
    else:
        losses = CandidateLosses(book, local_evaluator(local))
        try:
            result, start_loss = search(losses, x0, local.bounds(), s, progress)
        except Interrupted:
            raise
        except KeyboardInterrupt:
            raise interrupted() from None
    # the search's own loss of its best (scipy rescales result.x: its bytes need not be the
    # evaluated candidate's, so it is not looked up again)
    best, loss = (result.x, float(result.fun)) if result.fun < start_loss else (x0, start_loss)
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
            "trigger": local.leap.trigger, "loss": loss,
            "start_loss": float(start_loss), "scores": scores, "start_scores": start_scores,
            "moved": moved, "evaluations": int(result.nfev),
            "rolled_out": losses.rolled_out, "from_journal": losses.from_journal,
            "journal": None if book.path is None else str(book.path),
            "start_sequence": leap.sequence_file("B" if s.tripod == "B" else "A"),
            "approach_targets": {"d_j": leap.d_j, "d_j_b": d_j_b},
            "wall_time_s": time.perf_counter() - wall0}


def config_line(out: dict) -> str:
    """The config change the obstacle shift asks for: a range trigger regulates to d_j, a time
    trigger leaps where the start distance puts it (an edge trigger refines without a shift:
    :func:`load_refine_config`)."""
    if out["trigger"] == "ditch_edge":
        return "[leap] d_j unchanged (an edge trigger is refined without a shift)"
    if out["trigger"] == "range":
        pairs = out.get("targets") or {"d_j": out["d_j"]}
        return "[leap] " + ", ".join(f"{k} = {v}" for k, v in pairs.items())
    return f"[leap] start_distance = {out['start_distance']}"


def check_refine_out(path: str | Path) -> Path:
    """Say before the refinement if :func:`save_refined` could not write ``path`` (a ``.json``
    or ``.toml`` sequence), its ``.refine.json`` summary or its journal beside it."""
    path = LeapSequence.check_path(path, "--out")
    check_output_file(path.with_suffix(".refine.json"), "--out summary")
    check_output_file(journal_path(path), "--out journal")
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
            f"(start {list(s.start_distances)} m, seeds {list(s.seeds)}"
            + (f", floor frictions {list(s.approach_frictions)} in turn"
               if s.approach_frictions else "") + "); loss "
            f"{out['start_loss']:.3f} -> {out['loss']:.3f}; use {config_line(out)}")
    seq = replace(seq, note=note)
    seq.save(path)
    summary = {k: v for k, v in out.items() if k != "sequence"}
    write_text(path.with_suffix(".refine.json"), json.dumps(summary, indent=1), "--out summary")
    return path
