"""The named scenarios (the paper's two experiments and common encounters) and ``run_scenario``.

World frame: the robot starts at the origin facing +x (except ``crowd-replay``, which places it
in the replayed scene). The nominal planner drives at ``min(1.0 m/s, profile max speed)`` (the
paper's A = 1 m/s) and knows nothing about people: keeping the distances is the filter's job.

- ``approach-standing``: paper scenario 1. A person stands 10 m ahead, facing the robot; the robot
  is to deliver to them (engaged) and heads straight for them.
- ``approach-walking``: paper scenario 2. Robot and engaged person approach each other; the person
  walks 4 m towards the robot at 0.8 m/s and stops.
- ``crossing``: a person crosses the robot's straight 12 m path at 1.0 m/s, timed to meet it.
- ``passing``: a person walks towards the robot at 1.0 m/s, 1.2 m to the side of its path.
- ``overtaking``: a person walks the robot's way at 0.4 m/s; the robot's waypoints overtake them
  2 m to the side and rejoin the line 8 m ahead.
- ``group``: four reactive (social-force) walkers cross the robot's path together.
- ``step-closer`` / ``step-back``: as ``approach-standing`` (the person 10 m ahead, facing the
  robot), seen through a noisy tracker (:data:`STEP_NOISE`); once the robot has rested in front of
  them for :data:`STEP_AFTER_REST`, the person takes one step of :data:`STEP_LENGTH` towards it
  or away from it, still facing it (the equilibrium rule, docs/filter.md section 11).
- ``crowd-replay``: the robot crosses a recorded scene along its long side: by default the ETH/UCY
  ``crowds_zara01`` file from the directory ``$SAFETY_FILTER_PEDESTRIANS`` names, when it is
  there, else the bundled synthetic crowd; replay starts at the busiest window of the run's length.

A run ends at the scenario's duration, or earlier once it has settled: the robot at rest for
:data:`SETTLE_TIME` with the engaged person at rest (approach scenarios; after the step in the
step scenarios) or at its goal.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ..groups import DEFAULT_RULES as DEFAULT_GROUP_RULES
from ..types import Person, RobotState
from .metrics import STOP_SPEED
from .people import ConstantVelocity, PeopleModel, Replay, Standing, WaypointWalker
from .perception import Perception, PerceptionSettings, default_latency
from .planners import ENGAGED, GoToGoal, Planner, WaypointFollower
from .simulation import SimResult, SimState, Simulation
from .social_force import SocialForceAgent, SocialForceCrowd
from .trajectories import Tracks, read_tracks

#: Robot profiles the scenarios are defined for.
ROBOTS: tuple[str, ...] = ("scout_mini", "go1")
#: How long the robot must be at rest before a run counts as settled [s].
SETTLE_TIME: float = 1.0
#: Largest |yaw rate| [rad/s] of a robot at rest: a robot turning in place has not settled (0.25:
#: above the yaw jitter of a robot at rest before a noisily tracked person, 0.17 rad/s in
#: step-closer; the facing turn, docs/filter.md section 11, is faster until nearly done).
STOP_YAW_RATE: float = 0.25
#: Environment variable naming a directory of ETH/UCY files (the crowd-replay default's source).
PEDESTRIANS_ENV: str = "SAFETY_FILTER_PEDESTRIANS"
#: The ETH/UCY file crowd-replay uses by default, when that directory holds it.
DEFAULT_REPLAY_FILE: str = "crowds_zara01.txt"
#: The bundled synthetic crowd (CSV track format), used when no ETH/UCY file is found.
BUNDLED_CROWD: str = "synthetic_crowd.csv"


def shared_pedestrian_dir() -> Path | None:
    """The directory of ETH/UCY files named by ``$SAFETY_FILTER_PEDESTRIANS`` (None: unset)."""
    value = os.environ.get(PEDESTRIANS_ENV)
    return Path(value) if value else None


def default_crowd_file() -> Path:
    """The ETH/UCY file from :func:`shared_pedestrian_dir` when there, else the bundled crowd."""
    directory = shared_pedestrian_dir()
    if directory is not None and (directory / DEFAULT_REPLAY_FILE).is_file():
        return directory / DEFAULT_REPLAY_FILE
    return Path(str(resources.files("safety_filter.data") / BUNDLED_CROWD))


@dataclass
class ScenarioContext:
    """What a scenario builder gets.

    Attributes:
        robot: profile name. kinematics: "unicycle" or "holonomic". cruise_speed: [m/s].
        seed: run seed. people_file: trajectory file for replay scenarios (None: default).
        duration: simulated duration [s].
    """

    robot: str
    kinematics: str
    cruise_speed: float
    seed: int
    duration: float
    people_file: Path | None = None

    @property
    def holonomic(self) -> bool:
        return self.kinematics == "holonomic"


@dataclass
class ScenarioSetup:
    """A built scenario: initial robot state, people, planner, goal (x, y) [m] (None: no goal),
    whether a person is engaged, and extra header fields for the log."""

    robot: RobotState
    people: Sequence[PeopleModel]
    planner: Planner
    goal: tuple[float, float] | None = None
    engaged: bool = False
    extras: dict[str, Any] = field(default_factory=dict)
    #: the tracker's (position [m], velocity [m/s]) noise when the run does not set perception
    noise: tuple[float, float] = (0.0, 0.0)
    #: ``ready(t)``: the run may count as settled only from when it is true (None: always)
    ready: Callable[[float], bool] | None = None


@dataclass(frozen=True)
class Scenario:
    """A named scenario: ``build(context) -> ScenarioSetup``; ``duration`` is its default [s]."""

    name: str
    description: str
    duration: float
    build: Callable[[ScenarioContext], ScenarioSetup]


class Settled:
    """``until`` test: robot at rest (translation below :data:`STOP_SPEED`, yaw rate below
    :data:`STOP_YAW_RATE`) for ``hold`` [s] after moving, with the engaged person at rest
    (``engaged=True``) or the robot within ``tolerance`` [m] of ``goal``; not before
    ``ready(t)`` holds (when given)."""

    def __init__(
        self,
        *,
        hold: float,
        engaged: bool,
        goal: tuple[float, float] | None,
        tolerance: float,
        ready: Callable[[float], bool] | None = None,
    ):
        self.hold, self.engaged, self.goal, self.tolerance = hold, engaged, goal, tolerance
        self.ready = ready
        self.moved = False
        self.rest_since: float | None = None

    def __call__(self, state: SimState) -> bool:
        speed = math.hypot(*state.robot.velocity)
        if speed >= STOP_SPEED or abs(state.robot.yaw_rate) >= STOP_YAW_RATE:
            self.moved, self.rest_since = True, None
            return False
        if not self.moved or (self.ready is not None and not self.ready(state.t)):
            self.rest_since = None
            return False
        if self.engaged:
            target = [p for p in state.people if p.engaged]
            settled = bool(target) and target[0].speed < STOP_SPEED
        elif self.goal is not None:
            dx, dy = state.robot.position[0] - self.goal[0], state.robot.position[1] - self.goal[1]
            settled = math.hypot(dx, dy) <= self.tolerance
        else:
            settled = False
        if not settled:
            self.rest_since = None
            return False
        if self.rest_since is None:
            self.rest_since = state.t
        return state.t - self.rest_since >= self.hold


# -- the scenarios -----------------------------------------------------------------------------

_START = RobotState((0.0, 0.0), 0.0)


def _approach_standing(ctx: ScenarioContext) -> ScenarioSetup:
    person = Standing(1, (10.0, 0.0), heading=math.pi, engaged=True)
    planner = GoToGoal(ENGAGED, ctx.cruise_speed, ctx.holonomic, tolerance=0.0, slow_radius=0.0)
    return ScenarioSetup(_START, [person], planner, engaged=True)


def _approach_walking(ctx: ScenarioContext) -> ScenarioSetup:
    person = WaypointWalker(1, ((10.0, 0.0), (6.0, 0.0)), 0.8, final_heading=math.pi, engaged=True)
    planner = GoToGoal(ENGAGED, ctx.cruise_speed, ctx.holonomic, tolerance=0.0, slow_radius=0.0)
    return ScenarioSetup(_START, [person], planner, engaged=True)


def _go_to(ctx: ScenarioContext, goal: tuple[float, float]) -> GoToGoal:
    return GoToGoal(goal, ctx.cruise_speed, ctx.holonomic, tolerance=0.05, slow_radius=1.0)


def _crossing(ctx: ScenarioContext) -> ScenarioSetup:
    goal = (12.0, 0.0)
    person = ConstantVelocity(1, (6.0, -6.0), (0.0, 1.0))
    return ScenarioSetup(_START, [person], _go_to(ctx, goal), goal)


def _passing(ctx: ScenarioContext) -> ScenarioSetup:
    goal = (12.0, 0.0)
    person = ConstantVelocity(1, (14.0, 1.2), (-1.0, 0.0))
    return ScenarioSetup(_START, [person], _go_to(ctx, goal), goal)


def _overtaking(ctx: ScenarioContext) -> ScenarioSetup:
    goal = (18.0, 0.0)
    person = WaypointWalker(1, ((2.0, 0.0), (30.0, 0.0)), 0.4)
    planner = WaypointFollower(
        [(1.0, 0.0), (4.0, 2.0), (14.0, 2.0), goal],
        ctx.cruise_speed,
        ctx.holonomic,
        tolerance=0.05,
    )
    return ScenarioSetup(_START, [person], planner, goal)


def _group(ctx: ScenarioContext) -> ScenarioSetup:
    goal = (14.0, 0.0)
    offsets = ((-0.5, -0.4), (0.5, -0.4), (-0.5, 0.4), (0.5, 0.4))
    agents = [
        SocialForceAgent(i + 1, (7.0 + dx, -5.0 + dy), (7.0 + dx, 7.0 + dy), desired_speed=1.0)
        for i, (dx, dy) in enumerate(offsets)
    ]
    return ScenarioSetup(_START, [SocialForceCrowd(agents)], _go_to(ctx, goal), goal)


#: Gap [m] between the bodies of neighbouring members of the ``conversation`` scenario's group.
CONVERSATION_GAP = 1.2


def _conversation(ctx: ScenarioContext) -> ScenarioSetup:
    """Three people in a conversational F-formation centred on the robot's straight path, facing
    its centre, 1.2 m between neighbours' bodies: one gap opens towards the robot."""
    goal, centre = (12.0, 0.0), (6.0, 0.0)
    side = CONVERSATION_GAP + 2 * DEFAULT_GROUP_RULES.body_radius
    radius = side / math.sqrt(3.0)
    people = []
    for k in range(3):
        angle = 2 * math.pi * k / 3  # one member on the far side, the gap between the others
        x, y = centre[0] + radius * math.cos(angle), centre[1] + radius * math.sin(angle)
        people.append(Standing(k + 1, (x, y), heading=angle + math.pi))
    return ScenarioSetup(_START, people, _go_to(ctx, goal), goal)


