"""``hexleap lab run``, the main job: a batch, its report, and a rerun recording of one trial
(from its stored full state, not run again), telling the user where each is and how to open
it; ``hexleap lab bench`` (trials per second on 1 and 2 workers); ``hexleap lab replay DIR``
(the sagittal model on a batch's stored leaps, against the paper's tolerance) and ``hexleap
lab identify DIR`` (the model's effective frictions fitted on them); ``hexleap lab map CONFIG
--x KEY=LO:HI:N --y KEY=LO:HI:N --trials-per-cell K --out DIR`` (a success map:
:mod:`hexleap.lab.success_map`, its figure :mod:`hexleap.report.map_figure`).

```
out/<config name>/              the batch's results directory (``hexleap report`` reads it)
out/<config name>/report/       report.html, report.md and the figures
out/<config name>/trial_NNNN.rrd  the recording (``rerun out/<config name>/trial_NNNN.rrd``)
```
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hexleap.cli.batch import DEFAULT_OUT, add_batch_args
from hexleap.cli.report import PAPER_NUMBERS_HELP

_REPO = Path(__file__).resolve().parents[2]
DEFAULT_LAB_CONFIG = _REPO / "experiments" / "lab_default.toml"


def run_main_job(config_path: str | Path, out: Path | None = None, trials: int | None = None,
                 workers: int = 2, progress: bool = True, filmstrip: bool = True,
                 paper_numbers: str | Path | None = None) -> dict:
    """Batch, report, recording; returns where each went."""
    from hexleap.lab.batch import run_batch
    from hexleap.lab.batch_config import load_batch_config
    from hexleap.lab.recording import record_stored_trial
    from hexleap.lab.store import ResultStore
    from hexleap.report.lab_report import write_report
    from hexleap.report.paper_numbers import load_paper_numbers

    config = load_batch_config(config_path)
    load_paper_numbers(paper_numbers)  # a bad file is said now, not after the batch
    out = Path(out) if out else DEFAULT_OUT / config.name
    summary = run_batch(config, out, trials=trials, workers=workers, progress=progress)
    print(f"batch:     {summary.trials} trials of kind '{config.kind}' in {out} "
          f"({summary.ran} run now, {summary.failed} failed) in {summary.wall_s:.0f} s; "
          f"table {summary.table}")
    html, md = write_report(out, out / "report", paper_numbers=paper_numbers,
                            filmstrip=filmstrip)
    print(f"report:    {html}  (open it in a browser: {html.resolve().as_uri()}; Markdown "
          f"twin {md.name})")
    store = ResultStore(out)
    ok = [r["trial"] for r in store.rows() if not r.get("failed")]
    rrd = None
    if ok:
        first = ok[0]
        rrd = record_stored_trial(config.spec(first), store.load(first),
                                  out / f"trial_{first:04d}.rrd")
    if rrd is not None:
        print(f"recording: {rrd}  (view it: rerun {rrd})")
    else:
        print("recording: not made -- " + ("every trial failed (see the report)" if not ok else
              f"'{config.kind}' trials have no MuJoCo scene to record"))
    return {"out": out, "report": html, "markdown": md, "recording": rrd,
            "summary": summary}


def _lab_run(args: argparse.Namespace) -> int:
    run_main_job(args.config, Path(args.out) if args.out else None, trials=args.trials,
                 workers=args.workers, progress=not args.no_progress,
                 paper_numbers=args.paper_numbers)
    return 0


def _lab_bench(args: argparse.Namespace) -> int:
    from hexleap.lab.bench import bench

    print(bench(args.config, trials=args.trials, duration=args.duration,
                repeat=args.repeat).report())
    return 0


VARIANT_HELP = ("a change to the model (repeatable): a [sagittal] key (friction_first_step=0.9, "
                "lumped_pairs=true, shell_contact=false, ...) or leg_variant=rslip|rigid (the "
                "model's legs, not the robot's): what matters")
QUANTITY_NAMES = {"vx_m_s": ("COM vx", "m/s", 3), "vz_m_s": ("COM vz", "m/s", 3),
                  "pitch_deg": ("pitch", "deg", 2), "z_m": ("COM height", "m", 4),
                  "stance_s": ("stance time", "s", 4)}
"""How the replay's quantities are printed: name, unit, decimals."""


