"""``safety-filter demo``: paper scenario 2 (Scout Mini): a summary, a figure, an animation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: Where the demo writes its files unless ``--out`` says otherwise.
DEFAULT_OUT = Path("safety-filter-out")
SCENARIO = "approach-walking"
ROBOT = "scout_mini"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="show the filter at work: robot and person approach each other (no arguments needed)",
        description=(
            "Runs the approach-walking scenario (the paper's scenario 2) with the Scout Mini "
            "profile, prints where the robot stopped, and writes a figure and an animation."
        ),
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})"
    )
    parser.add_argument("--robot", default=ROBOT, help="scout_mini (default) or go1")
    parser.add_argument("--no-animation", action="store_true", help="skip the GIF")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import viz
    from ..sim import run_scenario
    from .simulate import summary_lines

    out: Path = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
        result = run_scenario(SCENARIO, robot=args.robot, log_path=out / f"{SCENARIO}.jsonl")
        figure = out / f"{SCENARIO}.png"
        viz.plot_run(result.log, figure, title=f"{SCENARIO} ({args.robot}): paper scenario 2")
        progression = out / f"{SCENARIO}-progression.png"
        viz.plot_progression(result.log, progression)
        (out / f"{SCENARIO}-metrics.json").write_text(result.metrics.to_json(indent=2) + "\n")
        written = [figure, progression, out / f"{SCENARIO}-metrics.json", out / f"{SCENARIO}.jsonl"]
        if not args.no_animation:
            written.insert(2, viz.animate_run(result.log, out / f"{SCENARIO}.gif"))
    except OSError as err:
        print(f"safety-filter demo: error: {err}", file=sys.stderr)
        return 2
    print("safety-filter demo: a robot and a person walk towards each other (paper scenario 2)")
    for line in summary_lines(result.metrics):
        print("  " + line)
    print(f"wrote to {out}/:")
    for path in written:
        print(f"  {path.name}")
    return 0
