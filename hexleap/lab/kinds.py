"""Trial kinds: what one batch trial runs, by the name ``[trial] kind`` gives.

A kind is three functions of a :class:`~hexleap.lab.batch_config.TrialSpec`: ``validate``
(raise :class:`HexleapError` for a spec that cannot run; the batch checks every spec before
it starts), ``run`` (the trial, returning a :class:`~hexleap.lab.trial.TrialOutcome`) and
``build_model`` (the MuJoCo scene the trial ran in, so that a report can re-pose the robot from
the recorded ``sim_qpos``).

* ``run``: plain Buehler-clock running on flat ground (``hexleap.sim``). FALLBACK: until the
  instrumented runner (``hexleap.lab.instrumented.run_instrumented``, branch ``lab``) is merged,
  :func:`_run_running_fallback` runs ``RobotSim`` itself and records only the simulator's true
  state (``sim_*`` arrays, ``sim_qpos`` for the filmstrip). When ``run_instrumented`` can be
  imported it is used instead (:func:`_run_running`); its outcome must carry ``sim_qpos`` for
  the report's filmstrip.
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

import numpy as np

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


def flatten_record(record: dict, prefix: str = "") -> dict:
    """A runner's JSON-like record as row scalars: nested tables become ``outer_inner`` keys
    (``takeoff: {vx}`` -> ``takeoff_vx``), lists become JSON text (``transitions``), None is
    left out. Dotted names are kept for drawn values, so none are made here."""
    import json

    row: dict = {}
    for key, value in record.items():
        name = f"{prefix}{key}".replace(".", "_")
        if isinstance(value, dict):
            row.update(flatten_record(value, f"{name}_"))
        elif isinstance(value, (list, tuple)):
            row[name] = json.dumps(value, default=float)
        elif isinstance(value, (bool, int, float, str, np.generic)):
            row[name] = value.item() if isinstance(value, np.generic) else value
    return row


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
    from hexleap.lab.instrumented import Instruments

    names = set(spec.instruments)
    unknown = names - {"markers", "plate", "imu", "rangefinder"}
    if unknown:
        raise HexleapError(f"[trial] instruments: unknown {sorted(unknown)!r}; known: "
                           "markers, plate, imu, rangefinder")
    default = Instruments()
    return Instruments(markers=default.markers if "markers" in names else None,
                       plate=default.plate if "plate" in names else None,
                       imu=default.imu if "imu" in names else None,
                       rangefinder="rangefinder" in names, full_state=True)


def _run_running(spec: TrialSpec) -> TrialOutcome:
    from hexleap.lab.instrumented import run_instrumented

    outcome = run_instrumented(experiment_config(spec), seed=spec.seed,
                               instruments=instruments_of(spec), duration=spec.duration)
    outcome.row.update({k: v for k, v in spec.row().items() if k not in outcome.row})
    return outcome


class SimRecording:
    """The simulator's true state at every control step of a :class:`RobotSim` run: the
    ``sim_*`` arrays of :mod:`hexleap.lab.trial` plus the run's :class:`Trajectory` (for
    ``hexleap.sim.simulation.measure``). Any trial kind that steps a ``RobotSim`` can use it."""

    def __init__(self, sim, n: int) -> None:
        from hexleap.robot import constants as C
        from hexleap.sim.simulation import Trajectory

        m = sim.model
        self.sim, self.done = sim, 0
        self.traj = Trajectory(np.zeros(n), np.zeros((n, 7)), np.zeros((n, 6)),
                               np.zeros((n, 6)), np.zeros(n, dtype=int), np.zeros(n))
        self.qpos, self.com, self.hips = np.zeros((n, m.nq)), np.zeros((n, 3)), np.zeros((n, 2, 3))
        self._legs = np.array([[m.body(C.leg_body(leg)).id for leg in C.LEGS
                                if leg.startswith(end)] for end in ("front", "hind")])
        self._root = slice(sim.index.root_qpos, sim.index.root_qpos + 7)

    def record(self) -> None:
        """Append the current state (call after each control step)."""
        i, d, tr = self.done, self.sim.data, self.traj
        tr.time[i] = d.time
        tr.root_qpos[i] = d.qpos[self._root]
        tr.hip_angle[i] = d.qpos[self.sim.index.hip_qpos]
        tr.voltage[i] = d.ctrl
        tr.n_contacts[i] = d.ncon
        if d.ncon:
            tr.max_penetration[i] = -d.contact.dist[:d.ncon].min()
        self.qpos[i] = d.qpos
        self.com[i] = d.subtree_com[self.sim.index.chassis]
        self.hips[i] = d.xpos[self._legs].mean(axis=1)
        self.done = i + 1

    def arrays(self) -> dict[str, np.ndarray]:
        from hexleap.sim.simulation import pitch

        n, tr = self.done, self.traj
        return {"sim_time_s": tr.time[:n], "sim_com": self.com[:n],
                "sim_pitch": pitch(tr.root_qpos[:n, 3:7]), "sim_qpos": self.qpos[:n],
                "sim_hip_front": self.hips[:n, 0], "sim_hip_rear": self.hips[:n, 1],
                "sim_n_contacts": tr.n_contacts[:n]}


def run_recorded(sim, n: int, step: Callable[[], None] | None = None):
    """``n`` control steps of ``sim`` (``step``: one control step, default ``sim.step()``),
    recorded; a divergence stops the run. Returns (recording, error message, warnings)."""
    from hexleap.sim.simulation import SimulationDiverged

    rec = SimRecording(sim, n)
    step = step or sim.step
    for _ in range(n):
        try:
            step()
        except SimulationDiverged as exc:
            return rec, str(exc), list(exc.warnings)
        rec.record()
    return rec, "", []


def _run_running_fallback(spec: TrialSpec) -> TrialOutcome:
    """FALLBACK (the lead replaces it by ``run_instrumented``): a ``RobotSim`` run recording the
    simulator's true state at the 500 Hz control rate, no instruments."""
    from hexleap.sim.simulation import RobotSim, measure

    config = experiment_config(spec)
    sim = RobotSim(config)
    rec, error, warnings = run_recorded(sim, int(round(spec.duration / sim.control_dt)))
    if rec.done > 2:
        result = measure(rec.traj, rec.done, config, sim).to_dict()
        for key in ("error", "warnings", "extra"):
            result.pop(key, None)
        row = flatten_record(result)
    else:
        row = {"duration": float(sim.data.time)}
    row.update(spec.row())
    row.update(failed=bool(error), reason=error, warnings=",".join(warnings),
               instruments="none (fallback runner: simulator state only)")
    return TrialOutcome(row, rec.arrays())


# -- the hurdle leap (branch `leap`) ---------------------------------------------------------------


def _hurdle_hook(spec: TrialSpec) -> None:
    """HOOK for the lead: validate/run/build a hurdle-leap trial with H3's leap runner
    (``hexleap sim run experiments/hurdle.toml``), mapping ``spec.start_distance`` to the
    obstacle distance and the leap's JSON record to the row (``cleared``, ``d_j``,
    ``first_step_distance``, ...: :func:`flatten_record` makes it a row, ``transitions``
    becoming JSON text), plus the times the report reads: ``first_touchdown_s``,
    ``second_touchdown_s``, ``takeoff_s``, ``landing_s`` (P_A, P_C, last take-off, P_E). The
    leap's RobotSim steps can be recorded with :func:`run_recorded` (``step`` = one step of the
    leap controller), giving the ``sim_*`` arrays and ``sim_qpos`` for the filmstrip."""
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
