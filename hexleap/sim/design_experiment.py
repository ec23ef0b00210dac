"""A leap experiment designed on the model: ``hexleap plan leap --gait-config CONFIG
--write-config OUT.toml``.

The robot (MuJoCo) runs its approaches to the leap's trigger under CONFIG's gait, sensing and
regulation (:func:`hexleap.sim.approaches.robot_approaches`); the sagittal model designs each
lead tripod's sequence on them (or one for both) from the three-leg model's design
(:func:`hexleap.planning.margin_design.design_lead`); after each round the approaches run again
to the new targets ``d_j`` (a new target changes the regulated strides, so the state at the
trigger). The result is written as a runnable experiment: CONFIG's tables with its ``[leap]``
on the new sequences and targets, the sequences beside it (one per lead tripod,
``sequences/<OUT>_a.json``, ``_b.json``; with ``[design] one_sequence`` or ``a_for_both`` one
for both, ``<OUT>.json``) and the model's prediction of both leads' leaps
(``sequences/<OUT>_prediction.json``, the experiment's ``[leap] model_design``). Nothing is
refined on the robot: the robot only supplies the states the leap starts from (with
``[design] from_first_release``: its states after the first release of the config's first
step, which the design keeps).
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hexleap.control.leap_controller import sequence_from_knots
from hexleap.errors import HexleapError
from hexleap.files import (PATH_KEYS, check_output_file, output_dir, read_config, toml_text,
                           write_text)
from hexleap.model.sagittal import build_model
from hexleap.planning.leap_design import (ROBOT_RUNNING_STATE_FILE, RobotRunningState,
                                          design_knots, design_leap)
from hexleap.planning.leap_sequence import SequenceKnots
from hexleap.planning.margin_design import (FIRST_STEP_KNOTS, LANDING_KNOTS, DesignApproach,
                                            DesignSettings, LeadDesign,
                                            design_lead, predict_leap, prediction_steps)
from hexleap.robot.scenes import compile_obstacle_scene
from hexleap.sim.approaches import Approach, robot_approaches
from hexleap.sim.leap_config import leap_config_from_dict, leap_sequence

SEQUENCES_DIR = "sequences"
"""The designed sequences go here, beside the written experiment."""


@dataclass
class DesignOutcome:
    """What :func:`design_experiment` wrote and found."""

    config: Path
    files: dict[str, Path]
    leads: dict[str, LeadDesign]
    d_j: float
    d_j_b: float
    approaches: list[Approach]
    wall_time_s: float


def check_design_outputs(out: str | Path, one_file: bool = False) -> dict[str, Path]:
    """The files the design will write, each checked now (before minutes of work):
    ``one_file``: one sequence for both leads (``<OUT>.json``), else one per lead tripod."""
    out = Path(out)
    if out.suffix != ".toml":
        raise HexleapError(f"--write-config {out}: give a .toml file (a leap experiment)")
    check_output_file(out, "--write-config")
    seq_dir = output_dir(out.parent / SEQUENCES_DIR)
    files = {"config": out, "prediction": seq_dir / f"{out.stem}_prediction.json"}
    files |= ({"AB": seq_dir / f"{out.stem}.json"} if one_file else
              {"A": seq_dir / f"{out.stem}_a.json", "B": seq_dir / f"{out.stem}_b.json"})
    for name, path in files.items():
        if name != "config":
            check_output_file(path, "--write-config")
    return files


def design_experiment(gait_config: str | Path, out: str | Path,
                      settings: DesignSettings = DesignSettings(), workers: int = 1,
                      running_state: str | Path | None = None,
                      progress: Callable[[str], None] | None = None) -> DesignOutcome:
    """Design the leap of ``gait_config`` on the model and write the experiment ``out``."""
    wall0 = time.perf_counter()
    gait_config = Path(gait_config)
    files = check_design_outputs(out, settings.one_file)
    data = read_config(gait_config, "--gait-config")
    config, leap = leap_config_from_dict(data, gait_config.parent)
    if leap.scene != "hurdle" or leap.trigger != "range":
        raise HexleapError(f"--gait-config {gait_config}: the design is for the hurdle leap "
                           "triggered by the rangefinder ([leap] scene = \"hurdle\", trigger = "
                           "\"range\")")
    leap = replace(leap, sweep_starts=None, sweep_seeds=None)
    say = progress or (lambda _msg: None)
    # the three-leg model's design: the leap's shape, where the search starts
    running = RobotRunningState.load(running_state or ROBOT_RUNNING_STATE_FILE)
    start = design_knots(config.params, design_leap(
        config.params, running, obstacle_height=config.scene.hurdle_height))
    pinned: dict[str, float] = {}
    run_on = None
    if settings.from_first_release or settings.keep_landing:
        given = _config_knots(config, leap, gait_config)
        kept = ((FIRST_STEP_KNOTS if settings.from_first_release else ())
                + (LANDING_KNOTS if settings.keep_landing else ()))
        pinned = {name: getattr(given, name) for name in kept}
    if settings.from_first_release:
        # the first step is the one the robot runs into (the config's); the search the rest,
        # from the config's sequence
        start, run_on = given, given.t_release1
    start = replace(start, t_resume=settings.t_resume)
    model = build_model(config.params, config.model)
    scene = compile_obstacle_scene("hurdle", config.params, config.model, 1.0, config.scene)
    # the sequence groups: one for both leads (B-led leaps run it mirrored) or one each;
    # a_for_both: A's, designed on the A-led approaches, serves B too
    groups = ("AB",) if settings.one_sequence else ("A",) if settings.a_for_both else ("A", "B")
    follows = {"A": "AB"} if settings.a_for_both else {}  # the leads a group's shift moves
    starts = {group: start for group in groups}
    targets = {"A": leap.d_j, "B": leap.d_j if leap.d_j_b is None or settings.one_file
               else leap.d_j_b}
    designs: dict[str, LeadDesign] = {}
    predictions = {group: 0 for group in groups}  # leaps predicted, all rounds (the bench)
    approaches: list[Approach] = []
    asked = settings  # (each round after the first halves its generations)
    for rnd in range(settings.rounds):
        run_leap = replace(leap, d_j=targets["A"], d_j_b=targets["B"])
        say(f"round {rnd + 1} of {settings.rounds}: {len(settings.approach_seeds)} robot "
            f"approaches to d_j {targets['A']:.4f} (A), {targets['B']:.4f} m (B)")
        approaches = _approaches(config, run_leap, gait_config.parent, settings, run_on)
        for group in groups:
            mine = [_design_approach(a, model, scene, config)
                    for a in approaches if a.lead in group]
            missing = set(group) - {a.lead for a in mine}
            if missing:
                raise HexleapError(f"no approach of {gait_config} led by tripod "
                                   f"{''.join(sorted(missing))}: give [design] approach "
                                   "starts that end on both tripods")
            say(f"  tripods {group}: searching on {len(mine)} approaches")
            done = design_lead(model, mine, config.gait, settings, starts[group], workers,
                               progress=lambda loss, group=group: say(
                                   f"    tripods {group}: best loss {loss:.4f}"),
                               pinned=pinned)
            predictions[group] += done.evaluations * len(mine)
            for lead in follows.get(group, group):
                targets[lead] += done.shift
            starts[group] = done.knots
            designs[group] = done
            say(f"  tripods {group}: loss {done.start_loss:.3f} -> {done.loss:.3f}, d_j "
                f"{targets[group[0]]:.4f} m")
        # the next round searches on from this one's design, on the new approaches
        settings = replace(settings, generations=max(1, settings.generations // 2))
    leads = {lead: designs[group] for group in groups for lead in follows.get(group, group)}
    _write(files, data, gait_config, config, designs, targets, model, scene, approaches,
           asked, predictions)
    return DesignOutcome(files["config"], files, leads, targets["A"], targets["B"],
                         approaches, time.perf_counter() - wall0)


def _config_knots(config, leap, gait_config: Path) -> SequenceKnots:
    """The knots of the gait config's sequence (A's): what ``[design] from_first_release``
    and ``keep_landing`` keep."""
    seq = leap_sequence(config, leap, gait_config.parent, "A")
    try:
        return SequenceKnots(**seq.knots)
    except TypeError:
        raise HexleapError(f"--gait-config {gait_config}: [design] from_first_release and "
                           "keep_landing keep knots of the config's sequence, whose file has "
                           "none") from None


def _approaches(config, leap, base: Path, settings: DesignSettings,
                run_on_s: float | None = None) -> list[Approach]:
    """The robot's approaches to the trigger (``run_on_s``: run on into the leap,
    :func:`hexleap.sim.approaches.robot_approaches`), approach i on floor friction i mod n of
    ``[design] approach_frictions`` (each floor its own compiled scene), in order."""
    starts, seeds = settings.approach_starts, [int(s) for s in settings.approach_seeds]
    floors = settings.approach_frictions or (config.params.ground.friction,)
    out: list[Approach | None] = [None] * len(starts)
    for j, mu in enumerate(floors):
        idx = range(j, len(starts), len(floors))
        if not idx:
            continue
        on = config.on_floor(mu)
        for i, a in zip(idx, robot_approaches(on, leap, base, [starts[i] for i in idx],
                                              [seeds[i] for i in idx], run_on_s=run_on_s)):
            out[i] = replace(a, floor_friction=mu)
    return out


def _design_approach(a: Approach, model, scene, config) -> DesignApproach:
    """The robot's approach ``a`` as the design sees it, toward the config's hurdle."""
    return DesignApproach(a.sagittal_state(model, scene), a.t_trigger, a.lead,
                          np.asarray(a.clock_angles), a.obstacle_x,
                          config.scene.hurdle_height, config.scene.hurdle_depth,
                          a.floor_friction, a.t_state)


def _write(files, data: dict[str, Any], gait_config: Path, config, designs, targets, model,
           scene, approaches, settings, predictions) -> None:
    out = files["config"]
    reached = ("to the first release (the first step the gait config's)"
               if settings.from_first_release else "to the trigger")
    note = (f"designed on the sagittal model by `hexleap plan leap --gait-config "
            f"{gait_config.name} --write-config {out.name}` from "
            f"{approaches_used(approaches, designs)} {reached}, not refined on the robot")
    prediction = {"note": f"the sagittal model's prediction of the leap, {note}",
                  "settings": asdict(settings), "by_lead": {},
                  "leap_predictions": sum(predictions.values())}
    one = "AB" in files
    for group, d in designs.items():
        seq = sequence_from_knots(d.knots, config.gait).as_saved()
        seq.note = ("leaps led by either tripod (B: mirrored), " if one else
                    f"leaps led by tripod {group}, ") + note
        seq.save(files["AB" if one else group])
        for lead in group:
            mine = [a for a in approaches if a.lead == lead]
            preds = d.of_lead(lead)
            # the steps drawn beside a trial: the approach whose predicted clearance is the
            # median
            a = mine[int(np.argsort([p.clearance for p in preds])[len(mine) // 2])]
            _, run = predict_leap(model, _design_approach(a, model, scene, config), seq,
                                  config.gait, settings, d.shift)
            prediction["by_lead"][lead] = prediction_steps(run, a.t_trigger,
                                                           d.knots.t_touchdown2)
            prediction[lead] = {"knots": asdict(d.knots), "d_j": targets[lead],
                                "loss": d.loss, "start_loss": d.start_loss,
                                "evaluations": d.evaluations,
                                "approaches": [{"start_distance": a.start_distance,
                                                "seed": a.seed,
                                                "floor_friction": a.floor_friction}
                                               | p.to_dict()
                                               for a, p in zip(mine, preds)]}
    prediction.update(prediction["by_lead"]["A"])  # first / second: the A-led leap's
    write_text(files["prediction"], json.dumps(prediction), "--write-config")
    body = _rebased({k: v for k, v in data.items() if k != "base"}, gait_config.parent,
                    out.parent)
    leap = body["leap"]
    for key in ("sweep_starts", "sweep_seeds", "knots", "sequence_b", "d_j_b"):
        leap.pop(key, None)
    rel = f"{SEQUENCES_DIR}/{out.stem}"
    leap.update(model_design=f"{rel}_prediction.json", d_j=round(targets["A"], 4))
    if one:
        leap.update(sequence=f"{rel}.json")
    else:
        leap.update(sequence=f"{rel}_a.json", sequence_b=f"{rel}_b.json",
                    d_j_b=round(targets["B"], 4))
    header = ("A leap experiment " + note + ".\n"
              f"Gait, sensing and regulation are {gait_config.name}'s; the sequence(s) and the "
              "regulation's target(s) are the design's.\n"
              f"`hexleap sim run {out.as_posix()} --json`")
    write_text(out, toml_text(body, header), "--write-config")


def approaches_used(approaches, groups) -> str:
    """Which of the robot's approaches the design searched on, in words: all of them, or
    (``[design] a_for_both``) those led by a tripod that has a sequence group."""
    used = sum(any(a.lead in group for group in groups) for a in approaches)
    if used == len(approaches):
        return f"{used} robot approaches"
    leads = "".join(sorted(set("".join(groups))))
    return f"the {used} {leads}-led of {len(approaches)} robot approaches"


def _rebased(data: dict[str, Any], src: Path, dst: Path) -> dict[str, Any]:
    """``data`` (a merged config, its paths relative to ``src``) with every path key
    (:data:`hexleap.files.PATH_KEYS`) relative to ``dst``."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for keys in PATH_KEYS:
        table = out
        for k in keys[:-1]:
            table = table.get(k) if isinstance(table.get(k), dict) else {}
        value = table.get(keys[-1])
        if isinstance(value, str):
            table[keys[-1]] = Path(os.path.relpath((src / value).resolve(),
                                                   dst.resolve())).as_posix()
    return out
