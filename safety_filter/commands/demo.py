"""``safety-filter demo``: paper scenario 2 (Scout Mini): a summary, a figure, an animation."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..exceptions import ConfigError
from . import _args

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
        "--out",
        type=_args.output_folder,
        default=DEFAULT_OUT,
        help=f"output folder (default ./{DEFAULT_OUT}, created)",
    )
    parser.add_argument(
        "--robot",
        type=_args.robot,
        default=ROBOT,
        help="scout_mini (default), go1, or a robot profile file *.toml",
    )
    parser.add_argument("--no-animation", action="store_true", help="skip the GIF")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import FilterConfig, SafetyFilter, viz
    from ..sim import run_scenario
    from .simulate import summary_lines

    out: Path = args.out
    config = FilterConfig(robot=args.robot)
    robot = config.profile.name
    try:
        out.mkdir(parents=True, exist_ok=True)
        result = run_scenario(
            SCENARIO,
            robot=robot,
            log_path=out / f"{SCENARIO}.jsonl",
            safety_filter=SafetyFilter(config),
        )
        figure = out / f"{SCENARIO}.png"
        viz.plot_run(result.log, figure, title=f"{SCENARIO} ({robot}): paper scenario 2")
        progression = out / f"{SCENARIO}-progression.png"
        viz.plot_progression(result.log, progression)
        (out / f"{SCENARIO}-metrics.json").write_text(result.metrics.to_json(indent=2) + "\n")
        written = [figure, progression, out / f"{SCENARIO}-metrics.json", out / f"{SCENARIO}.jsonl"]
        if not args.no_animation:
            written.insert(2, viz.animate_run(result.log, out / f"{SCENARIO}.gif"))
    except OSError as err:
        raise ConfigError(f"--out {out}: cannot write: {err.strerror or err}") from None
    print("safety-filter demo: a robot and a person walk towards each other (paper scenario 2)")
    for line in summary_lines(result.metrics, result.log):
        print("  " + line)
    print(f"wrote to {out}/:")
    for path in written:
        print(f"  {path.name}")
    return 0
