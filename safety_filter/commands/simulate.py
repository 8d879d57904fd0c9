"""``safety-filter simulate``: run a named scenario through the filter; metrics as text or JSON."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

import numpy as np

from ..exceptions import ConfigError
from . import _args

#: Display names of the robot profiles.
ROBOT_NAMES: dict[str, str] = {"scout_mini": "Scout Mini", "go1": "Go1"}
#: Progress is reported on stderr every this many simulated seconds.
PROGRESS_EVERY: float = 5.0


def register(subparsers: argparse._SubParsersAction) -> None:
    from ..sim.scenarios import ROBOTS, SCENARIOS

    parser = subparsers.add_parser(
        "simulate",
        help="run a scenario in closed loop and report its metrics",
        description="Scenarios: " + ", ".join(SCENARIOS) + ". Units: SI.",
    )
    parser.add_argument("--scenario", required=True, choices=SCENARIOS, help="scenario name")
    parser.add_argument(
        "--robot",
        type=_args.robot,
        help=f"{' or '.join(ROBOTS)} (default scout_mini), or a robot profile file *.toml",
    )
    parser.add_argument(
        "--config",
        type=_args.input_file,
        help="filter settings TOML (see examples/config.toml); its robot unless --robot",
    )
    parser.add_argument(
        "--people-file",
        type=_args.input_file,
        help="trajectory file (ETH/UCY .txt or CSV) for crowd-replay",
    )
    parser.add_argument(
        "--seed", type=_args.seed, default=0, help="seed of perception noise/dropout (default 0)"
    )
    parser.add_argument(
        "--duration", type=_args.positive, help="simulated time [s] (default: the scenario's)"
    )
    parser.add_argument(
        "--noise", type=_args.non_negative, default=0.0, help="position noise std per axis [m]"
    )
    parser.add_argument(
        "--velocity-noise", type=_args.non_negative, default=0.0, help="velocity noise std [m/s]"
    )
    parser.add_argument(
        "--dropout", type=_args.in_range(0.0, 0.99), default=0.0, help="per-tick dropout [0, 1)"
    )
    parser.add_argument(
        "--latency",
        type=_args.non_negative,
        help="perception latency [s] (default: profile t1 - dt)",
    )
    parser.add_argument(
        "--out",
        type=_args.output_folder,
        help="folder for the log (.jsonl), metrics and figure (created)",
    )
    parser.add_argument(
        "--animate", action="store_true", help="also write a GIF animation to --out"
    )
    parser.add_argument("--no-settle", action="store_true", help="run the full duration")
    parser.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    parser.set_defaults(func=run)


#: Ticks of this first stretch of a run [s] include one-time set-up (imports, solver workspace).
WARM_UP: float = 1.0


def crowd_line(people_file: str) -> str:
    """Which crowd a crowd-replay run replayed: a recorded file or the bundled synthetic one."""
    from ..sim.scenarios import BUNDLED_CROWD, PEDESTRIANS_ENV, shared_pedestrian_dir

    path = Path(people_file)
    if path.name == BUNDLED_CROWD:
        directory = shared_pedestrian_dir()
        where = f"not in {directory}" if directory else f"not given (${PEDESTRIANS_ENV} is unset)"
        return (
            f"replayed crowd: the bundled synthetic crowd ({BUNDLED_CROWD}), because the ETH/UCY "
            f"files are {where} (give one with --people-file)"
        )
    return f"replayed crowd: recorded pedestrians from {path.name} ({path})"


def summary_lines(metrics, log=None, *, paced: bool = False) -> list[str]:
    """A short human-readable account of a run's metrics (and its ``log``: the crowd replayed,
    the control period and the set-up ticks, when given); ``paced``: the ticks ran one per
    control period in real time (else back to back, as a simulation runs them)."""
    m = metrics
    header = {} if log is None else log.header
    robot = ROBOT_NAMES.get(m.robot, f"robot {m.robot}")
    ended = {"settled": "settled", "duration": "full duration"}.get(m.end_reason, m.end_reason)
    lines = [
        f"{m.scenario} with the {robot}: {m.simulated_time:.1f} s simulated ({ended}), "
        f"{m.ticks} ticks"
    ]
    if header.get("people_file") and m.scenario == "crowd-replay":
        lines.append(crowd_line(header["people_file"]))
    if m.stop_distance is not None:
        zone = (m.stop_zone or "?").replace("_", "-")
        lines.append(
            f"robot stopped {m.stop_distance:.2f} m from the engaged person, "
            f"in the {zone} zone, after {m.time_to_stop:.1f} s"
        )
    elif m.time_to_stop is not None:
        lines.append(f"robot came to rest after {m.time_to_stop:.1f} s")
    if m.time_to_goal is not None:
        lines.append(f"goal reached after {m.time_to_goal:.1f} s")
    if m.min_separation is not None:
        lines += _separation_lines(m)
    if m.tick_time_p50 is not None:
        lines += _tick_lines(m, log, paced)
    return lines


def _separation_lines(m) -> list[str]:
    closest = f"closest approach to a person {m.min_separation:.2f} m"
    if m.ticks_inside_safety_moving_towards:
        return [
            f"{closest}; UNSAFE: inside a person's safety distance while moving towards them "
            f"on {m.ticks_inside_safety_moving_towards} ticks (by up to "
            f"{-m.min_safety_margin:.2f} m)"
        ]
    if m.ticks_inside_safety == 0:
        return [f"{closest}, never inside a safety distance (margin {m.min_safety_margin:+.2f} m)"]
    return [
        f"{closest}; people came up to {-m.min_safety_margin:.2f} m inside their safety "
        f"distance on {m.ticks_inside_safety} ticks, each time with the robot at rest or moving "
        "away (the filter only stops the robot's own approach)",
        "never moved towards a person while inside their safety distance",
    ]


def _tick_lines(m, log, paced: bool) -> list[str]:
    ms = 1e3
    period = ""
    if log is not None and paced:
        period = f", one tick every {log.dt * ms:.0f} ms"
    elif log is not None:  # a tick finds the last one's code and data in the caches
        period = (
            f", ticks back to back (a robot's, one every {log.dt * ms:.0f} ms, cost more:"
            ' docs/benchmarking.md, "Paced ticks")'
        )
    lines = [
        f"filter tick: median {m.tick_time_p50 * ms:.2f} ms, p99 {m.tick_time_p99 * ms:.2f} ms,"
        f" max {m.tick_time_max * ms:.2f} ms of wall time{period}; fallback stops "
        f"{m.fallback_count}"
    ]
    if log is None:
        return lines
    times = log.tick_time
    early = log.t < WARM_UP
    load = f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs now"
    if early.any() and (~early).any():
        later = float(np.percentile(times[~early], 99))
        lines.append(
            f"  first {WARM_UP:g} s (includes one-time set-up): up to "
            f"{times[early].max() * ms:.1f} ms a tick; after it p99 {later * ms:.2f} ms; "
            f"times grow with other work on the machine ({load})"
        )
    return lines


def _progress(prefix: str):
    next_report = [PROGRESS_EVERY]

    def report(t: float, duration: float) -> None:
        if t + 1e-9 >= next_report[0]:
            print(f"{prefix}: t = {t:.0f} s of {duration:.0f} s", file=sys.stderr, flush=True)
            next_report[0] += PROGRESS_EVERY

    return report


def filter_config(args: argparse.Namespace):
    """The FilterConfig of ``--config`` and ``--robot`` (default: the Scout Mini preset)."""
    from ..config import FilterConfig

    if args.config is None:
        return FilterConfig(robot=args.robot or "scout_mini")
    if args.robot is not None:
        raise ConfigError("give the robot either with --robot or in --config's robot key")
    return FilterConfig.from_toml(args.config)


def file_stem(*parts: str) -> str:
    """A file-name stem from ``parts`` (robot names from a TOML file may hold any character)."""
    return re.sub(r"[^\w.-]+", "_", "-".join(parts))


def run(args: argparse.Namespace) -> int:
    from .. import SafetyFilter
    from ..sim import PerceptionSettings, run_scenario
    from ..sim.perception import default_latency

    if args.people_file is not None and args.scenario != "crowd-replay":
        raise ConfigError("--people-file applies to the crowd-replay scenario only")
    config = filter_config(args)
    robot = config.profile.name
    perception = None
    if args.latency is not None or args.noise or args.velocity_noise or args.dropout:
        latency = (
            args.latency
            if args.latency is not None
            else default_latency(config.profile.t1, config.dt)
        )
        perception = PerceptionSettings(latency, args.noise, args.velocity_noise, args.dropout)
    out = args.out
    stem = file_stem(args.scenario, robot)
    try:
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
        result = run_scenario(
            args.scenario,
            robot=robot,
            seed=args.seed,
            duration=args.duration,
            people_file=args.people_file,
            perception=perception,
            log_path=None if out is None else out / f"{stem}.jsonl",
            settle=not args.no_settle,
            progress=_progress("safety-filter simulate"),
            safety_filter=SafetyFilter(config),
        )
        written = []
        if out is not None:
            from .. import viz

            (out / f"{stem}-metrics.json").write_text(result.metrics.to_json(indent=2) + "\n")
            viz.plot_run(result.log, out / f"{stem}.png")
            written = [f"{stem}.jsonl", f"{stem}-metrics.json", f"{stem}.png"]
            if args.animate:
                viz.animate_run(result.log, out / f"{stem}.gif")
                written.append(f"{stem}.gif")
    except OSError as err:
        raise ConfigError(f"--out {out}: cannot write: {err.strerror or err}") from None
    if args.json:
        print(result.metrics.to_json())
        return 0
    for line in summary_lines(result.metrics, result.log):
        print(line)
    if written:
        print(f"wrote {', '.join(written)} in {out}")
    return 0