def _engaged_group(ctx: ScenarioContext, engaged: int) -> ScenarioSetup:
    """The ``conversation`` group, the robot sent to its member ``engaged`` (0: the far side)."""
    centre = (6.0, 0.0)
    side = CONVERSATION_GAP + 2 * DEFAULT_GROUP_RULES.body_radius
    radius = side / math.sqrt(3.0)
    people = []
    for k in range(3):
        angle = 2 * math.pi * k / 3
        x, y = centre[0] + radius * math.cos(angle), centre[1] + radius * math.sin(angle)
        people.append(Standing(k + 1, (x, y), heading=angle + math.pi, engaged=k == engaged))
    planner = GoToGoal(ENGAGED, ctx.cruise_speed, ctx.holonomic, tolerance=0.0, slow_radius=0.0)
    return ScenarioSetup(_START, people, planner, engaged=True)


def _approach_group(ctx: ScenarioContext) -> ScenarioSetup:
    """The ``conversation`` group; the robot is sent to its member on the far side, who faces it
    across the o-space: it stops at the group's boundary, outside the o-space, facing its
    centre on the way there."""
    return _engaged_group(ctx, 0)


def _approach_group_near(ctx: ScenarioContext) -> ScenarioSetup:
    """The ``conversation`` group; the robot is sent to the member on its left of the gap: it
    stops beside the group heading for them, about 35 degrees off the o-space centre, then
    turns in place to face the centre (the facing rule, docs/filter.md section 11)."""
    return _engaged_group(ctx, 1)


