"""``safety-filter plot-field``: contour picture of the speed-limit field around a person."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..exceptions import ConfigError
from ..validation import MAX_PERSON_SPEED
from . import _args

#: Image formats of ``--out`` (matplotlib writes them by suffix).
IMAGE_SUFFIXES = (".png", ".svg", ".pdf")
#: Largest half-width of the picture [m]: the field is at its far value a few metres out.
MAX_EXTENT = 100.0


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "plot-field",
        help="draw the speed-limit field and zones around a (moving) person",
        description="Contours of the Gaussian speed-limit field (paper Eq. 3-5) with the zones.",
    )
    parser.add_argument(
        "--speed",
        type=_args.in_range(0.0, MAX_PERSON_SPEED),
        default=1.0,
        help=f"person's speed [m/s], at most {MAX_PERSON_SPEED:g} (default 1)",
    )
    parser.add_argument(
        "--heading", type=_args.finite, default=0.0, help="walking direction [deg] (default 0)"
    )
    parser.add_argument(
        "--robot",
        type=_args.robot,
        default="scout_mini",
        help="scout_mini (default), go1, or a robot profile file *.toml (its robot_size)",
    )
    parser.add_argument(
        "--extent",
        type=_args.in_range(0.0, MAX_EXTENT, low_open=True),
        default=5.0,
        help=f"half-width of the picture [m], in (0, {MAX_EXTENT:g}] (default 5)",
    )
    parser.add_argument(
        "--out",
        type=_args.output_file(*IMAGE_SUFFIXES),
        default=Path("safety-filter-out") / "speed-field.png",
        help="image file (.png, .svg or .pdf; its folder must exist, default "
        "./safety-filter-out/speed-field.png, created)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import viz
    from ..config import FilterConfig
    from ..types import Person

    params = FilterConfig(robot=args.robot).proxemics
    heading = math.radians(args.heading)
    person = Person(
        "person",
        (0.0, 0.0),
        (args.speed * math.cos(heading), args.speed * math.sin(heading)),
        heading,
    )
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)  # the default's folder
        viz.plot_speed_field(person, params, args.out, extent=args.extent)
    except OSError as err:
        raise ConfigError(f"--out {args.out}: cannot write: {err.strerror or err}") from None
    print(f"wrote {args.out}")
    return 0
