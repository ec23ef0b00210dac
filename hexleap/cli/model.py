"""``hexleap model ...``: leaps, studies and the speed benchmark of the three-leg model."""

from __future__ import annotations

import argparse
import json
import math

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.model.modes import DEFAULT_MODE, MODES


def _finite(text: str) -> float:
    """An argparse type: a finite number (argparse names the flag before the message)."""
    try:
        return float(check_number("value", text))
    except HexleapError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


TWO_STEP_MODELS = ("sagittal", "three-leg")
"""``model two-step --model``: the robot's leap on the sagittal model, the paper's on the
three-leg model."""
THREE_LEG_OPTIONS = ("params", "mode", "second_z0", "second_pitch_deg", "second_leg_rate")
"""``model two-step`` options of the three-leg model only."""

MAX_BENCH_LEAPS = 100_000
"""Most leaps ``hexleap model bench --n`` times (more only waits longer)."""


def _print_usage(parser):
    def run(args) -> int:
        parser.print_help()
        return 2
    return run


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="model_cmd", metavar="COMMAND")
    parser.set_defaults(func=_print_usage(parser))

    leap = sub.add_parser("leap", help="simulate one leap from touch-down to landing")
    leap.add_argument("--params", help="robot parameter TOML (default: the package's)")
    leap.add_argument("--step", type=int, choices=(1, 2), required=True,
                      help="1: first step (one motor per model leg); 2: second step (two)")
    leap.add_argument("--z0", type=_finite, required=True, help="COM height at touch-down [m]")
    leap.add_argument("--pitch-deg", type=_finite, required=True,
                      help="body pitch at touch-down [deg], negative = head up")
    leap.add_argument("--vx", type=_finite, help="forward COM speed at touch-down [m/s] "
                      "(default: [running] forward_speed of the parameter set)")
    leap.add_argument("--vz", type=_finite, help="vertical COM speed at touch-down [m/s] "
                      "(default: [running] vertical_speed)")
    leap.add_argument("--pitch-rate-deg", type=_finite, default=0.0,
                      help="pitch rate at touch-down [deg/s]")
    leap.add_argument("--voltage", type=_finite, help="motor voltage [V] (default: supply)")
    leap.add_argument("--leg-rate", type=_finite, default=None,
                      help="legs' speed relative to the body at touch-down [rad/s] (physical "
                      "mode: they meet the ground with a plastic impact; default: turning "
                      "as rolling needs, no impact)")
    _mode_arg(leap)
    leap.add_argument("--json", action="store_true", help="print one JSON object")
    leap.set_defaults(func=_leap)

    two = sub.add_parser("two-step", help="the two-step leap on a model: the robot's shipped "
                         "leap predicted by the sagittal model, or the paper's on the "
                         "three-leg model",
                         description="The two-step leap. --model sagittal (the default): "
                         "the package default robot's shipped hurdle leap "
                         "(experiments/hurdle.toml's trial, kept in "
                         "hexleap/data/robot_leap.json) predicted by the sagittal model from "
                         "the robot's own state at the trigger under the robot's control, "
                         "beside what the robot did. --model three-leg (implied by any of "
                         "--params, --mode, --second-*): the paper's leap on the three-leg "
                         "model, chained: the first step from running, the second from where "
                         "the first flight comes down. Exit status 0 for a clean leap, 1 when "
                         "it is not clean (the output says why), 2 for bad input.")
    two.add_argument("--model", choices=TWO_STEP_MODELS, default=None,
                     help="sagittal (default) or three-leg (the default once a three-leg "
                     "option is given)")
    two.add_argument("--params", help="three-leg: robot parameter TOML (default: the "
                     "package's)")
    two.add_argument("--second-z0", type=_finite, default=None,
                     help="COM height at the second touch-down [m] (default 0.095)")
    two.add_argument("--second-pitch-deg", type=_finite, default=None,
                     help="pitch at the second touch-down [deg] (default -10)")
    two.add_argument("--second-leg-rate", type=_finite, default=None,
                     help="legs' speed relative to the body at the second touch-down [rad/s] "
                     "(physical mode; they meet the ground with a plastic impact; default 0: "
                     "placed and held by the flight controller)")
    _mode_arg(two, default=None)
    two.add_argument("--json", action="store_true", help="print one JSON object")
    two.set_defaults(func=_two_step)

    study = sub.add_parser("study", help="run a Sec. III study config; write CSV + PNG")
    study.add_argument("config", help="study TOML (see experiments/)")
    study.add_argument("--out", required=True, help="output directory")
    study.set_defaults(func=_study)

    energy = sub.add_parser("energy", help="energy budget: what a step needs vs the motors")
    energy.add_argument("--params", help="robot parameter TOML (default: the package's)")
    energy.add_argument("--step-distance", type=_finite, required=True,
                        help="touch-down to next touch-down [m] (paper: 0.43, 0.74)")
    energy.add_argument("--rise", type=_finite, required=True,
                        help="flight apex above take-off [m] (paper: about 0.1)")
    energy.add_argument("--stance-time", type=_finite, required=True, help="stance [s]")
    energy.add_argument("--motors", type=int, required=True, help="motors thrusting (3 or 6)")
    energy.add_argument("--run-in-speed", type=_finite,
                        help="forward speed at touch-down [m/s] (default: [running])")
    energy.add_argument("--json", action="store_true")
    energy.set_defaults(func=_energy)

    cal = sub.add_parser("calibrate", help="fit the unknown parameters to the paper's targets")
    cal.add_argument("config", help="calibration TOML (see experiments/calibration.toml)")
    cal.add_argument("--out", required=True, help="output directory")
    cal.add_argument("--maxiter", type=int, help="global-search generations")
    cal.add_argument("--workers", type=int, help="processes for the global search")
    cal.add_argument("--no-sensitivity", action="store_true")
    cal.set_defaults(func=_calibrate)

    bench = sub.add_parser("bench", help="time per leap: single calls, the batch path, and "
                           "the share of time outside the compiled kernel")
    bench.add_argument("--n", type=int, default=200, help="leaps to time")
    _mode_arg(bench)
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.set_defaults(func=_bench)


