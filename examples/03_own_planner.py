"""Wrap your own planner: any function Observation -> Command goes through the filter.

This planner drives forward in a gentle arc at 1 m/s and ignores people entirely; the filter
keeps the robot out of the crossing walker's safety distance.

Run: python examples/03_own_planner.py
"""

from safety_filter import Command, RobotState
from safety_filter.sim import ConstantVelocity, Observation, Simulation, make_filter


def my_planner(obs: Observation) -> Command:
    """Your planner: 1 m/s forward, turning left at 0.05 rad/s (body frame)."""
    return Command(vx=1.0, wz=0.05)


def main() -> None:
    walker = ConstantVelocity(id=1, position=(6.0, -4.0), velocity=(0.0, 1.0))  # [m], [m/s]
    sim = Simulation(
        make_filter("scout_mini"),
        robot=RobotState(position=(0.0, 0.0), yaw=0.0),
        people=[walker],
        planner=my_planner,
        duration=12.0,  # [s]
    )
    m = sim.run().metrics
    print(f"closest approach {m.min_separation:.2f} m (safety margin {m.min_safety_margin:+.2f} m)")
    print(
        f"ticks inside a safety distance while approaching: {m.ticks_inside_safety_moving_towards}"
    )


if __name__ == "__main__":
    main()
