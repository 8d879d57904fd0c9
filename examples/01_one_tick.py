"""One filter tick: a planner wants 1 m/s straight at a person 1.5 m ahead; what may it do?

Run: python examples/01_one_tick.py
"""

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter


def main() -> None:
    safety = SafetyFilter(FilterConfig(robot="scout_mini"))  # paper settings for the Scout Mini
    robot = RobotState(position=(0.0, 0.0), yaw=0.0)  # world frame [m], [rad], at rest
    person = Person(id=1, position=(1.5, 0.0))  # standing 1.5 m ahead [m]
    result = safety.step(nominal=Command(vx=1.0), robot=robot, people=[person], t=0.0)
    print(f"nominal vx 1.00 m/s -> safe vx {result.command.vx:.3f} m/s ({result.status.value})")
    seen = result.diagnostics["people"][0]
    print(
        f"person {seen['id']}: {seen['distance']:.2f} m away, safety distance "
        f"{seen['d_safety']:.2f} m, zone {seen['zone']}, speed cap {seen['speed_cap']:.2f} m/s"
    )


if __name__ == "__main__":
    main()
