"""``safety-filter plot-field``: contour picture of the speed-limit field around a person."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..exceptions import ConfigError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "plot-field",
        help="draw the speed-limit field and zones around a (moving) person",
        description="Contours of the Gaussian speed-limit field (paper Eq. 3-5) with the zones.",
    )
    parser.add_argument("--speed", type=float, default=1.0, help="person's speed [m/s] (default 1)")
    parser.add_argument(
        "--heading", type=float, default=0.0, help="walking direction [deg] (default 0)"
    )
    parser.add_argument("--robot", default="scout_mini", help="paper settings of scout_mini or go1")
    parser.add_argument("--extent", type=float, default=5.0, help="half-width of the picture [m]")
    parser.add_argument(
        "--out", type=Path, default=Path("safety-filter-out") / "speed-field.png", help="image file"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import viz
    from ..proxemics import ProxemicParams
    from ..types import Person

    if not math.isfinite(args.speed) or args.speed < 0:
        raise ConfigError(f"--speed must be a finite speed >= 0 [m/s], got {args.speed}")
    params = ProxemicParams.paper(args.robot)
    heading = math.radians(args.heading)
    person = Person(
        "person",
        (0.0, 0.0),
        (args.speed * math.cos(heading), args.speed * math.sin(heading)),
        heading,
    )
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        viz.plot_speed_field(person, params, args.out, extent=args.extent)
    except OSError as err:
        print(f"safety-filter plot-field: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0