def _mode_arg(p, default: str | None = DEFAULT_MODE) -> None:
    p.add_argument("--mode", choices=MODES, default=default,
                   help="physical: leg + rotor inertia, Coulomb stick-slip, current limit "
                   "(default); paper: the paper's model (massless legs, pure rolling, no "
                   "current limit)")


def _leap(args) -> int:
    from hexleap.model.leap import simulate_leap
    from hexleap.model.touchdown import touchdown_state
    from hexleap.params import load_params

    _check_leg_rate_mode("--leg-rate", args.leg_rate, args.mode)
    params = load_params(args.params)
    vx = params.running.forward_speed if args.vx is None else args.vx
    vz = params.running.vertical_speed if args.vz is None else args.vz
    td = touchdown_state(args.z0, args.pitch_deg, vx, vz, args.pitch_rate_deg,
                         leg_rate=args.leg_rate)
    res = simulate_leap(params, td, step=args.step, voltage=args.voltage, mode=args.mode)
    s = res.summary()
    s["touchdown"] = {"z": args.z0, "pitch_deg": args.pitch_deg, "vx": vx, "vz": vz,
                      "pitch_rate_deg_s": args.pitch_rate_deg, "step": args.step}
    if args.json:
        print(json.dumps(_jsonable(s)))
        return 0
    print(f"leap, step {args.step} ({args.mode} mode): z0 = {args.z0:g} m, pitch "
          f"{args.pitch_deg:g} deg, vx {vx:.3f} m/s, vz {vz:.3f} m/s")
    print("  " + ("clean leap" if s["ok"] else f"NOT a clean leap: {s['reason']}"))
    lo = ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in s["liftoff_s"].items())
    print(f"  lift-off (from touch-down): {lo}")
    if s["takeoff"]:
        t = s["takeoff"]
        print(f"  take-off: t {t['t'] * 1e3:.1f} ms, z {t['z']:.4f} m, vx {t['vx']:.3f} m/s, "
              f"vz {t['vz']:.3f} m/s, pitch {t['pitch_deg']:.2f} deg, "
              f"pitch rate {t['pitch_rate_deg_s']:.1f} deg/s")
        print(f"  motor work {s['motor_work_j']:.2f} J, peak |f/N| over the contact "
              f"{s['peak_friction_ratio']:.3g} (while N > 0.2 m g: "
              f"{s['peak_friction_ratio_loaded']:.3g})")
        for leg in ("front", "middle", "hind"):
            print(f"  {leg:<6} slides {s['slip_time_s'][leg] * 1e3:5.1f} ms "
                  f"(friction work {s['friction_work_j'][leg]:.3f} J), jammed "
                  f"{s['jam_time_s'][leg] * 1e3:5.1f} ms, peak current "
                  f"{s['peak_current_a'][leg]:.1f} A")
    if s["ok"]:
        print(f"  apex {s['apex_z']:.4f} m, flight {s['flight_distance']:.3f} m, step "
              f"{s['step_distance']:.3f} m, landing pitch {s['landing_pitch_deg']:.2f} deg")
    _print_impact(s["touchdown_impact"], "  ")
    _print_energy_note(s["energy_balance"], "  ")
    return 0


