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
* ``hurdle``: the autonomous hurdle leap (branch ``leap``). NOT WIRED: the lead connects
  :func:`_hurdle_hook` to the leap runner when it is merged; until then a batch of this kind is
  refused with a one-line error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from hexleap.errors import HexleapError
from hexleap.lab.batch_config import TrialSpec
from hexleap.lab.trial import TrialOutcome


@dataclass(frozen=True)
class TrialKind:
    name: str
    description: str
    validate: Callable[[TrialSpec], None]
    run: Callable[[TrialSpec], TrialOutcome]
    build_model: Callable[[TrialSpec], object] | None = None


# -- plain running --------------------------------------------------------------------------------


def experiment_config(spec: TrialSpec):
    """The spec as a ``hexleap.sim`` :class:`ExperimentConfig` (seed = the trial's seed)."""
    from hexleap.sim.config import config_from_dict

    config = config_from_dict(spec.experiment, Path(spec.base_dir))
    if spec.params_overrides:
        config = type(config)(params=config.params.with_overrides(spec.params_overrides),
                              model=config.model, gait=config.gait, run=config.run)
    return config.with_changes(run={"seed": spec.seed, "duration": spec.duration})


def _validate_running(spec: TrialSpec) -> None:
    experiment_config(spec)
    instruments_of(spec)


def _build_running_model(spec: TrialSpec):
    from hexleap.robot.builder import compile_scene

    config = experiment_config(spec)
    return compile_scene(config.params, config.model)


def instruments_of(spec: TrialSpec):
    """The spec's ``[trial] instruments`` names as the instrumented runner's
    :class:`~hexleap.lab.instrumented.Instruments` (default set-ups; full state kept so the
    report can re-pose the robot for its filmstrip)."""
    from hexleap.lab.instrumented import instruments_named

    return instruments_named(spec.instruments, full_state=True)


def _run_running(spec: TrialSpec) -> TrialOutcome:
    from hexleap.lab.instrumented import run_instrumented

    outcome = run_instrumented(experiment_config(spec), seed=spec.seed,
                               instruments=instruments_of(spec), duration=spec.duration)
    outcome.row.update({k: v for k, v in spec.row().items() if k not in outcome.row})
    return outcome


# -- the hurdle leap (branch `leap`) ---------------------------------------------------------------


def _hurdle_hook(spec: TrialSpec) -> None:
    """HOOK for the lead: validate/run/build a hurdle-leap trial with H3's leap runner
    (``hexleap sim run experiments/hurdle.toml``), mapping ``spec.start_distance`` to the
    obstacle distance and the leap's JSON record to the row (``cleared``, ``d_j``,
    ``first_step_distance``, ...: :func:`~hexleap.lab.trial.flatten_record` makes it a row,
    ``transitions`` becoming JSON text), plus the times the report reads: ``first_touchdown_s``,
    ``second_touchdown_s``, ``takeoff_s``, ``landing_s`` (P_A, P_C, last take-off, P_E). Run
    it as ``run_instrumented(config, controller=leap_controller, model=hurdle_scene,
    instruments=instruments_of(spec))``: the controller's ``phase`` is recorded, its ``row()``
    (if it has one) joins the row, and ``sim_qpos`` is kept for the filmstrip."""
    raise HexleapError("[trial] kind = 'hurdle' is not wired to the leap runner yet; use "
                       "kind = 'run'")


def _hurdle_run(spec: TrialSpec) -> TrialOutcome:
    _hurdle_hook(spec)
    raise AssertionError("unreachable")


def _synthetic_kind() -> TrialKind:
    from hexleap.lab import synthetic

    return TrialKind("synthetic", "a known projectile flight with marker noise (no physics)",
                     synthetic.validate, synthetic.run, None)


TRIAL_KINDS: dict[str, TrialKind] = {
    "run": TrialKind("run", "Buehler-clock running on flat ground", _validate_running,
                     _run_running, _build_running_model),
    "hurdle": TrialKind("hurdle", "the autonomous hurdle leap (not wired yet)", _hurdle_hook,
                        _hurdle_run, None),
    "synthetic": _synthetic_kind(),
}
"""Trial kinds by name. Tests add synthetic kinds here to exercise the batch mechanics."""