def _walking_group(ctx: ScenarioContext) -> ScenarioSetup:
    """A pair walking side by side (1.0 m apart) ahead of the robot and slower, the robot's
    start on the line between them; the planner overtakes in the lane to their left."""
    goal = (18.0, 2.5)
    people = [WaypointWalker(k + 1, ((3.0, y), (40.0, y)), 0.4) for k, y in enumerate((-0.5, 0.5))]
    planner = WaypointFollower(
        [(1.0, 0.0), (4.0, 2.5), goal], ctx.cruise_speed, ctx.holonomic, tolerance=0.05
    )
    return ScenarioSetup(_START, people, planner, goal)


def _approach_from_behind(ctx: ScenarioContext) -> ScenarioSetup:
    """A person standing 1.2 m beside the robot's straight path, facing the way the robot
    drives: the robot comes up from behind and passes them."""
    goal = (12.0, 0.0)
    person = Standing(1, (6.0, 1.2), heading=0.0)
    return ScenarioSetup(_START, [person], _go_to(ctx, goal), goal)


#: The engaged person's step in ``step-closer`` and ``step-back`` [m], and its speed [m/s].
STEP_LENGTH: float = 0.4
STEP_SPEED: float = 0.5
#: How long [s] the robot rests in front of the person before they step.
STEP_AFTER_REST: float = 2.0
#: The tracker noise of the step scenarios: (position [m], velocity [m/s]) per axis.
STEP_NOISE: tuple[float, float] = (0.05, 0.15)