def _check_leg_rate_mode(option: str, leg_rate, mode: str) -> None:
    if leg_rate is not None and mode == "paper":
        raise HexleapError(f"{option} {leg_rate:g} is a physical-mode touch-down (legs with "
                           "inertia meeting the ground with an impact); the paper mode's legs "
                           "are massless and turn as rolling needs: drop it or use --mode "
                           "physical")


def _print_impact(impact: dict, indent: str) -> None:
    """One line for a touch-down impact (legs arriving at a given rate); nothing without."""
    if not impact["energy_lost_j"]:
        return
    imp = ", ".join(f"{k} {impact['impulse_ns'][k]:.2f}" for k in ("front", "middle", "hind"))
    print(f"{indent}touch-down impact: {impact['energy_lost_j']:.2f} J taken out (plastic), "
          f"impulse along each strut [N s]: {imp}")


def _print_energy_note(eb: dict, indent: str) -> None:
    """One line when the stance's energy does not add up beyond the lift-off springs (the
    tolerance: hexleap.model.energy_balance.ENERGY_BALANCE_TOL_J); nothing when it does."""
    u = eb["unexplained_j"]
    if eb["consistent"] or u is None or not math.isfinite(u):
        return
    dropped = sum(v for v in eb["liftoff_spring_j"].values()
                  if v is not None and math.isfinite(v))
    print(f"{indent}energy balance: {u:.3g} J unaccounted beyond the lift-off springs' "
          f"{dropped:.2f} J (tolerance {eb['tolerance_j']:g} J), largest jump "
          f"{eb['largest_jump_j']:.3g} J at {eb['at_s'] * 1e3:.2f} ms: a non-physical "
          f"transient, see docs/three_leg_model.md")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _two_step(args) -> int:
    given = [f"--{k.replace('_', '-')}" for k in THREE_LEG_OPTIONS
             if getattr(args, k) is not None]
    if args.model == "sagittal" and given:
        raise HexleapError(f"{', '.join(given)}: a three-leg model option; the sagittal model "
                           "predicts the robot's own leap (drop it, or add --model three-leg)")
    if args.model == "sagittal" or (args.model is None and not given):
        return _robot_two_step(args)
    return _three_leg_two_step(args)


def _robot_two_step(args) -> int:
    """The shipped hurdle leap: the sagittal model from the robot's trigger, beside the
    robot (:mod:`hexleap.planning.robot_leap`)."""
    from hexleap.lab.replay import tolerance
    from hexleap.planning.robot_leap import ROBOT_LEAP_FILE, load_robot_leap, predict_robot_leap
    from hexleap.report.paper_numbers import load_paper_numbers

    out = predict_robot_leap(load_robot_leap())
    out["model_kind"] = "sagittal"
    tol = tolerance(load_paper_numbers())
    out["tolerance"] = {"vx": tol["vx_m_s"], "vz": tol["vz_m_s"], "pitch_deg": tol["pitch_deg"],
                        "z": tol["z_m"], "t": tol["stance_s"]}
    out["within_tolerance"] = all(e[q] <= out["tolerance"][q] for e in out["error"].values()
                                  for q in e) and len(out["error"]) == 2
    if args.json:
        print(json.dumps(_jsonable(out)))
        return 0 if out["ok"] else 1
    m, r, trial = out["model"], out["robot"], out["trial"]
    print(f"two-step leap on the sagittal model from the robot's trigger ({out['source']}: "
          f"start {trial.get('start_distance')} m, seed {trial.get('seed')}; "
          f"{ROBOT_LEAP_FILE.name}): " + ("clean" if out["ok"] else f"NOT clean: "
                                            f"{out['reason']}"))
    print("  take-off        model     robot    |diff|  (the paper's model-robot tolerance)")
    rows = (("t", "s", ".4f"), ("z", "m", ".4f"), ("vx", "m/s", "+.3f"), ("vz", "m/s", "+.3f"),
            ("pitch_deg", "deg", "+.2f"))
    for step in ("first", "second"):
        mt, rt = m["takeoff"].get(step), r["takeoff"].get(step)
        if mt is None or rt is None:
            print(f"  {step}: {'the model has no such take-off' if mt is None else '-'}")
            continue
        for q, unit, fmt in rows:
            e = abs(mt[q] - rt[q])
            print(f"  {step:6s} {q:9s} {format(mt[q], fmt):>9s} {format(rt[q], fmt):>9s} "
                  f"{e:8.4f}  ({out['tolerance'][q]:g} {unit})")
    lo = m.get("liftoff_s", {}).get("second", {})
    print(f"  steps {_num(m.get('first_step_distance'))} / "
          f"{_num(m.get('second_step_distance'))} m (robot "
          f"{_num(r.get('first_step_distance'))} / {_num(r.get('second_step_distance'))}), "
          f"landing pitch {_num(m['landing_pitch_deg'], '+.1f')} deg (robot "
          f"{_num(r.get('landing_pitch_deg'), '+.1f')}), clearance "
          f"{_num(1e3 * m['clearance'], '+.1f')} mm (robot "
          f"{_num(1e3 * r['clearance'], '+.1f')}), rise {_num(m['rise'])} m")
    print("  second-step lift-off front/middle/hind "
          + "/".join(_ms(lo.get(k)) for k in ("front", "middle", "hind"))
          + " ms from its touch-down (the paper: 37/55/67)")
    print("  within the paper's tolerance at both take-offs: "
          + ("yes" if out["within_tolerance"] else "no"))
    return 0 if out["ok"] else 1


