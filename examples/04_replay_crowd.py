"""Replay recorded pedestrians through the filter, with a noisy, lossy tracker.

Replayed people do not react to the robot: they can walk into it, so the count of ticks inside a
safety distance while approaching is not always 0 here (the robot brakes as hard as it can).
Uses an ETH/UCY file when given (a path to e.g. students003.txt), else the default crowd
(Zara from the directory $SAFETY_FILTER_PEDESTRIANS names, else the bundled synthetic crowd).

Run: python examples/04_replay_crowd.py [TRAJECTORY_FILE]
"""

import sys

from safety_filter.sim import PerceptionSettings, run_scenario


def main(people_file: str | None = None) -> None:
    tracker = PerceptionSettings(latency=0.15, position_noise=0.05, dropout=0.05)  # [s], [m], [-]
    result = run_scenario(
        "crowd-replay",
        robot="go1",
        seed=1,
        duration=10.0,
        people_file=people_file,
        perception=tracker,
    )
    m = result.metrics
    print(f"replayed {result.log.header['people_file']}")
    print(f"time to goal: {m.time_to_goal} s, minimum separation {m.min_separation:.2f} m")
    print(
        f"ticks inside a safety distance while approaching: {m.ticks_inside_safety_moving_towards}"
    )
    print(
        "share of time per zone: " + ", ".join(f"{k} {v:.0%}" for k, v in m.zone_fraction.items())
    )


if __name__ == "__main__":
    main(*sys.argv[1:2])
