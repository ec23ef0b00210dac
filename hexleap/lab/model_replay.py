"""The sagittal model judged on a batch's stored leap trials (``hexleap lab replay DIR``).

Every finished hurdle trial of a results directory is replayed from its stored state with the
model's current parameters (:mod:`hexleap.lab.replay`; the trial's scene and settings rebuilt
from the batch's manifest, as the report's filmstrip rebuilds them), and the replays are
summed up per step: the median and the worst |model - robot| of each quantity at take-off, over
the trials, beside the tolerance.

Which trials the model was identified on is in its identification file
(:func:`hexleap.model.sagittal.settings.read_identified`: their seeds and start distances);
:func:`identified_on` says which of a directory's trials are among them, so a judgement on
training trials says so.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hexleap.config_tables import from_table
from hexleap.errors import HexleapError
from hexleap.lab.batch_config import stored_batch_config
from hexleap.lab.kinds import TRIAL_KINDS, leap_config
from hexleap.lab.replay import (QUANTITIES, STEPS, StepInput, TrialReplay, leap_from_trigger,
                                replay_inputs, step_inputs)
from hexleap.lab.store import ResultStore
from hexleap.model.sagittal import SagittalModel, SagittalSettings, build_model
from hexleap.robot.config import ModelConfig


@dataclass
class StoredLeap:
    """One stored trial ready to replay: its identity and its steps' replay inputs."""

    index: int
    seed: int
    start_distance: float
    inputs: dict[str, StepInput] = field(repr=False)


@dataclass
class StoredBatch:
    """A results directory's replayable trials (and why the others are not)."""

    results: Path
    manifest: dict
    model: SagittalModel = field(repr=False)
    trials: list[StoredLeap]
    skipped: list[tuple[int, str]]


def _legs(config: ModelConfig, leg_variant: str | None) -> ModelConfig:
    return config if leg_variant is None else replace(config, leg_variant=leg_variant)


def _key(spec) -> str:
    """What a trial's robot and scene depend on but its start distance."""
    return json.dumps([spec.experiment, spec.params_overrides], sort_keys=True, default=str)


def load_batch(results: str | Path, settings: SagittalSettings | None = None,
               leg_variant: str | None = None) -> StoredBatch:
    """Every finished trial of the hurdle batch in ``results``, as replay inputs on the model
    with ``settings`` (default: the package's) and the robot's legs (``leg_variant``: the
    model's own instead, ``[model] leg_variant``'s names, for a study of what matters);
    failed trials and trials that cannot be replayed are listed with their reasons."""
    results = Path(results)
    if not results.is_dir():
        raise HexleapError(f"results directory not found: {results}")
    store = ResultStore(results)
    manifest = store.manifest()
    config = stored_batch_config(manifest)
    if config.kind != "hurdle":
        raise HexleapError(f"{results} holds '{config.kind}' trials; the model replays hurdle "
                           "leaps")
    finished = store.finished()
    if not finished:
        raise HexleapError(f"{results} holds no finished trials yet")
    kind = TRIAL_KINDS["hurdle"]
    scenes: dict[str, object] = {}
    models: dict[str, SagittalModel] = {}
    trials, skipped = [], []
    model = None
    for i in finished:
        outcome = store.load(i)
        row = outcome.row
        if row.get("failed"):
            skipped.append((i, f"the trial failed: {row.get('reason', '')}"))
            continue
        spec = config.spec(i)
        run_config, leap, _ = leap_config(spec)
        key = _key(spec)
        if key not in scenes:  # one compile per robot: the obstacle's place does not matter
            scenes[key] = kind.build_model(spec)
            models[key] = build_model(run_config.params, _legs(run_config.model, leg_variant),
                                      settings)
        model = models[key]
        try:
            inputs = step_inputs(row, outcome.arrays, run_config, leap, Path(spec.base_dir),
                                 scenes[key], model)
        except HexleapError as exc:  # ReplayError, or a sequence file gone: that trial's reason
            skipped.append((i, str(exc)))
            continue
        trials.append(StoredLeap(i, int(row.get("seed", spec.seed)), float(spec.start_distance),
                                 inputs))
    if len(models) > 1:
        raise HexleapError(f"{results}: its trials are of {len(models)} different robots; "
                           "replay one robot's batch at a time")
    if model is None:  # no trial ran: the batch's robot all the same
        run_config = leap_config(config.spec(finished[0]))[0]
        model = build_model(run_config.params, _legs(run_config.model, leg_variant), settings)
    return StoredBatch(results, manifest, model, trials, skipped)


