"""``hexleap plan ...`` sub-commands.

``hexleap plan stride`` prints the stride-length regulation of paper Sec. IV (eqs. 15-20) for
given distances and stride limits, with the paper's eq. (20) stride map or the one measured on
the simulated robot (``--stride-map robot``).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from hexleap.config_tables import check_number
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
                                ("--p-inc", args.p_inc, dict(lo=0.0, hi=1.0, lo_open=True,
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
