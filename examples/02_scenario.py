"""Run the paper's scenario 1 (approach a standing person) and print where the robot stopped.

Run: python examples/02_scenario.py [go1|scout_mini]
"""

import sys

from safety_filter.sim import run_scenario


def main(robot: str = "scout_mini") -> None:
    result = run_scenario("approach-standing", robot=robot, seed=0)
    m = result.metrics
    print(f"{robot}: stopped {m.stop_distance:.2f} m from the person, in the {m.stop_zone} zone")
    print(f"minimum separation {m.min_separation:.2f} m, time to stop {m.time_to_stop:.1f} s")
    print(f"filter tick p99 {m.tick_time_p99 * 1e3:.2f} ms")


if __name__ == "__main__":
    main(*sys.argv[1:2])