class SteppingPerson(PeopleModel):
    """An engaged person standing at ``position`` [m], facing ``heading`` [rad], who takes one
    step ``step`` (dx, dy) [m] at ``speed`` [m/s] once the (true) robot, having moved, has been
    at rest for ``after_rest`` [s]; their body keeps facing ``heading`` (a step back is taken
    backwards). Deterministic: the step starts on the tick after the rest condition holds."""

    def __init__(
        self,
        id: int | str,
        position: tuple[float, float],
        heading: float,
        step: tuple[float, float],
        *,
        speed: float = STEP_SPEED,
        after_rest: float = STEP_AFTER_REST,
        engaged: bool = True,
    ) -> None:
        self.id, self.heading, self.engaged = id, heading, engaged
        self.position = (float(position[0]), float(position[1]))
        self.step = (float(step[0]), float(step[1]))
        self.speed, self.after_rest = float(speed), float(after_rest)
        self.length = math.hypot(*self.step)
        self.start: float | None = None  # when the step starts [s]
        self._moved = False
        self._rest_since: float | None = None

    @property
    def end(self) -> float | None:
        """When the step ends [s] (None: not started)."""
        return None if self.start is None else self.start + self.length / self.speed

    def finished(self, t: float) -> bool:
        """The step is over at ``t`` [s]."""
        end = self.end
        return end is not None and t >= end

    def people(self, t: float) -> list[Person]:
        x, y = self.position
        velocity = (0.0, 0.0)
        if self.start is not None and t > self.start:
            done = min((t - self.start) * self.speed, self.length) / self.length
            x, y = x + done * self.step[0], y + done * self.step[1]
            if done < 1.0:
                scale = self.speed / self.length
                velocity = (self.step[0] * scale, self.step[1] * scale)
        return [Person(self.id, (x, y), velocity, self.heading, engaged=self.engaged)]

    def advance(self, t: float, dt: float, robot: RobotState) -> None:
        if self.start is not None:
            return
        if math.hypot(*robot.velocity) >= STOP_SPEED:
            self._moved, self._rest_since = True, None
            return
        if not self._moved:
            return
        if self._rest_since is None:
            self._rest_since = t
        if t - self._rest_since >= self.after_rest:
            self.start = t + dt


def _stepping(ctx: ScenarioContext, towards: bool) -> ScenarioSetup:
    step = (-STEP_LENGTH, 0.0) if towards else (STEP_LENGTH, 0.0)
    person = SteppingPerson(1, (10.0, 0.0), math.pi, step)
    planner = GoToGoal(ENGAGED, ctx.cruise_speed, ctx.holonomic, tolerance=0.0, slow_radius=0.0)
    return ScenarioSetup(
        _START,
        [person],
        planner,
        engaged=True,
        noise=STEP_NOISE,
        ready=person.finished,
        extras={"step": list(step)},
    )


def _step_closer(ctx: ScenarioContext) -> ScenarioSetup:
    return _stepping(ctx, towards=True)


def _step_back(ctx: ScenarioContext) -> ScenarioSetup:
    return _stepping(ctx, towards=False)


