"""``safety-filter zones``: safety distance and golden-ratio zone boundaries for a speed."""

from __future__ import annotations

import argparse
import json

from ..proxemics import GOLDEN_RATIO, ZONE_NAMES, comfort_zones, safety_distance


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "zones", help="print the safety distance and the comfort-zone boundaries [m]"
    )
    parser.add_argument("--v-rel", type=float, default=0.0, help="closing speed [m/s] (default 0)")
    parser.add_argument("--robot-size", type=float, default=0.0, help="sensor to leading edge [m]")
    parser.add_argument("--t1", type=float, default=0.15, help="reaction time [s] (default 0.15)")
    parser.add_argument("--t2", type=float, default=1.0, help="stopping time [s] (default 1.0)")
    parser.add_argument("--r-p", type=float, default=0.45, help="body radius [m] (default 0.45)")
    parser.add_argument("--f-v", type=float, default=1.0, help="velocity factor (default 1)")
    parser.add_argument("--phi", type=float, default=GOLDEN_RATIO, help="zone ratio (golden)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    d_safety = safety_distance(
        args.v_rel, t1=args.t1, t2=args.t2, r_p=args.r_p, robot_size=args.robot_size, f_v=args.f_v
    )
    bounds = comfort_zones(d_safety, phi=args.phi)
    zones = [
        {"zone": name, "from_m": float(lo), "to_m": None if hi is None else float(hi)}
        for name, lo, hi in zip(ZONE_NAMES, [0.0, *bounds], [*bounds, None], strict=True)
    ]
    if args.json:
        # "to_m": null marks the unbounded public zone.
        body = {"v_rel": args.v_rel, "robot_size": args.robot_size, "d_safety": d_safety}
        print(json.dumps({**body, "boundaries": bounds.tolist(), "zones": zones}))
        return 0
    print(f"closing speed {args.v_rel:.2f} m/s, robot size {args.robot_size:.2f} m")
    print(f"safety distance {d_safety:.3f} m")
    for zone in zones:
        upper = "inf" if zone["to_m"] is None else f"{zone['to_m']:.3f}"
        print(f"  {zone['zone']:<22} {zone['from_m']:6.3f} .. {upper:>6} m")
    return 0