def _identification_words(ident: dict, path) -> str:
    info = ident.get("identification", {})
    if not info:
        return f"{path} (no provenance recorded)"
    return (f"identified on batch {info.get('batch', '?')!r} (config "
            f"{str(info.get('config_hash', ''))[:12]}, {len(info.get('trials', []))} trials) by "
            f"`{info.get('command', 'hexleap lab identify')}`; {path}")


def _replay_summary(rep, tol: dict, ident: dict, path, overlap: list[int]) -> dict:
    from hexleap.lab.model_replay import from_trigger
    from hexleap.lab.replay import QUANTITIES, STEPS

    whole = from_trigger(rep.batch)
    whole["within_tolerance"] = sum(all(e[q] <= tol[q] for q in QUANTITIES)
                                    for e in whole["per_trial"])

    med, worst = rep.medians(), rep.worst()
    s = rep.settings
    m = rep.batch.manifest
    return {
        "results": str(rep.batch.results), "batch": m.get("config_name"),
        "config_hash": m.get("config_hash"), "trials": len(rep.replays),
        **{step: med[step] for step in STEPS},
        "worst": worst, "tolerance": tol,
        "within_tolerance": {step: all(med[step][q] <= tol[q] for q in tol) for step in STEPS},
        "per_trial": rep.per_trial(),
        "skipped": [{"trial": i, "reason": why} for i, why in rep.batch.skipped],
        "model": {"sagittal": {"friction_first_step": s.friction_first_step,
                               "friction_second_step": s.friction_second_step,
                               "friction_landing": s.friction_landing,
                               "lumped_pairs": s.lumped_pairs,
                               "shell_contact": s.shell_contact},
                  "identification_file": str(path),
                  "identification": {k: v for k, v in ident.get("identification", {}).items()
                                     if k in ("batch", "config_hash", "command", "master_seed")}
                  | {"trials": len(ident.get("identification", {}).get("trials", []))}},
        "identified_on_these_trials": overlap,
        "held_out": not overlap,
        "from_trigger": whole,
    }


def _print_replay(summary: dict, ident_words: str) -> None:
    from hexleap.lab.replay import QUANTITIES, STEPS

    tol, worst = summary["tolerance"], summary["worst"]
    n = summary["trials"]
    print(f"{summary['results']}: {n} trials of batch {summary['batch']!r} (config "
          f"{str(summary['config_hash'])[:12]}) replayed on the sagittal model"
          + (f", {len(summary['skipped'])} skipped" if summary["skipped"] else ""))
    sag = summary["model"]["sagittal"]
    print(f"model: [sagittal] friction_first_step = {sag['friction_first_step']}, "
          f"friction_second_step = {sag['friction_second_step']}; {ident_words}")
    overlap = summary["identified_on_these_trials"]
    if overlap:
        print(f"WARNING: {len(overlap)} of these {n} trials are ones the model was identified "
              f"on (trials {', '.join(map(str, overlap))}): this is NOT a held-out judgement")
    else:
        print("held out: none of these trials is one the model was identified on")
    print()
    print(f"|model - robot| at take-off, median (worst) over {n} trials")
    head = (f"{'':<22}" + "".join(f"{s + ' step':>20}  " for s in STEPS)
            + f"{'tolerance':>12}")
    print(head)
    for q in QUANTITIES:
        name, unit, dec = QUANTITY_NAMES[q]
        cells = ""
        for s in STEPS:
            mark = "  " if summary[s][q] <= tol[q] else " !"
            cells += f"{summary[s][q]:.{dec}f} ({worst[s][q]:.{dec}f}){mark}".rjust(22)
        print(f"{name + ' [' + unit + ']':<22}{cells}{tol[q]:>12.{dec}f}")
    ok = summary["within_tolerance"]
    print()
    print("medians within the tolerance: " + ", ".join(
        f"{s} step {'yes' if ok[s] else 'NO'}" for s in STEPS)
          + "  (tolerance: the paper's model-robot differences; stance time: ours)")
    for e in summary["per_trial"]:
        if "reason" in e:
            print(f"  trial {e['trial']}: {e['reason']}")
    for e in summary["skipped"]:
        print(f"  skipped trial {e['trial']}: {e['reason']}")
    whole = summary["from_trigger"]
    print()
    print(f"the whole leap from the trigger (as a design predicts it, no restart at the second "
          f"touch-down): second take-off within the tolerance in all five in "
          f"{whole['within_tolerance']} of {whole['trials'] + len(whole['failed'])} trials; "
          "median (worst) |model - robot|:")
    print("  " + ", ".join(
        f"{QUANTITY_NAMES[q][0] if q != 'stance_s' else 'take-off time'} "
        f"{whole['median'][q]:.{QUANTITY_NAMES[q][2]}f} ({whole['worst'][q]:.{QUANTITY_NAMES[q][2]}f})"
        f" {QUANTITY_NAMES[q][1]}" for q in QUANTITIES))
    for e in whole["failed"]:
        print(f"  trial {e['trial']}: {e['reason']}")


