"""Trial kinds: what one batch trial runs, by the name ``[trial] kind`` gives.

A kind is three functions of a :class:`~hexleap.lab.batch_config.TrialSpec`: ``validate``
(raise :class:`HexleapError` for a spec that cannot run; the batch checks every spec before
it starts), ``run`` (the trial, returning a :class:`~hexleap.lab.trial.TrialOutcome`) and
``build_model`` (the MuJoCo scene the trial ran in, so that a report can re-pose the robot from
the recorded ``sim_qpos``).

* ``run``: plain Buehler-clock running on flat ground (``hexleap.sim``), through the
  instrumented runner :func:`hexleap.lab.instrumented.run_instrumented` (its full state kept:
  ``sim_qpos`` for the report's filmstrip).
* ``synthetic``: no physics; a known projectile flight with marker noise
  (:mod:`hexleap.lab.synthetic`), for testing the batch and the report against closed forms.
* ``hurdle``: the autonomous hurdle leap (:mod:`hexleap.sim.leap_trial`) with the lab's
  instruments on its control loop (:mod:`hexleap.lab.leap_kind`); the experiment is a leap
  config (``base = "hurdle.toml"``) and ``[trial] start_distance`` the leap's (front of the
  robot to the hurdle).
* ``leap``: the same leap, bare: no instruments, no model replay, only the leap's record
  (``hexleap sim run``'s, field for field): the row its scalars (:func:`flatten_record`), the
  one array ``leap_record`` the record as JSON text. What a leap sweep and a success map run
  (a few seconds a trial, a few kilobytes stored).

In both leap kinds ``leap.start_distance`` in ``[set]`` or ``[vary]`` is
``trial.start_distance`` (:attr:`TrialKind.aliases`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from hexleap.errors import HexleapError
from hexleap.lab import synthetic
from hexleap.lab.instrumented import instruments_named, run_instrumented
from hexleap.lab.leap_kind import run_leap_lab, split_lab_table
from hexleap.lab.trial import TrialOutcome, TrialSpec, flatten_record
from hexleap.robot.builder import compile_scene
from hexleap.robot.scenes import compile_obstacle_scene, obstacle_position
from hexleap.sim.config import config_from_dict
from hexleap.sim.leap_config import grippy_sequence, leap_config_from_dict, leap_sequence
from hexleap.sim.leap_trial import LeapTrial


@dataclass(frozen=True)
class TrialKind:
    name: str
    description: str
    validate: Callable[[TrialSpec], None]
    run: Callable[[TrialSpec], TrialOutcome]
    build_model: Callable[[TrialSpec], object] | None = None
    tables: tuple[str, ...] | None = None
    """The experiment's tables (and top-level keys) the kind reads; None: any."""
    aliases: Mapping[str, str] = field(default_factory=dict)
    """Dotted names of ``[set]`` / ``[vary]`` that mean another (``leap.start_distance``:
    ``trial.start_distance`` in a leap trial, which starts the leap there)."""
    success: Callable[[TrialSpec], str | None] | None = None
    """The row key (a bool) saying whether a trial of this spec succeeded, the count of a
    success map (``cleared``); None, or a None from it: its trials have none."""


# -- plain running --------------------------------------------------------------------------------


def experiment_config(spec: TrialSpec):
    """The spec as a ``hexleap.sim`` :class:`ExperimentConfig` (seed = the trial's seed)."""

    config = config_from_dict(spec.experiment, Path(spec.base_dir))
    if spec.params_overrides:
        config = replace(config, params=config.params.with_overrides(spec.params_overrides))
    return config.with_changes(run={"seed": spec.seed, "duration": spec.duration})


def _validate_running(spec: TrialSpec) -> None:
    experiment_config(spec)
    instruments_of(spec)


def _build_running_model(spec: TrialSpec):
    config = experiment_config(spec)
    return compile_scene(config.params, config.model)


def instruments_of(spec: TrialSpec):
    """The spec's ``[trial] instruments`` names as the instrumented runner's
    :class:`~hexleap.lab.instrumented.Instruments` (default set-ups; full state kept so the
    report can re-pose the robot for its filmstrip)."""

    return instruments_named(spec.instruments, full_state=True)


def _run_running(spec: TrialSpec) -> TrialOutcome:

    outcome = run_instrumented(experiment_config(spec), seed=spec.seed,
                               instruments=instruments_of(spec), duration=spec.duration)
    outcome.row.update({k: v for k, v in spec.row().items() if k not in outcome.row})
    return outcome


# -- the hurdle leap ------------------------------------------------------------------------------


def leap_config(spec: TrialSpec):
    """The spec as the leap's (robot config, leap settings, lab stop): ``[trial]
    start_distance`` is the leap's start distance (front of the robot to the obstacle's near
    face, ``[leap] start_distance``; a batch may name it either way,
    :mod:`hexleap.lab.batch_config`), the trial's seed the run's (rangefinder noise and
    ``[run] initial_noise``), drawn ``params.*`` the robot's, ``scene.*`` the obstacle's size
    and ``run.*`` (``run.start_yaw_deg``) the run's; ``[lab] stop`` is the lab's own
    (:mod:`hexleap.lab.leap_kind`)."""
    experiment, stop = split_lab_table(spec.experiment)
    if "leap" not in experiment:
        raise HexleapError("kind = 'hurdle' needs a leap experiment with a [leap] table "
                           "(base = \"hurdle.toml\" at the top of the batch config)")
    config, leap = leap_config_from_dict(experiment, Path(spec.base_dir))
    if leap.sweep_starts:
        raise HexleapError("[leap] sweep_starts: a batch draws its own start distances; "
                           "remove the sweep from the experiment")
    if spec.params_overrides:
        config = replace(config, params=config.params.with_overrides(spec.params_overrides))
    config = config.with_changes(run={"seed": spec.seed, "duration": spec.duration})
    return config, replace(leap, start_distance=spec.start_distance), stop