def _num(v, fmt: str = ".3f") -> str:
    return "-" if v is None else format(v, fmt)


def _three_leg_two_step(args) -> int:
    from hexleap.model.two_step import (SECOND_LEG_RATE, SECOND_PITCH_DEG, SECOND_Z0,
                                        hurdle_clearance, two_step_leap)
    from hexleap.params import load_params

    params = load_params(args.params)
    if args.mode is None:
        args.mode = DEFAULT_MODE
    z0 = SECOND_Z0 if args.second_z0 is None else args.second_z0
    pitch = SECOND_PITCH_DEG if args.second_pitch_deg is None else args.second_pitch_deg
    _check_leg_rate_mode("--second-leg-rate", args.second_leg_rate, args.mode)
    # the paper mode's massless legs turn as rolling needs: no leg rate to report
    leg_rate = None if args.mode == "paper" else (
        SECOND_LEG_RATE if args.second_leg_rate is None else args.second_leg_rate)
    leap = two_step_leap(params, z0=z0, pitch_deg=pitch, leg_rate=leg_rate, mode=args.mode)
    out = {"ok": leap.ok, "mode": args.mode, "second_z0": z0, "second_pitch_deg": pitch,
           "second_leg_rate": leg_rate}
    for name, r in (("first", leap.first), ("second", leap.second)):
        if r is None:
            out[name] = None
            continue
        s = _jsonable(r.summary())
        s["touchdown"] = {"z": r.touchdown.z, "pitch_deg": math.degrees(r.touchdown.pitch),
                          "vx": r.touchdown.vx, "vz": r.touchdown.vz,
                          "pitch_rate_deg_s": math.degrees(r.touchdown.pitch_rate)}
        s["rise"] = None if not r.ok else r.apex_z - r.touchdown.z
        s["speedup"] = None if not r.takeoff else r.takeoff["vx"] - r.touchdown.vx
        s["hurdle_clearance"] = _jsonable(hurdle_clearance(params, r.takeoff)) \
            if r.ok else None
        out[name] = s
    if args.json:
        print(json.dumps(out))
        return 0 if leap.ok else 1
    held = "" if leg_rate is None else f", legs at {leg_rate:g} rad/s to the body"
    print(f"two-step leap ({args.mode} mode); second touch-down z0 {z0:g} m, pitch {pitch:g} "
          f"deg{held}: {'clean' if leap.ok else 'NOT clean'}")
    for name in ("first", "second"):
        s = out[name]
        if s is None:
            print(f"  {name} step: not run (the first did not land cleanly)")
            continue
        td = s["touchdown"]
        lo = "/".join(f"{_ms(s['liftoff_s'][k])}" for k in ("front", "middle", "hind"))
        print(f"  {name} step from z {td['z']:.4f} m, vx {td['vx']:.3f}, vz {td['vz']:.3f} m/s, "
              f"pitch rate {td['pitch_rate_deg_s']:.1f} deg/s: "
              + ("clean" if s["ok"] else f"NOT clean: {s['reason']}"))
        print(f"    lift-off front/middle/hind {lo} ms")
        if s["ok"]:
            print(f"    step {s['step_distance']:.3f} m, rise {s['rise']:.3f} m, landing pitch "
                  f"{s['landing_pitch_deg']:.2f} deg, take-off pitch rate "
                  f"{s['takeoff']['pitch_rate_deg_s']:.1f} deg/s, speed gain "
                  f"{s['speedup']:+.3f} m/s, hurdle (0.095 m) clearance "
                  f"{s['hurdle_clearance']:+.3f} m")
        sl = ", ".join(f"{k} {s['slip_time_s'][k] * 1e3:.1f}/{s['jam_time_s'][k] * 1e3:.1f}"
                       for k in ("front", "middle", "hind"))
        print(f"    slide/jam [ms]: {sl}; friction work "
              f"{sum(s['friction_work_j'].values()):.3f} J; peak current "
              f"{max(s['peak_current_a'].values()):.1f} A")
        _print_impact(s["touchdown_impact"], "    ")
        _print_energy_note(s["energy_balance"], "    ")
    if not leap.ok and args.params is None:
        # why the paper's nominal case can fail on the package default (README "Parameters")
        print("  note: the package default is the MuJoCo robot's parameter set, whose leap is "
              "designed by search (`hexleap plan leap`); the paper's case on the model refit "
              "to the paper's numbers: --params experiments/params/refit_physical.toml")
    return 0 if leap.ok else 1