def _lab_replay(args: argparse.Namespace) -> int:
    import json

    from hexleap.lab.model_replay import identified_on, load_batch, model_variant, replay_batch
    from hexleap.lab.replay import tolerance
    from hexleap.model.sagittal import settings as sagittal_settings
    from hexleap.report.paper_numbers import load_paper_numbers

    settings, leg = model_variant(args.variant)
    tol = tolerance(load_paper_numbers(args.paper_numbers))
    path = sagittal_settings.IDENTIFIED_FILE
    ident = sagittal_settings.read_identified(path)
    batch = load_batch(args.results, settings, leg)
    rep = replay_batch(batch)
    overlap = identified_on(batch, ident.get("identification", {}))
    summary = _replay_summary(rep, tol, ident, path, overlap)
    summary["model"]["variant"] = list(args.variant)
    summary["model"]["leg_variant"] = leg or "the robot's"
    if args.json:
        print(json.dumps(summary, indent=1, default=float))
    else:
        words = _identification_words(ident, path)
        if args.variant:
            words = f"a variant ({', '.join(args.variant)}) of the package's model, {words}"
        _print_replay(summary, words)
    return 0


def _lab_identify(args: argparse.Namespace) -> int:
    import shlex

    from hexleap.errors import HexleapError
    from hexleap.files import check_output_file
    from hexleap.cluster import git_revision
    from hexleap.lab.identify import identify, residuals, write_identification
    from hexleap.lab.model_replay import load_batch, model_variant
    from hexleap.lab.replay import QUANTITIES, STEPS, tolerance
    from hexleap.model.sagittal.settings import FRICTION_BOUNDS, IDENTIFIED_FILE
    from hexleap.report.paper_numbers import load_paper_numbers

    settings, leg = model_variant(args.variant)
    write_to = None if args.write is None else Path(args.write or IDENTIFIED_FILE)
    if write_to is not None:
        if args.variant:
            raise HexleapError("--write with --variant: the package's identification is of "
                               "the package's model; identify a variant without --write")
        check_output_file(write_to, "--write")  # before the work
    tol = tolerance(load_paper_numbers(args.paper_numbers))
    batch = load_batch(args.results, settings, leg)
    print(f"{args.results}: identifying on {len(batch.trials)} trials of batch "
          f"{batch.manifest.get('config_name')!r}"
          + (f" ({len(batch.skipped)} skipped)" if batch.skipped else ""))
    ident = identify(batch, tol)
    lo, hi = FRICTION_BOUNDS
    for key, value in ident.values.items():
        print(f"  [sagittal] {key} = {value}   (bounds {lo}-{hi})")
    res = residuals(ident)
    for step, pairs in ident.grid.items():
        print(f"  objective of the {step} step over the friction (" + ", ".join(
            f"{mu:g}: {c:.3g}" for mu, c in pairs[::4]) + f"); at the fit {ident.cost[step]:.3g}")
    print(f"residual |model - robot| at take-off on these trials, median (worst) "
          f"({ident.evaluations} evaluations of the objective, each replaying every trial's "
          "stance):")
    for q in QUANTITIES:
        name, unit, dec = QUANTITY_NAMES[q]
        cells = "".join(f"  {s}: {res['median'][s][q]:.{dec}f} ({res['worst'][s][q]:.{dec}f})"
                        for s in STEPS)
        print(f"  {name} [{unit}]:{cells}   tolerance {tol[q]:.{dec}f}")
    if write_to is not None:
        words = ["hexleap", "lab", "identify", str(args.results), "--write"]
        if args.write:
            words.append(str(args.write))
        write_identification(write_to, ident, shlex.join(words), git_revision())
        print(f"wrote {write_to}")
    return 0