@dataclass
class BatchReplay:
    """The replays of a batch's trials with one model."""

    batch: StoredBatch
    settings: SagittalSettings
    replays: list[tuple[StoredLeap, TrialReplay]]

    def errors(self, step: str, q: str) -> np.ndarray:
        """|model - robot| of ``q`` at ``step``'s take-off over the trials that replayed it."""
        return np.array([r.steps[step].error[q] for _, r in self.replays
                         if step in r.steps and r.steps[step].error is not None])

    def medians(self) -> dict[str, dict[str, float]]:
        return {s: {q: _stat(np.median, self.errors(s, q)) for q in QUANTITIES} for s in STEPS}

    def worst(self) -> dict[str, dict[str, float]]:
        return {s: {q: _stat(np.max, self.errors(s, q)) for q in QUANTITIES} for s in STEPS}

    def failures(self) -> list[tuple[int, str]]:
        """Trials whose replay of a step did not take off (their reasons)."""
        return [(t.index, r.reason) for t, r in self.replays if r.reason]

    def per_trial(self) -> list[dict]:
        out = []
        for t, r in self.replays:
            entry: dict = {"trial": t.index, "seed": t.seed, "start_distance": t.start_distance}
            for s in STEPS:
                step = r.steps.get(s)
                if step is not None:
                    entry[s] = {"robot": step.robot, "model": step.model, "error": step.error}
            if r.reason:
                entry["reason"] = r.reason
            out.append(entry)
        return out


def from_trigger(batch: StoredBatch) -> dict:
    """Every stored leap predicted whole from its trigger (:func:`leap_from_trigger`): per
    quantity the median and worst |model - robot| at the second take-off over the leaps the
    model took off on, those leaps' count, and the others with their reasons."""
    errors, failed = [], []
    for t in batch.trials:
        r = leap_from_trigger(batch.model, t.inputs)
        if r.error is None:
            failed.append({"trial": t.index, "reason": r.reason})
        else:
            errors.append(r.error)
    out = {"trials": len(errors), "failed": failed,
           "median": {q: _stat(np.median, np.array([e[q] for e in errors])) for q in QUANTITIES},
           "worst": {q: _stat(np.max, np.array([e[q] for e in errors])) for q in QUANTITIES},
           "per_trial": errors}
    return out


def _stat(f, values: np.ndarray) -> float:
    return float(f(values)) if len(values) else math.nan


def replay_batch(batch: StoredBatch, model: SagittalModel | None = None) -> BatchReplay:
    """Every trial of ``batch`` replayed on ``model`` (default: the batch's)."""
    model = model or batch.model
    return BatchReplay(batch, model.settings,
                       [(t, replay_inputs(t.inputs, model)) for t in batch.trials])


def model_variant(changes: list[str]) -> tuple[SagittalSettings, str | None]:
    """The package's model with ``KEY=VALUE`` changes (``[sagittal]`` keys, or
    ``leg_variant``: the model's legs), TOML values; unknown keys and bad values are
    one-line errors."""
    table: dict = {}
    leg = None
    for change in changes:
        key, sep, text = change.partition("=")
        key = key.strip()
        if not sep or not key:
            raise HexleapError(f"--variant {change!r}: write KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()  # a bare word: a string
        if key == "leg_variant":
            leg = ModelConfig(leg_variant=str(value)).leg_variant  # its own check
        else:
            table[key] = value
    return from_table(SagittalSettings, table, "sagittal"), leg


def identified_on(batch: StoredBatch, identification: dict) -> list[int]:
    """The trials of ``batch`` that are among those an identification (its
    ``[identification]`` table) was fitted on: the same seed and start distance."""
    fitted = {(int(t["seed"]), round(float(t["start_distance"]), 9))
              for t in identification.get("trials", [])}
    return [t.index for t in batch.trials
            if (t.seed, round(t.start_distance, 9)) in fitted]


__all__ = ["load_batch", "replay_batch", "identified_on", "model_variant", "StoredBatch", "StoredLeap",
           "BatchReplay"]