def _ms(v) -> str:
    return "never" if v is None else f"{v * 1e3:.1f}"


def _energy(args) -> int:
    from hexleap.model.energy_budget import energy_budget
    from hexleap.model.touchdown import MAX_VX
    from hexleap.params import load_params

    check_number("--motors", args.motors, integer=True, lo=1, hi=6,
                 unit="(the robot has six motors)")
    if args.run_in_speed is not None:
        check_number("--run-in-speed", args.run_in_speed, lo=0.0, hi=MAX_VX,
                     unit="m/s (forward running)")
    b = energy_budget(load_params(args.params), step_distance=args.step_distance,
                      rise=args.rise, stance_time=args.stance_time, motors=args.motors,
                      run_in_speed=args.run_in_speed)
    if args.json:
        print(json.dumps(b.as_dict()))
        return 0
    print(f"take-off needs vx {b.takeoff_vx:.2f} m/s, vz {b.takeoff_vz:.2f} m/s: "
          f"{b.takeoff_kinetic_j:.1f} J of kinetic energy")
    print(f"running brings {b.run_in_kinetic_j:.1f} J; the stance must add "
          f"{b.needed_from_motors_j:.1f} J")
    print(f"{b.motors} motors at their peak {b.motor_peak_power_w:.1f} W each for "
          f"{args.stance_time * 1e3:.0f} ms give at most {b.motor_max_work_j:.1f} J")
    return 0


def _calibrate(args) -> int:
    from pathlib import Path

    from hexleap import progress
    from hexleap.model.calibration import calibrate, load_config, sensitivity
    from hexleap.model.calibration.fit import calibration_generations
    from hexleap.report.calibration_report import check_report_dir, write_report

    cfg = load_config(args.config)
    check_report_dir(args.out)  # before the fit: a bad --out costs none of it
    with progress.bar(calibration_generations(cfg, args.maxiter), "generation",
                      "calibrate") as bar:
        res = calibrate(cfg, maxiter=args.maxiter, workers=args.workers,
                        progress=lambda: bar.update(1))
    sens = None if args.no_sensitivity else sensitivity(res)
    paths = write_report(res, args.out, sens, config_name=Path(args.config).name)
    print(f"cost {res.cost:.3f} after {res.evaluations} evaluations")
    for t, r in zip(cfg.targets, res.residuals):
        print(f"  {t.name:<26} target {t.value:<8g} achieved {res.observed[t.name]:<10.4g} "
              f"residual {r:+.2f}")
    for kind, p in paths.items():
        print(f"wrote {kind}: {p}")
    return 0


def _study(args) -> int:
    from hexleap.model.studies import run_study
    from hexleap.report.model_figures import plot_study

    study = run_study(args.config, args.out)
    print(f"wrote csv: {study.csv}")
    print(f"wrote png: {plot_study(study)}")
    return 0


def _bench(args) -> int:
    from hexleap.model.bench import run_benchmark

    check_number("--n", args.n, integer=True, lo=1, hi=MAX_BENCH_LEAPS, unit="leaps to time")
    b = run_benchmark(n=args.n, mode=args.mode)
    if args.json:
        print(json.dumps(b))
        return 0
    print(f"{b['cpu']}, {b['cores']} core(s); {b['n']} second-step leaps ({args.mode} mode):")
    print(f"  single calls      : {b['single_ms']:.3f} ms/leap")
    print(f"  batch (one call)  : {b['batch_ms']:.3f} ms/leap; "
          f"{b['outside_kernel_share'] * 100:.1f} % of its time outside the compiled kernel")
    print(f"  solve_ivp reference (1e-11, paper mode): {b['reference_ms']:.1f} ms/leap")
    return 0