def _map_table(smap, cells) -> str:
    """The map for a terminal: k/n per cell, y down the side (its highest value on top)."""
    width = max(9, *(len(f"{v:.4g}") + 2 for v in smap.x.values))
    lines = [f"{smap.y.key} \\ {smap.x.key}",
             " " * 10 + "".join(f"{v:.4g}".rjust(width) for v in smap.x.values)]
    for iy in reversed(range(smap.y.n)):
        row = [c for c in cells if c.iy == iy]
        lines.append(f"{smap.y.values[iy]:.4g}".rjust(10) + "".join(
            (f"{c.cleared}/{c.trials}" + ("*" if c.failed else "")).rjust(width) for c in row))
    return "\n".join(lines)


def _lab_map(args: argparse.Namespace) -> int:
    from hexleap.config_tables import check_number
    from hexleap.lab.batch import MAX_WORKERS
    from hexleap.lab.success_map import (MAX_PER_CELL, PNG_NAME, check_out, map_config,
                                          parse_axis, run_map)
    from hexleap.report.map_figure import plot_success_map

    x, y = parse_axis("--x", args.x), parse_axis("--y", args.y)
    per_cell = int(check_number("--trials-per-cell", args.trials_per_cell, lo=1,
                                hi=MAX_PER_CELL, integer=True))
    check_number("--workers", args.workers, lo=1, hi=MAX_WORKERS, integer=True)
    smap = map_config(args.config, x, y, per_cell)
    out = Path(args.out)
    check_out(smap, out)
    print(f"map: {smap.x.n} x {smap.y.n} cells x {per_cell} trials = {smap.trials} "
          f"'{smap.config.kind}' trials of {args.config} (a {smap.source}) into {out}")
    result = run_map(smap, out, workers=args.workers, scheduler=args.scheduler,
                     progress=not args.no_progress)
    png = out / PNG_NAME
    plot_success_map(smap, result.cells, png, title=f"{Path(args.config).name}: "
                     f"{smap.y.key} against {smap.x.key}")
    s = result.batch
    print(_map_table(smap, result.cells))
    failed = [f for c in result.cells for f in c.failures]
    print(f"{s.trials} trials ({s.ran} run now, {s.trials - s.ran} already there) in "
          f"{s.wall_s:.0f} s; cleared {sum(c.cleared for c in result.cells)} of {s.trials}"
          + (f"; {len(failed)} failed (* in the table; counted not cleared)" if failed else ""))
    for line in failed[:5]:
        print(f"  failed {line}")
    if len(failed) > 5:
        print(f"  ... and {len(failed) - 5} more: the failures column of {result.csv.name}")
    print(f"cells:   {result.csv}")
    print(f"figure:  {png}")
    print(f"trials:  {s.table} (the batch's results; the same command resumes it)")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="lab_cmd", required=True)
    p = sub.add_parser("run", help="the default lab experiment end to end",
                       description="Batch, report and one recording of a lab experiment "
                       "(default: experiments/lab_default.toml).")
    p.add_argument("config", metavar="CONFIG.toml", nargs="?",
                   default=str(DEFAULT_LAB_CONFIG))
    p.add_argument("--out", metavar="DIR", help="default: out/<config name>")
    add_batch_args(p)
    p.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
    p.set_defaults(func=_lab_run)
    p = sub.add_parser("bench", help="trials per second with 1 and 2 Dask workers",
                       description="Run the same trials on 1 and on 2 local workers; print "
                       "trials per second, their ratio, the CPU.")
    p.add_argument("config", metavar="CONFIG.toml", nargs="?",
                   default=str(DEFAULT_LAB_CONFIG))
    p.add_argument("--trials", type=int, default=6, metavar="N")
    p.add_argument("--duration", type=float, metavar="S", help="override [trial] duration")
    p.add_argument("--repeat", type=int, default=2, metavar="R",
                   help="runs of each setting; the best rate counts (default: 2)")
    p.set_defaults(func=_lab_bench)
    p = sub.add_parser("replay", help="the sagittal model on a batch's stored leaps",
                       description="Replay every stored hurdle trial of a batch results "
                       "directory on the sagittal model (its current parameters), from the "
                       "robot's own state at each step, and compare the take-offs with the "
                       "robot's: the median and worst |model - robot| per step beside the "
                       "paper's tolerance. Says when the trials are ones the model was "
                       "identified on.")
    p.add_argument("results", metavar="DIR")
    p.add_argument("--json", action="store_true",
                   help="print the summary as JSON (trials, first, second, per_trial, ...)")
    p.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
    p.add_argument("--variant", action="append", default=[], metavar="KEY=VALUE",
                   help=VARIANT_HELP)
    p.set_defaults(func=_lab_replay)
    p = sub.add_parser("identify", help="fit the sagittal model's effective frictions",
                       description="Fit each stance's effective friction ([sagittal] "
                       "friction_first_step, friction_second_step, within their bounds) by the "
                       "replay error on a batch's stored hurdle trials; print the values and "
                       "the residual errors.")
    p.add_argument("results", metavar="DIR")
    p.add_argument("--write", nargs="?", const="", metavar="TOML",
                   help="write the values and their provenance (default: the package's "
                   "hexleap/data/sagittal_identified.toml, the model's defaults)")
    p.add_argument("--paper-numbers", metavar="FILE", help=PAPER_NUMBERS_HELP)
    p.add_argument("--variant", action="append", default=[], metavar="KEY=VALUE",
                   help=VARIANT_HELP)
    p.set_defaults(func=_lab_identify)
    p = sub.add_parser("map", help="a success map: cleared k of n over two settings",
                       description="Run N x M cells of K trials each over two settings "
                       "(KEY as in a batch config's [vary]) as one batch on Dask (resumable), "
                       "and write success_map.csv (per cell: both values, trials, cleared, "
                       "the 95 % Clopper-Pearson interval) and success_map.png into DIR. "
                       "CONFIG: a leap experiment (its bare leap trials) or a batch config "
                       "whose trials say cleared.")
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument("--x", required=True, metavar="KEY=LO:HI:N",
                   help="the x axis: N values of KEY from LO to HI (e.g. "
                   "trial.start_distance=2.9:3.1:5)")
    p.add_argument("--y", required=True, metavar="KEY=LO:HI:N",
                   help="the y axis (e.g. params.ground.friction=0.7:1.3:4)")
    p.add_argument("--trials-per-cell", required=True, type=int, metavar="K",
                   help="trials in each cell, each with its own seed")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the map's results directory (a batch's, and the CSV and PNG)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="K",
                   help="local Dask worker processes (default: %(default)s)")
    p.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler, "
                   "tcp://HOST:PORT, instead of a local cluster")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_lab_map)