def replay_window(tracks: Tracks, duration: float, *, step: float = 1.0) -> float:
    """Start time [s] of the ``duration`` [s] window with the most people on average (the
    count sampled every ``step`` [s]; the earliest such window)."""
    starts = np.array([track.start for track in tracks.tracks])
    ends = np.array([track.end for track in tracks.tracks])
    grid = np.arange(tracks.start, tracks.end + step / 2, step)
    present = np.sum((starts <= grid[:, None]) & (grid[:, None] <= ends), axis=1)
    width = max(1, min(len(grid), round(duration / step)))
    mean = np.convolve(present, np.ones(width) / width, mode="valid")
    return float(grid[int(np.argmax(mean))])


def _crowd_replay(ctx: ScenarioContext) -> ScenarioSetup:
    path = ctx.people_file or default_crowd_file()
    tracks = read_tracks(path)
    positions = np.concatenate([track.position for track in tracks.tracks])
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    centre = (lo + hi) / 2
    axis = int(np.argmax(hi - lo))  # cross along the scene's long side, through its centre
    start, goal = centre.copy(), centre.copy()
    start[axis], goal[axis] = lo[axis] + 0.5, hi[axis] - 0.5
    yaw = 0.0 if axis == 0 else math.pi / 2
    robot = RobotState((float(start[0]), float(start[1])), yaw)
    goal_xy = (float(goal[0]), float(goal[1]))
    window = replay_window(tracks, ctx.duration)
    return ScenarioSetup(
        robot,
        [Replay(tracks, start=window)],
        _go_to(ctx, goal_xy),
        goal_xy,
        extras={"people_file": str(path), "replay_start": window},
    )


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "approach-standing",
            "robot delivers to a standing person 10 m ahead",
            25.0,
            _approach_standing,
        ),
        Scenario(
            "approach-walking", "robot and person approach each other", 20.0, _approach_walking
        ),
        Scenario("crossing", "a person crosses the robot's path", 20.0, _crossing),
        Scenario("passing", "a person walks past the robot the other way", 20.0, _passing),
        Scenario("overtaking", "the robot overtakes a slower person", 40.0, _overtaking),
        Scenario("group", "a group of four walkers crosses the robot's path", 22.0, _group),
        Scenario(
            "conversation",
            "three people talking (an F-formation) stand on the robot's path",
            30.0,
            _conversation,
        ),
        Scenario(
            "approach-group",
            "the robot is sent to a member of a talking group, across its o-space",
            25.0,
            _approach_group,
        ),
        Scenario(
            "approach-group-near",
            "the robot is sent to the near member of a talking group and turns to face its centre",
            25.0,
            _approach_group_near,
        ),
        Scenario(
            "approach-from-behind",
            "the robot passes a person from behind (they face away from it)",
            25.0,
            _approach_from_behind,
        ),
        Scenario(
            "walking-group",
            "the robot overtakes a pair walking side by side",
            40.0,
            _walking_group,
        ),
        Scenario(
            "step-closer",
            "the engaged person steps 0.4 m closer after the robot has arrived (noisy tracker)",
            35.0,
            _step_closer,
        ),
        Scenario(
            "step-back",
            "the engaged person steps 0.4 m back after the robot has arrived (noisy tracker)",
            35.0,
            _step_back,
        ),
        Scenario("crowd-replay", "the robot crosses a replayed crowd", 25.0, _crowd_replay),
    )
}


def make_filter(robot: str = "scout_mini", config: Any = None, *, real_time: bool = False) -> Any:
    """A SafetyFilter for ``robot`` (paper settings), or built from ``config`` (a FilterConfig).

    Unless ``real_time``, the wall-clock ``time_limit`` is removed (only the solver's iteration
    budget bounds a solve): a simulated outcome never depends on machine load.
    """
    from .. import FilterConfig, SafetyFilter

    if robot not in ROBOTS:
        raise ConfigError(f"unknown robot {robot!r}; expected one of {', '.join(ROBOTS)}")
    config = config if config is not None else FilterConfig(robot=robot)
    return SafetyFilter(config if real_time else replace(config, time_limit=None))


