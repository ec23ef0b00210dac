"""``hexleap plan ...`` sub-commands.

``hexleap plan stride`` prints the stride-length regulation of paper Sec. IV (eqs. 15-20) for
given distances and stride limits, with the paper's eq. (20) stride map or the one measured on
the simulated robot (``--stride-map robot``).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, replace

from hexleap import progress
from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.planning.stride_map_file import robot_stride_map
from hexleap.planning.stride_regulator import PAPER_STRIDE_MAP, StrideMap, plan_stride


def _stride_map(name: str) -> StrideMap:
    if name == "robot":
        # the measured map is data (hexleap/data/robot_stride_map.toml): no simulation
        return robot_stride_map()
    return PAPER_STRIDE_MAP


def _stride(args: argparse.Namespace) -> int:
    # name the flag the user typed (plan_stride checks the same bounds by argument name)
    for flag, value, bounds in (("--d-m", args.d_m, dict(lo=0.0, lo_open=True, unit="m")),
                                ("--d-j", args.d_j, dict(lo=0.0, unit="m")),
                                ("--d-s", args.d_s, dict(lo=0.0, lo_open=True, unit="m")),
                                ("--p-inc", args.p_inc, dict(lo=0.0, hi=1.0,
                                                             hi_open=True)),
                                ("--p-dec", args.p_dec, dict(lo=0.0, hi=1.0, lo_open=True,
                                                             hi_open=True))):
        check_number(flag, value, **bounds)
    plan = plan_stride(args.d_m, args.d_j, args.d_s, args.p_inc, args.p_dec,
                       stride_map=_stride_map(args.stride_map))
    if args.json:
        print(json.dumps(asdict(plan)))
        return 0
    branch = "increase" if plan.increase else "decrease"
    print(f"n_s (eq. 15):              {plan.n_s}")
    print(f"d_d (eq. 17):              {plan.d_d:.6g} m")
    print(f"adjusted_stride (eq. 18):  {plan.adjusted_stride:.6g} m ({branch})")
    print(f"strides:                   [{', '.join(f'{s:.6g}' for s in plan.strides)}] m")
    print(f"increase:                  {plan.increase}")
    print(f"slow_swing_angle_deg (20): {plan.slow_swing_angle_deg:.6g}")
    if plan.lead_strides:
        # d_m beyond the eq. (16) window: say so, the robot must run these first.
        print(f"lead_strides:              {plan.lead_strides} (ordinary d_s strides run first)")
    return 0


def _design_experiment(args: argparse.Namespace) -> int:
    """Design the leap on the sagittal model from the robot's approaches; write the
    experiment (:mod:`hexleap.sim.design_experiment`)."""
    from hexleap.config_tables import from_table
    from hexleap.files import read_toml
    from hexleap.planning.margin_design import DesignSettings
    from hexleap.sim.design_experiment import check_design_outputs, design_experiment

    settings = DesignSettings()
    if args.design:
        data = read_toml(args.design, "--design file")
        if set(data) - {"design"}:
            raise HexleapError(f"--design {args.design}: only a [design] table, got "
                               f"{sorted(set(data) - {'design'})}")
        settings = from_table(DesignSettings, data.get("design", {}), "design")
    if args.generations is not None:
        check_number("--generations", args.generations, lo=1, hi=1000, integer=True)
        settings = replace(settings, generations=args.generations)
    check_number("--workers", args.workers, lo=1, hi=64, integer=True)
    # before minutes of approaches and search
    check_design_outputs(args.write_config, settings.one_file)
    with progress.bar(None, " step", "design") as bar:
        def say(msg: str) -> None:
            bar.write(msg, file=sys.stdout)
            sys.stdout.flush()
            bar.update(1)
        done = design_experiment(args.gait_config, args.write_config, settings,
                                 workers=args.workers, running_state=args.running_state,
                                 progress=say)
    for line in design_summary(done.leads):
        print(line)
    print(f"targets: d_j {done.d_j:.4f} m (A), d_j_b {done.d_j_b:.4f} m (B); "
          f"{done.wall_time_s:.0f} s")
    for path in done.files.values():
        print(f"wrote {path}")
    print(f"run it: hexleap sim run {done.config}")
    return 0


def design_summary(leads: dict) -> list[str]:
    """One line per lead tripod of a design (``DesignOutcome.leads``): its sequence's loss and
    what the model predicts on that lead's approaches (none: it runs another lead's
    sequence mirrored, designed on that lead's approaches alone)."""
    lines = []
    for lead in ("A", "B"):
        d = leads[lead]
        preds = d.of_lead(lead)
        if not preds:
            lines.append(f"tripod {lead}: runs the sequence of tripod(s) {d.leads} mirrored "
                         f"(designed on their approaches alone)")
            continue
        clear = [p.clearance for p in preds]
        rise = [p.rise for p in preds if p.rise is not None]
        lines.append(f"tripod {lead} (sequence of {d.leads}): last round's loss "
                     f"{d.start_loss:.3f} (its start) -> {d.loss:.3f}; predicted on "
                     f"{len(clear)} approaches: clearance of the enlarged hurdle "
                     f"{1000 * min(clear):.1f} to {1000 * max(clear):.1f} mm, rise "
                     f"{100 * min(rise, default=0):.1f} to {100 * max(rise, default=0):.1f} cm")
    return lines


