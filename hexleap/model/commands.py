"""``hexleap model ...``: leaps, studies and the speed benchmark of the three-leg model."""

from __future__ import annotations

import argparse
import json
import math

from hexleap.errors import HexleapError


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="model_cmd", required=True)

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
    leap.add_argument("--json", action="store_true", help="print one JSON object")
    leap.set_defaults(func=_leap)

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

    bench = sub.add_parser("bench", help="leaps per second and a 50 x 50 design sweep")
    bench.add_argument("--n", type=int, default=200, help="leaps to time on one core")
    bench.add_argument("--grid", type=int, default=50, help="sweep is grid x grid")
    bench.add_argument("--workers", type=int, default=0, help="processes (0: all cores)")
    bench.set_defaults(func=_bench)


def _leap(args) -> int:
    from hexleap.model.leap import simulate_leap, touchdown_state
    from hexleap.params import load_params

    params = load_params(args.params)
    vx = params.running.forward_speed if args.vx is None else args.vx
    vz = params.running.vertical_speed if args.vz is None else args.vz
    td = touchdown_state(args.z0, args.pitch_deg, vx, vz, args.pitch_rate_deg)
    res = simulate_leap(params, td, step=args.step, voltage=args.voltage)
    s = res.summary()
    s["touchdown"] = {"z": args.z0, "pitch_deg": args.pitch_deg, "vx": vx, "vz": vz,
                      "pitch_rate_deg_s": args.pitch_rate_deg, "step": args.step}
    if args.json:
        print(json.dumps(_jsonable(s)))
        return 0
    print(f"leap, step {args.step}: z0 = {args.z0:g} m, pitch {args.pitch_deg:g} deg, "
          f"vx {vx:.3f} m/s, vz {vz:.3f} m/s")
    print("  " + ("clean leap" if s["ok"] else f"NOT a clean leap: {s['reason']}"))
    lo = ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in s["liftoff_s"].items())
    print(f"  lift-off (from touch-down): {lo}")
    if s["takeoff"]:
        t = s["takeoff"]
        print(f"  take-off: t {t['t'] * 1e3:.1f} ms, z {t['z']:.4f} m, vx {t['vx']:.3f} m/s, "
              f"vz {t['vz']:.3f} m/s, pitch {t['pitch_deg']:.2f} deg, "
              f"pitch rate {t['pitch_rate_deg_s']:.1f} deg/s")
        print(f"  motor work {s['motor_work_j']:.2f} J, peak |f/N| "
              f"{s['peak_friction_ratio']:.2f}")
    if s["ok"]:
        print(f"  apex {s['apex_z']:.4f} m, flight {s['flight_distance']:.3f} m, step "
              f"{s['step_distance']:.3f} m, landing pitch {s['landing_pitch_deg']:.2f} deg")
    return 0


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _energy(args) -> int:
    from hexleap.model.energy_budget import energy_budget
    from hexleap.params import load_params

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

    from hexleap.model.calibration import calibrate, load_config, sensitivity, write_report

    cfg = load_config(args.config)
    res = calibrate(cfg, maxiter=args.maxiter, workers=args.workers)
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

    paths = run_study(args.config, args.out)
    for kind, p in paths.items():
        print(f"wrote {kind}: {p}")
    return 0


def _bench(args) -> int:
    from hexleap.model.bench import run_benchmark

    if args.n < 1 or args.grid < 1 or args.workers < 0:
        raise HexleapError(f"--n {args.n}, --grid {args.grid}, --workers {args.workers}: "
                           "counts must be positive (workers >= 0)")
    run_benchmark(n=args.n, grid=args.grid, workers=args.workers)
    return 0