def scenario_simulation(
    name: str,
    *,
    robot: str = "scout_mini",
    seed: int = 0,
    duration: float | None = None,
    config: Any = None,
    people_file: str | Path | None = None,
    perception: PerceptionSettings | None = None,
    log_path: str | Path | None = None,
    settle: bool = True,
    safety_filter: Any = None,
    on_tick: Callable[[dict[str, Any], Any], None] | None = None,
    base_factory: Callable[[RobotState], Any] | None = None,
    metadata: dict[str, Any] | None = None,
) -> Simulation:
    """The :class:`Simulation` of scenario ``name``, ready to run (see :func:`run_scenario`).

    ``base_factory(start)`` builds what executes the commands from the scenario's initial
    robot state (default: the simulated base); ``metadata`` adds fields to the log header.
    """
    if name not in SCENARIOS:
        raise ConfigError(f"unknown scenario {name!r}; expected one of {', '.join(SCENARIOS)}")
    if safety_filter is None:
        safety_filter = make_filter(robot, config)
    profile = safety_filter.profile
    run_time = float(duration) if duration is not None else SCENARIOS[name].duration
    ctx = ScenarioContext(
        robot=robot,
        kinematics=profile.kinematics,
        cruise_speed=min(1.0, float(profile.max_speed)),
        seed=seed,
        duration=run_time,
        people_file=None if people_file is None else Path(people_file),
    )
    setup = SCENARIOS[name].build(ctx)
    settings = perception or PerceptionSettings(
        default_latency(profile.t1, safety_filter.config.dt), *setup.noise
    )
    tolerance = 0.3
    until = (
        Settled(
            hold=SETTLE_TIME,
            engaged=setup.engaged,
            goal=setup.goal,
            tolerance=tolerance,
            ready=setup.ready,
        )
        if settle
        else None
    )
    base = None if base_factory is None else base_factory(setup.robot)
    return Simulation(
        safety_filter,
        robot=setup.robot if base is None else base.state,
        people=setup.people,
        planner=setup.planner,
        duration=run_time,
        perception=Perception(settings, seed=seed),
        until=until,
        log_path=log_path,
        metadata={
            "scenario": name,
            "robot": robot,
            "seed": seed,
            **setup.extras,
            **(metadata or {}),
        },
        goal=setup.goal,
        goal_tolerance=tolerance,
        base=base,
        on_tick=on_tick,
    )


def run_scenario(
    name: str,
    *,
    robot: str = "scout_mini",
    seed: int = 0,
    duration: float | None = None,
    config: Any = None,
    people_file: str | Path | None = None,
    perception: PerceptionSettings | None = None,
    log_path: str | Path | None = None,
    settle: bool = True,
    progress: Callable[[float, float], None] | None = None,
    safety_filter: Any = None,
    on_tick: Callable[[dict[str, Any], Any], None] | None = None,
) -> SimResult:
    """Run scenario ``name`` (a key of :data:`SCENARIOS`) and return its log and metrics.

    Args:
        robot: "scout_mini" or "go1" (paper settings); ignored for the profile when ``config``
            (a FilterConfig) is given, but still recorded.
        seed: seed of the perception noise and dropout.
        duration: simulated time [s] (default: the scenario's).
        people_file: trajectory file for crowd-replay (ETH/UCY ``.txt`` or CSV ``.csv``).
        perception: latency/noise/dropout (default: latency t1 - dt and the scenario's tracker
            noise: none, but :data:`STEP_NOISE` for step-closer and step-back).
        log_path: JSON Lines log written tick by tick (None: memory only).
        settle: end early once the run has settled (see the module docstring).
        progress: ``progress(t, duration)`` callback, about once per simulated second.
        safety_filter: run this SafetyFilter instance (``robot`` and ``config`` then only label
            the run); default a new one from ``config`` or the robot's paper settings.
        on_tick: ``on_tick(record, result)`` after every filter step (see :class:`Simulation`).
    Raises:
        ConfigError: unknown scenario or robot. TrajectoryFormatError: bad people file.
    """
    simulation = scenario_simulation(
        name,
        robot=robot,
        seed=seed,
        duration=duration,
        config=config,
        people_file=people_file,
        perception=perception,
        log_path=log_path,
        settle=settle,
        safety_filter=safety_filter,
        on_tick=on_tick,
    )
    return simulation.run(progress)


__all__ = [
    "ROBOTS",
    "SCENARIOS",
    "SETTLE_TIME",
    "STEP_LENGTH",
    "STEP_NOISE",
    "STOP_YAW_RATE",
    "Scenario",
    "ScenarioContext",
    "ScenarioSetup",
    "Settled",
    "SteppingPerson",
    "default_crowd_file",
    "make_filter",
    "replay_window",
    "run_scenario",
    "scenario_simulation",
    "shared_pedestrian_dir",
]
