"""``safety-filter zones``: safety distance and golden-ratio zone boundaries for a speed."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from ..exceptions import ConfigError
from ..proxemics import GOLDEN_RATIO, ZONE_NAMES, comfort_zones, safety_distance
from . import _args


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "zones", help="print the safety distance and the comfort-zone boundaries [m]"
    )
    parser.add_argument(
        "--v-rel",
        type=_args.non_negative,
        default=0.0,
        help="closing speed [m/s], a magnitude >= 0 (default 0)",
    )
    parser.add_argument(
        "--robot-size", type=_args.non_negative, default=0.0, help="sensor to leading edge [m]"
    )
    parser.add_argument(
        "--t1", type=_args.non_negative, default=0.15, help="reaction time [s] (default 0.15)"
    )
    parser.add_argument(
        "--t2", type=_args.non_negative, default=1.0, help="stopping time [s] (default 1.0)"
    )
    parser.add_argument(
        "--r-p", type=_args.non_negative, default=0.45, help="body radius [m] (default 0.45)"
    )
    parser.add_argument(
        "--f-v", type=_args.in_range(0.0, 1.0), default=1.0, help="velocity factor in [0, 1]"
    )
    parser.add_argument(
        "--phi",
        type=_args.in_range(1.0, 1e6, low_open=True),
        default=GOLDEN_RATIO,
        help="zone ratio > 1 (default: the golden ratio)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    with np.errstate(over="ignore"):  # an overflow is reported below, naming the arguments
        d_safety = safety_distance(
            args.v_rel,
            t1=args.t1,
            t2=args.t2,
            r_p=args.r_p,
            robot_size=args.robot_size,
            f_v=args.f_v,
        )
        bounds = comfort_zones(d_safety, phi=args.phi)
    if not all(math.isfinite(value) for value in (d_safety, *bounds)):
        raise ConfigError(
            f"--v-rel {args.v_rel:g} m/s (with --t1, --t2, --phi as given) puts the zone "
            "boundaries beyond any finite distance; give a physical speed"
        )
    zones = [
        {"zone": name, "from_m": float(lo), "to_m": None if hi is None else float(hi)}
        for name, lo, hi in zip(ZONE_NAMES, [0.0, *bounds], [*bounds, None], strict=True)
    ]
    if args.json:
        # "to_m": null marks the unbounded public zone.
        body = {"v_rel": args.v_rel, "robot_size": args.robot_size, "d_safety": d_safety}
        print(json.dumps({**body, "boundaries": bounds.tolist(), "zones": zones}, allow_nan=False))
        return 0
    print(f"closing speed {args.v_rel:.2f} m/s, robot size {args.robot_size:.2f} m")
    print(f"safety distance {d_safety:.3f} m")
    for zone in zones:
        upper = "inf" if zone["to_m"] is None else f"{zone['to_m']:.3f}"
        print(f"  {zone['zone']:<22} {zone['from_m']:6.3f} .. {upper:>6} m")
    return 0