def _leap(args: argparse.Namespace) -> int:
    """Design the two-step leap on the three-leg model (with --write-config: on the sagittal
    model, from the robot's approaches)."""
    if args.write_config:
        if not args.gait_config:
            raise HexleapError("--write-config needs --gait-config (the leap experiment whose "
                               "gait, sensing and regulation the design runs on)")
        if args.sequence or args.out:
            raise HexleapError("--write-config writes the sequences and the prediction itself: "
                               "leave out --sequence and --out")
        return _design_experiment(args)
    from hexleap.files import check_output_file, read_config, write_text
    from hexleap.params import load_params
    from hexleap.planning.leap_design import (ROBOT_RUNNING_STATE_FILE, RobotRunningState,
                                              design_knots, design_leap)
    from hexleap.planning.leap_sequence import LeapSequence, sequence_for_gait

    # every input and output before the design (a bad path costs no search)
    if args.out:
        check_output_file(args.out, "--out")
    gait = None
    if args.sequence:
        if not args.gait_config:
            raise HexleapError("--sequence needs --gait-config (the experiment whose [gait] the "
                               "sequence runs on)")
        LeapSequence.check_path(args.sequence, "--sequence")
        g = read_config(args.gait_config, "config file").get("gait", {})
        try:
            gait = [float(g[k]) for k in ("period", "slow_duration", "slow_angle_deg",
                                          "offset_deg")]
        except KeyError as exc:
            raise HexleapError(f"{args.gait_config}: [gait] needs {exc}") from None
        except (TypeError, ValueError):
            raise HexleapError(f"{args.gait_config}: [gait] period, slow_duration, "
                               "slow_angle_deg and offset_deg must be numbers") from None
    params = load_params(args.params)
    running = RobotRunningState.load(args.running_state or ROBOT_RUNNING_STATE_FILE)
    design = design_leap(params, running)
    knots = design_knots(params, design)
    out = {"running_state": asdict(running), "v1": design.v1, "z2": design.z2,
           "pitch2_deg": design.pitch2_deg, "underside_clearance": design.underside_clearance,
           "candidates": design.candidates, "knots": asdict(knots)}
    for name in ("first", "second"):
        st = getattr(design, name)
        out[name] = {k: getattr(st, k) for k in ("touchdown", "takeoff", "liftoff_s",
                                                  "flight_time", "landing_pitch_deg", "apex_z",
                                                  "step_distance", "release_hip_deg")}
        out[name]["touchdown_impulse"] = st.grf.get("touchdown_impulse") or {
            "vertical": 0.0, "fore_aft": 0.0}
    if args.out:
        write_text(args.out, json.dumps(design.to_dict() | {"knots": asdict(knots),
                                                            "running_state": asdict(running)}),
                   "--out")
    if gait is not None:
        seq = sequence_for_gait(knots, *gait)
        seq.note = "model design: hexleap plan leap"
        seq.save(args.sequence)
    if args.json:
        print(json.dumps(out))
        return 0
    rs = running
    print(f"running state (robot): vx {rs.forward_speed:.3f} m/s, vz {rs.vertical_speed:.3f} m/s, "
          f"COM {rs.touchdown_height:.4f} m, pitch {rs.pitch_deg:.2f} deg, "
          f"rate {rs.pitch_rate_deg_s:.1f} deg/s")
    print(f"design: first-step voltage {design.v1:.1f} V, second touch-down COM {design.z2:.3f} m"
          f" at pitch {design.pitch2_deg:.2f} deg ({design.candidates} clean candidates)")
    for name in ("first", "second"):
        st = out[name]
        to = st["takeoff"]
        lo = ", ".join(f"{k} {1000 * v:.0f}" for k, v in st["liftoff_s"].items())
        print(f"{name} step: lift-off [ms] {lo}; take-off x {to['x']:.3f} z {to['z']:.3f} "
              f"vx {to['vx']:.3f} vz {to['vz']:.3f} m/s pitch {to['pitch_deg']:.2f} deg "
              f"rate {to['pitch_rate_deg_s']:.1f} deg/s; flight {st['flight_time']:.3f} s; "
              f"landing pitch {st['landing_pitch_deg']:.2f} deg")
    jump = out["second"]["touchdown_impulse"]
    if jump["vertical"]:
        print(f"second touch-down: the legs arrive held and meet the ground with an impact, "
              f"{jump['vertical']:.2f} N s up, {jump['fore_aft']:+.2f} N s fore-aft (model)")
    print(f"second flight: underside apex {design.underside_clearance:+.3f} m over the "
          "0.095 m obstacle (model)")
    print("sequence knots: " + ", ".join(f"{k} {v:.4g}" for k, v in asdict(knots).items()))
    return 0


