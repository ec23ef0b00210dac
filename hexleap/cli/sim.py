"""``hexleap sim ...`` sub-commands: build the MJCF, run, benchmark, calibrate, stride map.

Every output path is checked before any simulation starts, and every number is checked with
:func:`hexleap.config_tables.check_number` (a one-line error naming the flag and value)."""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
import os
from pathlib import Path
import sys

from hexleap import progress
from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.files import check_output_file, write_text

DEFAULT_MODELS_DIR = Path("models")
"""``build-models`` writes here, relative to the current directory, unless given ``--out``."""
MAX_BENCH_SECONDS = 60.0
"""Longest simulated time per benchmark loop [s]."""
BENCH_SECONDS = 2.0
"""Simulated seconds per loop of the plain (running) bench."""
DEFAULT_SWEEP_WORKERS = min(2, os.cpu_count() or 1)
"""Local Dask workers of a sweep run as a batch (--scheduler or --out without --workers)."""
MAX_STRIDE_MAP_SECONDS = 60.0
"""Longest run per slow-swing angle of ``stride-map`` [s] (19 angles)."""


def _build_models(args: argparse.Namespace) -> int:
    from hexleap.params import load_params
    from hexleap.robot.build_models import write_models

    out = Path(args.out) if args.out else DEFAULT_MODELS_DIR
    for path in write_models(load_params(args.params), out):
        print(f"wrote {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from hexleap.sim.config import MAX_DURATION_S
    from hexleap.sim.leap_config import read_experiment
    from hexleap.sim.simulation import run_trial

    if args.duration is not None:
        check_number("--duration", args.duration, lo=0.0, lo_open=True, hi=MAX_DURATION_S,
                     unit="s")
    if args.record:
        from hexleap.lab.recording import check_recording_path
        check_recording_path(args.record)  # before the run: a bad path costs no simulation
    config, leap, base = read_experiment(args.config)  # the one read of the config
    sweep_flags = [f for f, v in (("--workers", args.workers), ("--scheduler", args.scheduler),
                                  ("--out", args.out)) if v is not None]
    if sweep_flags and not (leap is not None and leap.sweep_starts):
        raise HexleapError(f"{args.config}: {', '.join(sweep_flags)} run a sweep's trials as a "
                           "batch, and this config is one trial (no [leap] sweep_starts)")
    if leap is not None:
        return _run_leap(args, config, leap, base)
    with progress.simulated(args.duration or config.run.duration, "sim run"):
        if args.record:
            from hexleap.lab.recording import record_trial
            # one run, instrumented (markers, force plate, IMU): its result is run_trial's
            result = record_trial(config, args.record, duration=args.duration).result
        else:
            result = run_trial(config, args.duration)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        def num(x, fmt, unit=""):
            return "not measured" if x is None else f"{x:{fmt}}{unit}"
        print(f"leg variant:        {result.leg_variant} (timestep {result.timestep} s)")
        print(f"duration:           {result.duration:.3f} s")
        print(f"forward speed:      {num(result.forward_speed, '.3f', ' m/s')}")
        print(f"stride length:      {num(result.stride_length, '.4f', ' m')} "
              f"(half period {result.stride_period:.3f} s)")
        print(f"min upright:        {result.min_upright:.4f}")
        print(f"pitch range:        {num(result.pitch_range_deg, '.2f', ' deg')}")
        print(f"flight fraction:    {num(result.flight_fraction, '.3f')} "
              f"(strides with flight {num(result.strides_with_flight, '.2f')})")
        print(f"max penetration:    {1000 * result.max_penetration:.2f} mm")
        print(f"warnings:           {', '.join(result.warnings) or 'none'}")
        if result.note:
            print(f"note:               {result.note}")
        if result.failed:
            print(f"FAILED: {result.error}")
    if args.record and not args.json:
        print(f"recording:          {args.record} (open it with: rerun {args.record})")
    return 1 if result.failed else 0


def _run_leap(args: argparse.Namespace, config, leap, base: Path) -> int:
    """An experiment with a [leap] table: the autonomous leap trial (or a sweep of them)."""
    from hexleap.sim.leap_trial import run_leap_trial

    if leap.sweep_starts and args.record:
        raise HexleapError(f"{args.config}: --record records one trial, and [leap] "
                           "sweep_starts makes this config a sweep")
    duration = args.duration or config.run.duration
    if leap.sweep_starts:
        if args.workers is None and args.scheduler is None and args.out is None:
            from hexleap.sim.leap_sweep import run_sweep
            with progress.simulated(len(leap.sweep_starts) * duration, "sim run (sweep)"):
                out = run_sweep(config, leap, base, args.duration)
        else:
            out = _sweep_batch(args)
        if args.json:
            print(json.dumps(out))
        else:
            for r in out["trials"]:
                print(_sweep_line(r))
            print(_sweep_summary(out["summary"]))
        return 0 if out["summary"]["cleared"] == out["summary"]["trials"] else 1
    with progress.simulated(duration, "sim run (leap)"):
        if args.record:
            r = _record_leap(config, leap, base, args.duration, args.record)
        else:
            r = run_leap_trial(config, leap, base, args.duration)
    if args.json:
        print(json.dumps(r.to_dict()))
    else:
        d = r.to_dict()
        for key in ("scene", "cleared", "obstacle_clearance", "start_distance", "d_j", "d_m",
                    "lead_tripod",
                    "first_step_distance", "second_step_distance", "first_flight_s",
                    "second_flight_s", "landing_pitch_deg", "passed_in_flight",
                    "landed_upright", "touched_obstacle", "resumed_running", "resumed_speed",
                    "heading_change_deg", "duration", "wall_time_s"):
            print(f"{key + ':':24s}{d[key]}")
        for tr in r.transitions:
            extra = {k: v for k, v in tr.items() if k not in ("state", "t")}
            print(f"  t = {tr['t']:7.3f} s  {tr['state']:12s} {extra if extra else ''}")
        for step in ("first", "second"):
            for who, label, since in (
                    ("robot", "robot", "into the trial"),
                    ("model", "model from the trigger", "into the trial"),
                    ("design", "design", "after its touch-down")):
                if d[who + "_takeoff"] or who != "design":
                    print(f"take-off {step}, {label}: "
                          f"{_takeoff_text(d[who + '_takeoff'].get(step), since)}")
        pred = d["model_prediction"]
        if pred:
            print(f"model expects:          clearance {_num(pred['clearance'], '+.4f')} m, "
                  f"rise {_num(pred['rise'], '.3f')} m, landing pitch "
                  f"{_num(pred['landing_pitch_deg'], '+.1f')} deg"
                  + (f" ({pred['failed']})" if pred["failed"] else ""))
        if r.failed or r.error:
            print(f"FAILED: {r.error}" if r.failed else f"note: {r.error}")
        if args.record:
            print(f"recording:              {args.record} (open it with: rerun {args.record})")
    return 1 if (r.failed or not r.cleared) else 0


def _sweep_batch(args: argparse.Namespace) -> dict:
    """A sweep's trials as a batch on Dask (:func:`hexleap.lab.sweep.run_sweep_batch`)."""
    from hexleap.lab.batch import MAX_WORKERS
    from hexleap.lab.sweep import run_sweep_batch

    workers = DEFAULT_SWEEP_WORKERS if args.workers is None else args.workers
    check_number("--workers", workers, lo=1, hi=MAX_WORKERS, integer=True)
    out = run_sweep_batch(args.config, args.duration, args.out, workers=workers,
                          scheduler=args.scheduler, progress=not args.json)
    if args.out is not None and not args.json:
        n = out["summary"]["trials"]
        print(f"sweep trials in {args.out} ({out['ran']} run now, {n - out['ran']} already "
              "there)")
    return out


def _record_leap(config, leap, base, duration, path):
    """One leap trial, recorded: the lab's instruments on the leap's observer hook (the
    physics is the unrecorded trial's), the state machine's phase and the model's predicted
    trajectory in the rerun file. Returns the leap's record."""
    from hexleap.lab.instrumented import Instruments
    from hexleap.lab.leap_kind import run_leap_lab
    from hexleap.lab.recording import write_recording
    from hexleap.robot.scenes import compile_obstacle_scene, obstacle_position

    model = compile_obstacle_scene(leap.scene, config.params, config.model,
                                   obstacle_position(config.params, leap.start_distance),
                                   config.scene)
    outcome = run_leap_lab(config, leap, base, Instruments(full_state=True), duration,
                           model=model)
    write_recording(path, model, outcome)
    return outcome.result


def _num(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _sweep_line(r: dict) -> str:
    """One sweep trial for people: the outcome first, then why it was not a clear leap."""
    if r.get("failed"):
        return (f"start {r['start_distance']:.3f} m, seed {r['seed']}: FAILED "
                f"({r.get('error', '')})")
    why = []
    if r["touched_obstacle"]:
        why.append(f"touched {', '.join(r['touched_obstacle'])}")
    if not r["passed_in_flight"]:
        why.append("not over it in the second flight")
    if not r["landed_upright"]:
        why.append("did not land upright")
    head = "cleared" if r["cleared"] else "NOT cleared (" + "; ".join(why or ["see --json"]) + ")"
    clearance = r.get("obstacle_clearance")
    lead = f"led by {r['lead_tripod']}, " if r.get("lead_tripod") else ""
    reg = r.get("regulation") or {}
    if reg:
        lead += (f"{reg['strides']} strides {reg['change']} to "
                 f"{reg['final_angle_deg']:.1f} deg, ")
    return (f"start {r['start_distance']:.3f} m, seed {r['seed']}: {head}; {lead}clearance "
            f"{_num(None if clearance is None else 1e3 * clearance, '+.1f')} mm, d_j "
            f"{_num(r['d_j'], '.3f')} m, second flight {_num(r['second_flight_s'], '.3f')} s, "
            f"landing {_num(r['landing_pitch_deg'], '+.1f')} deg, "
            f"{'ran on' if r['resumed_running'] else 'did not run on'}, heading "
            f"{_num(r['heading_change_deg'], '+.0f')} deg")


def _sweep_summary(s: dict) -> str:
    lo, hi = s["landing_pitch_deg_range"] or (None, None)
    by = "; ".join([f"{c} of {n} led by {lead}" for lead, (c, n) in
                    (s.get("cleared_by_lead") or {}).items() if n]
                   + [f"{c} of {n} regulated {change}" for change, (c, n) in
                      (s.get("cleared_by_regulation") or {}).items() if n])
    failed = f"{s['failed']} failed (see above), " if s.get("failed") else ""
    return (f"cleared {s['cleared']} of {s['trials']} ({100 * s['cleared'] / s['trials']:.0f} %"
            f"{': ' + by if by else ''}), {failed}ran on {s['resumed_running']}; d_j {_num(s['d_j_mean'], '.3f')} +- "
            f"{_num(s['d_j_std'], '.4f')} m over starts spanning {s['start_span']:g} m (about each "
            f"leap's own target: +- {_num(s.get('d_j_error_std'), '.4f')} m); landing "
            f"{_num(lo, '+.1f')} .. {_num(hi, '+.1f')} deg (--json: every key)")


def _takeoff_text(to: dict | None, since: str) -> str:
    """A take-off state with its units; ``since``: what its time counts from."""
    if not to:
        return "-"
    return (f"t {to['t']:.3f} s {since}, z {to['z']:.3f} m, vx {to['vx']:+.2f} m/s, vz "
            f"{to['vz']:+.2f} m/s, pitch {to['pitch_deg']:+.1f} deg, pitch rate "
            f"{to['pitch_rate_deg_s']:+.0f} deg/s")


def _bench(args: argparse.Namespace) -> int:
    from hexleap.sim.bench import bench
    from hexleap.sim.config import load_config

    if args.seconds is not None:
        check_number("--seconds", args.seconds, lo=0.0, lo_open=True, hi=MAX_BENCH_SECONDS,
                     unit="s")
    rounds = int(check_number("--rounds", args.rounds, lo=1, hi=20, integer=True))
    config = load_config(None)
    if args.config:
        from hexleap.sim.bench import bench_leap
        from hexleap.sim.leap_config import read_experiment
        config, leap, base = read_experiment(args.config)
        if leap is not None:
            if args.seconds is not None:
                raise HexleapError(f"--seconds {args.seconds:g}: a leap config is benchmarked "
                                   "over its whole trial ([run] duration), not a given span")
            result, wall = bench_leap(config, leap, base, rounds)
            print(result.report())
            print(f"whole leap trial ({config.run.duration} s simulated): {wall:.2f} s wall")
            return 0
    seconds = BENCH_SECONDS if args.seconds is None else args.seconds
    print(bench(config, seconds, rounds).report())
    return 0


def _plot_and_write_paths(args: argparse.Namespace, default_write: Path) -> Path | None:
    """``--plot`` and ``--write`` (bare ``--write``: ``default_write``) checked before the
    work, so a bad path costs none of it; the ``--write`` path, or None."""
    write_to = None if args.write is None else Path(args.write or default_write)
    for flag, path in (("--plot", args.plot), ("--write", write_to)):
        if path:
            check_output_file(path, flag)
    return write_to


def _calibrate_leg(args: argparse.Namespace) -> int:
    from hexleap.params import load_params
    from hexleap.report.figures import plot_leg_calibration
    from hexleap.report.tables import leg_calibration_table
    from hexleap.robot.config import MAX_FLEX_SEGMENTS, MIN_FLEX_SEGMENTS, ModelConfig
    from hexleap.robot.flexure import FLEXURE_DATA_FILE, write_flexure_fit
    from hexleap.sim.leg_fit import fit_flexible, flexure_fit
    from hexleap.sim.plate_test import run_plate_test

    segments = check_number("--segments", args.segments, lo=MIN_FLEX_SEGMENTS,
                            hi=MAX_FLEX_SEGMENTS, integer=True)
    write_to = _plot_and_write_paths(args, FLEXURE_DATA_FILE)
    p = load_params(args.params)
    config = ModelConfig(flex_segments=segments)
    with progress.bar(None, " plate tests", "fitting the flexible leg") as bar:
        def tested(line: str) -> None:
            bar.write(line, file=sys.stdout)
            sys.stdout.flush()
            bar.update(1)
        ratios, flex = fit_flexible(p, config, on_test=tested)
        rslip = run_plate_test(p, "rslip")
    tests = {"rslip": rslip, "flexible": flex}
    print(leg_calibration_table(tests))
    print(f"flexible k_i / K_t = {[round(float(r), 3) for r in ratios]}")
    for name, t in tests.items():
        print(f"{name}: rms {100 * t.rms_error_on_rim:.1f} %, max "
              f"{100 * t.max_error_on_rim:.1f} % (model contact on the rim)")
    if args.plot:
        plot_leg_calibration(tests, args.plot)
        print(f"wrote {args.plot}")
    if write_to is not None:
        write_flexure_fit(write_to, flexure_fit(p, config, ratios, flex))
        print(f"wrote {write_to}")
    return 0


def _stride_map(args: argparse.Namespace) -> int:
    from hexleap.planning.stride_map_file import ROBOT_STRIDE_MAP_FILE
    from hexleap.planning.stride_regulator import PAPER_STRIDE_MAP as paper
    from hexleap.report.figures import plot_stride_map
    from hexleap.sim import stride_map as sm
    from hexleap.sim.config import load_config

    write_to = _plot_and_write_paths(args, ROBOT_STRIDE_MAP_FILE)
    config = load_config(args.config)
    check_number("--duration", args.duration, lo=0.0, lo_open=True, hi=MAX_STRIDE_MAP_SECONDS,
                 unit="s")
    with progress.bar(len(sm.DEFAULT_ANGLES_DEG), "angle", "stride map") as bar:
        meas = sm.measure_stride_map(config, duration=args.duration,
                                     on_angle=lambda: bar.update(1))
    print("| slow-swing angle [deg] | stride [m] | speed [m/s] | paper eq. (20) [m] | fitted |")
    print("|---|---|---|---|---|")
    for a, s, v, u in zip(meas.angles_deg, meas.strides, meas.speeds, meas.used):
        print(f"| {a:.0f} | {s:.4f} | {v:.3f} | {paper.slope_m_per_deg * a + paper.offset_m:.4f} | "
              f"{'yes' if u else 'no'} |")
    print(f"fit: d_s [cm] = {100 * meas.slope_m_per_deg:.4f} phi_s + {100 * meas.offset_m:.3f}"
          f"  (R^2 {meas.r_squared:.4f}); paper: {100 * paper.slope_m_per_deg:.3f} phi_s + "
          f"{100 * paper.offset_m:.3f}")
    if args.plot:
        plot_stride_map(meas, args.plot, sm.VALID_RANGE)
        print(f"wrote {args.plot}")
    if write_to is not None:
        sm.write_data(write_to, meas, config)
        print(f"wrote {write_to}")
    return 0


def _robot_leap(args: argparse.Namespace) -> int:
    """A hurdle trial's trigger state and outcome, for ``hexleap model two-step``."""
    from hexleap.planning.robot_leap import ROBOT_LEAP_FILE
    from hexleap.sim.leap_config import load_leap_config
    from hexleap.sim.leap_prediction import robot_leap_record
    from hexleap.sim.leap_trial import LeapTrial

    config, leap, base = load_leap_config(args.config)
    path = None if args.write is None else Path(args.write or ROBOT_LEAP_FILE)
    if path is not None:
        check_output_file(path, "--write")  # before the run
    trial = LeapTrial(config, leap, base)
    with progress.simulated(config.run.duration, "robot leap"):
        trial.advance(int(round(config.run.duration / trial.sim.control_dt)))
    record = robot_leap_record(trial, f"`hexleap sim robot-leap {args.config} --write`")
    text = json.dumps(record) + "\n"
    if path is None:
        print(text, end="")
    else:
        write_text(path, text, "--write")
        r = record["robot"]
        print(f"wrote {path}: lead {record['trigger']['lead']}, cleared {r['cleared']}, "
              f"second take-off vx {r['takeoff']['second']['vx']:.3f} m/s")
    return 0


def _running_state(args: argparse.Namespace) -> int:
    """The leap robot's running touch-down state and stride map (current limit applied)."""
    from hexleap.sim.config import MAX_DURATION_S
    from hexleap.planning.leap_design import ROBOT_RUNNING_STATE_FILE
    from hexleap.sim.leap_config import read_experiment
    from hexleap.sim.running_state import (LEAP_STRIDE_MAP_S, MEASURE_AFTER_S,
                                           STRIDE_MAP_ANGLES_DEG, check_running_duration,
                                           measure_leap_stride_map, measure_running_state,
                                           write_running_state)

    check_number("--duration", args.duration, lo=0.0, lo_open=True, hi=MAX_DURATION_S, unit="s")
    config, _, _ = read_experiment(args.config)
    check_running_duration(config, args.duration)  # before the runs
    path = None if args.write is None else Path(args.write or ROBOT_RUNNING_STATE_FILE)
    if path is not None:
        check_output_file(path, "--write")  # before the runs
    with progress.simulated(args.duration, "running state"):
        state = measure_running_state(config, args.duration)
    print(state.to_toml(args.config))
    if path is not None:
        write_running_state(state, path, f"{args.config} (its params and [gait]), flat floor, "
                            f"{args.duration} s, measured after {MEASURE_AFTER_S:g} s: "
                            f"`hexleap sim running-state {args.config} --write`")
        print(f"wrote {path}")
    if args.stride_map:
        with progress.simulated(len(STRIDE_MAP_ANGLES_DEG) * LEAP_STRIDE_MAP_S, "stride map"):
            sm = measure_leap_stride_map(config)
        for a, s in zip(sm.angles_deg, sm.strides):
            print(f"slow swing {a:5.1f} deg: stride {s:.4f} m")
        print(f"fit: d_s = {sm.slope_m_per_deg:.6g} phi_s + {sm.offset_m:.6g} m "
              f"(R^2 {sm.r_squared:.4f})")
    return 0


def _refine(args: argparse.Namespace) -> int:
    """Refine a leap sequence on the robot (:mod:`hexleap.sim.leap_refine`)."""
    from hexleap.lab.batch import MAX_WORKERS
    from hexleap.sim.leap_refine import (check_refine_out, config_line, journal_path,
                                         load_refine_config, refine, save_refined)

    check_number("--workers", args.workers, lo=1, hi=MAX_WORKERS, integer=True)
    settings, config, leap, base = load_refine_config(args.config)
    check_refine_out(args.out)  # before the rollouts (minutes): a bad --out costs none of them
    if args.generations is not None:
        check_number("--generations", args.generations, lo=1, hi=1000, integer=True)
        settings = replace(settings, generations=args.generations)

    with progress.bar(settings.generations, "generation", "refine") as bar:
        def generation(res) -> None:
            if res is not None:
                bar.write(f"  generation: best loss {res.fun:.4f}", file=sys.stdout)
                sys.stdout.flush()
                bar.update(1)

        out = refine(settings, config, leap, base, workers=args.workers, progress=generation,
                     scheduler=args.scheduler, journal=journal_path(args.out))
    path = save_refined(out, Path(args.out), settings, Path(args.config))
    print(f"loss {out['start_loss']:.4f} -> {out['loss']:.4f} after {out['evaluations']} "
          f"candidates x {len(settings.seeds)} approaches ({out['wall_time_s']:.0f} s; "
          f"{out['rolled_out']} rolled out now, {out['from_journal']} losses read from the "
          f"journal {out['journal']})")
    for sc in out["scores"]:
        print(f"  clearance {sc['clearance'] * 1e3:6.1f} mm, cleared {sc['cleared']}, landing "
              f"pitch {sc['landing_pitch_deg']}, heading change {sc['heading_change_deg']}")
    print(f"moved from the start: {out['moved']}")
    print(f"wrote {path} (use {config_line(out)})")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``sim`` area's sub-commands to ``parser`` (called by :mod:`hexleap.cli`)."""
    sub = parser.add_subparsers(dest="sim_cmd", required=True)

    p = sub.add_parser("build-models", help="regenerate the MJCF robot, scene and meshes",
                       description="Write rhex.xml, scene.xml and assets/*.obj from the "
                       "parameter set.")
    p.add_argument("--params", metavar="FILE", help="robot parameter TOML (default: package)")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: models/ in the current directory)")
    p.set_defaults(func=_build_models)

    p = sub.add_parser("run", help="run the robot (Buehler-clock running) and measure it",
                       description="Run an experiment config; print the measurements.")
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument("--duration", type=float, metavar="S", help="override [run] duration [s]")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--record", metavar="FILE.rrd",
                   help="also write a rerun recording of the run (open: rerun FILE.rrd)")
    p.add_argument("--workers", type=int, metavar="K", help="a sweep ([leap] sweep_starts): "
                   "run its trials as a batch on K local Dask worker processes (default with "
                   f"--scheduler or --out: {DEFAULT_SWEEP_WORKERS}; none of the three: one "
                   "trial after another in this process)")
    p.add_argument("--scheduler", metavar="ADDR", help="a sweep: run its trials on this "
                   "running Dask scheduler, tcp://HOST:PORT (its workers need hexleap and "
                   "the config's files)")
    p.add_argument("--out", metavar="DIR", help="a sweep: store its trials in DIR as a batch "
                   "does; the same command again resumes, running only the trials not stored")
    p.set_defaults(func=_run)

    p = sub.add_parser("robot-leap", help="keep a hurdle trial's trigger state and outcome "
                       "for `hexleap model two-step`",
                       description="Run a hurdle leap experiment's trial and print (with "
                       "--write: keep) the robot's state at its trigger, the sequence it ran "
                       "and what it did: the package's hexleap/data/robot_leap.json, which "
                       "`hexleap model two-step` predicts on the sagittal model.")
    p.add_argument("config", metavar="CONFIG.toml", help="a hurdle leap experiment on the "
                   "package default robot (experiments/hurdle.toml)")
    p.add_argument("--write", nargs="?", const="", metavar="JSON",
                   help="write it (default: the package's hexleap/data/robot_leap.json)")
    p.set_defaults(func=_robot_leap)

    p = sub.add_parser("running-state", help="the leap robot's running touch-down state",
                       description="Measure the robot's running state at tripod touch-down "
                       "(the model's initial condition) and, with --stride-map, its stride map.")
    p.add_argument("config", metavar="CONFIG.toml", help="a leap experiment (its params, gait)")
    p.add_argument("--duration", type=float, default=8.0, help="seconds of running (default "
                   "%(default)s; touch-downs count after 2 s, so at least 2 s and a gait period)")
    p.add_argument("--write", nargs="?", const="", metavar="TOML",
                   help="write the measured state (default: the package's "
                        "hexleap/data/robot_running_state.toml, the planner's initial "
                        "condition)")
    p.add_argument("--stride-map", action="store_true", help="also measure the stride map")
    p.set_defaults(func=_running_state)

    p = sub.add_parser("bench", help="closed-loop rate vs a bare mj_step loop",
                       description="Benchmark the 500 Hz closed loop against bare mj_step.")
    p.add_argument("config", metavar="CONFIG", nargs="?", help="experiment TOML (default: "
                   "package defaults)")
    p.add_argument("--seconds", type=float, default=None, help="simulated seconds per loop "
                   f"(default {BENCH_SECONDS:g}; not for a leap config, which runs its whole "
                   "trial, [run] duration)")
    p.add_argument("--rounds", type=int, default=3, help="repetitions (medians are reported)")
    p.set_defaults(func=_bench)

    p = sub.add_parser("refine", help="refine a leap sequence on the robot (many rollouts)",
                       description="Differential evolution over a leap sequence's knots, each "
                       "candidate leaping from several real approaches (a [refine] config). "
                       "Every candidate's loss is journalled beside --out "
                       "(SEQUENCE.refine-journal.jsonl): the same command after a kill "
                       "resumes, rolling out only the candidates not journalled.")
    p.add_argument("config", metavar="REFINE.toml")
    p.add_argument("--out", required=True, metavar="SEQUENCE.json", help="the refined "
                   "sequence (.json or .toml); its .refine.json summary and its "
                   ".refine-journal.jsonl journal go beside it")
    p.add_argument("--workers", type=int, default=1, metavar="K", help="K > 1: roll out on K "
                   "local Dask worker processes, as a batch does (default: %(default)s, in "
                   "this process)")
    p.add_argument("--scheduler", metavar="ADDR", help="roll out on this running Dask "
                   "scheduler, tcp://HOST:PORT (its workers need hexleap and the config's "
                   "files at the same paths); its handshake is checked first")
    p.add_argument("--generations", type=int, help="override [refine] generations")
    p.set_defaults(func=_refine)

    p = sub.add_parser("calibrate-leg", help="fit the flexible leg to the model's Fig. 9 test",
                       description="Plate force-deflection test (Fig. 9) in MuJoCo; fit the "
                       "flexible leg's hinge stiffness to the three-leg model.")
    p.add_argument("--params", metavar="FILE")
    p.add_argument("--segments", type=int, default=6, help="rim pieces of the flexible leg, "
                   "5-24 (default %(default)s; 24 pieces of the 0.204 m rim are as long as the "
                   "8 mm strip is thick)")
    p.add_argument("--plot", metavar="PNG", help="write the force-deflection plot")
    p.add_argument("--write", nargs="?", const="", metavar="TOML",
                   help="write the fitted ratios (default: the package's "
                        "hexleap/data/flexure_stiffness.toml)")
    p.set_defaults(func=_calibrate_leg)

    p = sub.add_parser("stride-map", help="measure stride vs slow-swing angle (eq. 20)",
                       description="Run at several slow-swing angles, fit the affine map.")
    p.add_argument("config", metavar="CONFIG", nargs="?")
    p.add_argument("--duration", type=float, default=8.0, help="seconds per run")
    p.add_argument("--plot", metavar="PNG")
    p.add_argument("--write", nargs="?", const="", metavar="TOML",
                   help="write the measured map (default: the package's "
                        "hexleap/data/robot_stride_map.toml)")
    p.set_defaults(func=_stride_map)