def _validate_hurdle(spec: TrialSpec) -> None:

    config, leap, _ = leap_config(spec)  # replace() re-checks the start distance
    leap_sequence(config, leap, Path(spec.base_dir))
    leap_sequence(config, leap, Path(spec.base_dir), "B")
    grippy_sequence(leap, Path(spec.base_dir))
    if leap.model_design:
        from hexleap.lab.leap_kind import load_design
        load_design(Path(spec.base_dir), leap.model_design)
    instruments_of(spec)


def _run_hurdle(spec: TrialSpec) -> TrialOutcome:

    config, leap, stop = leap_config(spec)
    outcome = run_leap_lab(config, leap, Path(spec.base_dir), instruments_of(spec),
                           spec.duration, stop)
    outcome.row.update({k: v for k, v in spec.row().items() if k not in outcome.row})
    outcome.row["start_distance"] = spec.start_distance
    return outcome


def _build_hurdle_model(spec: TrialSpec):
    config, leap, _ = leap_config(spec)
    return compile_obstacle_scene(leap.scene, config.params, config.model,
                                  obstacle_position(config.params, leap.start_distance),
                                  config.scene)


def _hurdle_success(spec: TrialSpec) -> str | None:
    """``cleared``, but for trials stopped after their trigger (``lab.stop``): no leap ran."""
    _, stop = split_lab_table(spec.experiment)
    return None if stop == "trigger" else "cleared"


# -- the bare leap --------------------------------------------------------------------------------


LEAP_RECORD = "leap_record"
"""A ``leap`` trial's one array: its leap record (``LeapTrialResult.to_dict()``) as JSON."""


def _validate_leap(spec: TrialSpec) -> None:
    _, stop = split_lab_table(spec.experiment)
    if stop != "end":
        raise HexleapError(f"lab.stop = {stop!r}: a 'leap' trial runs its whole duration "
                           "(stop after the trigger in an instrumented 'hurdle' trial)")
    config, leap, _ = leap_config(spec)
    leap_sequence(config, leap, Path(spec.base_dir))
    leap_sequence(config, leap, Path(spec.base_dir), "B")


def _run_leap(spec: TrialSpec) -> TrialOutcome:
    """The leap trial as ``hexleap sim run`` runs it: its record, nothing recorded beside."""
    config, leap, _ = leap_config(spec)
    trial = LeapTrial(config, leap, Path(spec.base_dir))
    trial.advance(int(round(spec.duration / trial.sim.control_dt)))
    record = trial.result(predict=True).to_dict()
    row = {**spec.row(), "failed": bool(record["failed"]),
           "reason": record["error"] if record["failed"] else "",
           "note": "" if record["failed"] else record["error"],
           "warnings": ",".join(record["warnings"])}
    row.update(flatten_record({k: v for k, v in record.items()
                               if k not in ("failed", "error", "warnings", "wall_time_s")}))
    row["start_distance"] = spec.start_distance
    return TrialOutcome(row, {LEAP_RECORD: np.array(json.dumps(record))})


def leap_record(outcome: TrialOutcome) -> dict | None:
    """A stored ``leap`` trial's record (None for a trial that failed before it had one)."""
    text = outcome.arrays.get(LEAP_RECORD)
    return None if text is None else json.loads(str(text))


_ROBOT_TABLES = ("params", "model", "gait", "run")
"""An experiment's robot: its parameter file and sections (:mod:`hexleap.sim.config`)."""


_LEAP_ALIASES = {"leap.start_distance": "trial.start_distance"}


def _synthetic_kind() -> TrialKind:

    return TrialKind("synthetic", "a known projectile flight with marker noise (no physics)",
                     synthetic.validate, synthetic.run, None, (synthetic.SECTION,),
                     success=lambda spec: "cleared")


TRIAL_KINDS: dict[str, TrialKind] = {
    "run": TrialKind("run", "Buehler-clock running on flat ground", _validate_running,
                     _run_running, _build_running_model, _ROBOT_TABLES),
    "hurdle": TrialKind("hurdle", "the autonomous hurdle leap", _validate_hurdle, _run_hurdle,
                        _build_hurdle_model, (*_ROBOT_TABLES, "scene", "leap", "lab"),
                        _LEAP_ALIASES, _hurdle_success),
    "leap": TrialKind("leap", "the autonomous leap, its record only (no instruments)",
                      _validate_leap, _run_leap, _build_hurdle_model,
                      (*_ROBOT_TABLES, "scene", "leap", "lab"), _LEAP_ALIASES,
                      lambda spec: "cleared"),
    "synthetic": _synthetic_kind(),
}
"""Trial kinds by name. Tests add synthetic kinds here to exercise the batch mechanics."""