def _bench(args: argparse.Namespace) -> int:
    from hexleap.sim.design_bench import bench_design
    from hexleap.sim.leap_config import read_experiment

    rounds = int(check_number("--rounds", args.rounds, lo=1, hi=20, integer=True))
    if args.start is not None:
        check_number("--start", args.start, lo=0.5, hi=20.0, unit="m")
    seed = int(check_number("--seed", args.seed, lo=0, integer=True))
    config, leap, base = read_experiment(args.config)
    if leap is None:
        raise HexleapError(f"{args.config}: not a leap experiment (no [leap] table)")
    print(bench_design(config, leap, base, args.start, seed, rounds).report())
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``plan`` area's sub-commands to ``parser`` (called by :mod:`hexleap.cli`)."""
    sub = parser.add_subparsers(dest="plan_cmd", required=True)
    p = sub.add_parser(
        "stride",
        help="stride-length regulation before a leap (Sec. IV, eqs. 15-20)",
        description="Plan the strides that bring the robot from d_m to the leap point d_j.",
    )
    p.add_argument("--d-m", type=float, required=True, metavar="M",
                   help="distance to the obstacle when regulation begins [m]")
    p.add_argument("--d-j", type=float, required=True, metavar="M",
                   help="distance to the obstacle at which the leap starts [m]")
    p.add_argument("--d-s", type=float, required=True, metavar="M",
                   help="nominal stride length [m] (paper: 0.125)")
    p.add_argument("--p-inc", type=float, required=True, metavar="P",
                   help="largest stride increase per stride, fraction (paper: 0.36)")
    p.add_argument("--p-dec", type=float, required=True, metavar="P",
                   help="largest stride decrease per stride, fraction (paper: 0.12)")
    p.add_argument("--stride-map", choices=("paper", "robot"), default="paper",
                   help="stride <-> slow-swing angle map: the paper's eq. (20) (default) or "
                        "the one measured on the MuJoCo robot")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_stride)

    p = sub.add_parser(
        "leap", help="design the two-step leap on the three-leg model (Sec. III)",
        description="Search the model for the first step's voltage and the second touch-down "
                    "that land level with the highest second flight; print the design, its "
                    "predicted take-off states and landing pitches, and its sequence knots.")
    p.add_argument("--params", metavar="FILE", help="robot parameter TOML (default: package)")
    p.add_argument("--running-state", metavar="FILE",
                   help="the robot's measured running touch-down state (default: "
                        "hexleap/data/robot_running_state.toml)")
    p.add_argument("--out", metavar="JSON", help="write the design with both steps' "
                   "predicted trajectories and ground reaction forces (whole robot and per "
                   "model leg, N)")
    p.add_argument("--sequence", metavar="FILE", help="write the 500 Hz sequence (.json/.toml)")
    p.add_argument("--gait-config", metavar="TOML", help="experiment whose [gait] the sequence "
                   "runs on (for --sequence)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--write-config", metavar="OUT.toml", help="design the leap on the "
                   "sagittal model (the robot's own legs, contacts and control) for margin "
                   "over the robot's approaches under --gait-config, and write a runnable "
                   "experiment on it (sequences/OUT_a.json, OUT_b.json and OUT_prediction.json "
                   "beside it; [design] one_sequence or a_for_both: OUT.json for both); minutes")
    p.add_argument("--design", metavar="TOML", help="with --write-config: a [design] table "
                   "(margins, approaches, search; default: hexleap.planning.margin_design's)")
    p.add_argument("--workers", type=int, default=1, metavar="K",
                   help="with --write-config: processes for the search (default 1)")
    p.add_argument("--generations", type=int, metavar="N",
                   help="with --write-config: override [design] generations")
    p.set_defaults(func=_leap)

    p = sub.add_parser(
        "bench", help="one model leap against one robot rollout of it (the design's cost)",
        description="Run the robot to its leap's trigger once, then time, side by side in "
                    "rounds, the sagittal model's predicted leap (what the design evaluates) "
                    "and the MuJoCo robot's rollout of the same leap from the same state; "
                    "print both, their ratio and what the config's design cost on each.")
    p.add_argument("config", metavar="CONFIG.toml", help="a hurdle leap experiment "
                   "(experiments/hurdle.toml)")
    p.add_argument("--start", type=float, metavar="M", help="the approach's start distance "
                   "(default: the config's [leap] start_distance)")
    p.add_argument("--seed", type=int, default=3000, help="the approach's seed "
                   "(default %(default)s)")
    p.add_argument("--rounds", type=int, default=3, help="timing rounds (default 3)")
    p.set_defaults(func=_bench)
