"""Reactive walkers: a small social-force model (Helbing & Molnar 1995, circular form).

Each agent i with position x_i, velocity v_i, desired speed v0_i and goal g_i feels

    driving      (v0_i e_i - v_i) / tau,            e_i the unit vector to the goal
    people       sum_j A exp((r_i + r_j - d_ij) / B) w(phi_ij) n_ji
    robot        A_robot exp((r_i + r_robot - d_ir) / B) w(phi_ir) n_ri

with d the centre distance [m], n the unit vector pointing away from the other body and
w(phi) = lam + (1 - lam) (1 + cos phi) / 2 the anisotropy (phi the angle between the agent's
walking direction and the other body: things ahead matter more than things behind). Velocities
are integrated with semi-implicit Euler at the simulation step and capped at ``max_speed_factor *
v0``. Within ``goal_tolerance`` of its goal an agent's desired speed becomes 0 (it stops there).
No walls, no group cohesion term: a group is agents that start together and share a goal.

PyPI's ``pysocialforce`` (1.1.2, last release 2020, numba-based) was considered and not used: it
would add numba for a few dozen lines of numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from ..types import Person, RobotState
from .people import PeopleModel
from .trajectories import Track, Tracks


@dataclass(frozen=True)
class SocialForceParams:
    """Settings of the social-force model.

    ``strength`` and ``range_`` are Helbing & Molnar's V0 = 2.1 m^2/s^2 and sigma = 0.3 m in
    force form: the repulsion at contact is V0 / sigma = 7 m/s^2, decaying over sigma.

    Attributes:
        tau: relaxation time towards the desired velocity [s].
        strength: A, interaction strength between people [m/s^2].
        robot_strength: A for the robot [m/s^2] (people keep a wider berth from a machine).
        range_: B, interaction range [m].
        anisotropy: lam in [0, 1], weight of what is behind the agent.
        max_speed_factor: speed cap as a multiple of the desired speed.
        goal_tolerance: distance to the goal [m] at which an agent stops.
    """

    tau: float = 0.5
    strength: float = 7.0
    robot_strength: float = 10.0
    range_: float = 0.3
    anisotropy: float = 0.35
    max_speed_factor: float = 1.3
    goal_tolerance: float = 0.3


@dataclass(frozen=True)
class SocialForceAgent:
    """A reactive walker's initial state.

    Attributes:
        id: person id. position: start (x, y) [m]. goal: (x, y) [m].
        desired_speed: v0 [m/s]. radius: body radius for the interactions [m].
        start_time: time [s] before which the agent stands still at ``position``.
        engaged: the robot's interaction target.
    """

    id: int | str
    position: tuple[float, float]
    goal: tuple[float, float]
    desired_speed: float = 1.2
    radius: float = 0.3
    start_time: float = 0.0
    engaged: bool = False


class SocialForceCrowd(PeopleModel):
    """Agents that walk to their goals, avoiding each other and the robot.

    Args:
        agents: the agents. params: model settings.
        robot_radius: the robot's body radius for the people's avoidance [m].
    """

    def __init__(
        self,
        agents: Sequence[SocialForceAgent],
        params: SocialForceParams | None = None,
        *,
        robot_radius: float = 0.35,
    ) -> None:
        if not agents:
            raise InvalidInputError("SocialForceCrowd.agents", "need at least one agent")
        ids = [agent.id for agent in agents]
        if len(set(ids)) != len(ids):
            raise InvalidInputError("SocialForceCrowd.agents", f"duplicate ids in {ids}")
        self.agents = tuple(agents)
        self.params = params or SocialForceParams()
        self.robot_radius = float(robot_radius)
        self.position = np.array([a.position for a in agents], dtype=float)
        self.velocity = np.zeros_like(self.position)
        self.goal = np.array([a.goal for a in agents], dtype=float)
        self.v0 = np.array([a.desired_speed for a in agents], dtype=float)
        self.radius = np.array([a.radius for a in agents], dtype=float)
        self.start_time = np.array([a.start_time for a in agents], dtype=float)
        to_goal = self.goal - self.position
        self.heading = np.arctan2(to_goal[:, 1], to_goal[:, 0])

    def people(self, t: float) -> list[Person]:
        return [
            Person(
                agent.id,
                (float(self.position[i, 0]), float(self.position[i, 1])),
                (float(self.velocity[i, 0]), float(self.velocity[i, 1])),
                float(self.heading[i]),
                engaged=agent.engaged,
            )
            for i, agent in enumerate(self.agents)
        ]

    def _anisotropy(self, away: np.ndarray, direction: np.ndarray) -> np.ndarray:
        # cos of the angle between the walking direction and the other body (= -away).
        cos_phi = -np.sum(away * direction[:, None, :], axis=-1)
        lam = self.params.anisotropy
        return lam + (1.0 - lam) * (1.0 + cos_phi) / 2.0

    def forces(self, t: float, robot: RobotState | None) -> np.ndarray:
        """(n, 2) acceleration of each agent [m/s^2] at time ``t`` [s]."""
        p = self.params
        to_goal = self.goal - self.position
        goal_dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        e = to_goal / np.maximum(goal_dist, 1e-9)[:, None]
        active = (t >= self.start_time) & (goal_dist > p.goal_tolerance)
        desired = np.where(active[:, None], self.v0[:, None] * e, 0.0)
        force = (desired - self.velocity) / p.tau
        direction = np.stack([np.cos(self.heading), np.sin(self.heading)], axis=1)

        delta = self.position[:, None, :] - self.position[None, :, :]  # from j to i
        dist = np.hypot(delta[..., 0], delta[..., 1])
        np.fill_diagonal(dist, np.inf)
        away = delta / np.maximum(dist, 1e-9)[..., None]
        reach = self.radius[:, None] + self.radius[None, :]
        magnitude = (
            p.strength * np.exp((reach - dist) / p.range_) * self._anisotropy(away, direction)
        )
        force += np.sum(magnitude[..., None] * away, axis=1)

        if robot is not None:
            delta_r = self.position - np.asarray(robot.position)[None, :]
            dist_r = np.maximum(np.hypot(delta_r[:, 0], delta_r[:, 1]), 1e-9)
            away_r = delta_r / dist_r[:, None]
            weight = self._anisotropy(away_r[:, None, :], direction)[:, 0]
            mag_r = p.robot_strength * np.exp((self.radius + self.robot_radius - dist_r) / p.range_)
            force += (mag_r * weight)[:, None] * away_r
        # Agents still waiting to start stand still.
        return np.where((t >= self.start_time)[:, None], force, -self.velocity / p.tau)

    def advance(self, t: float, dt: float, robot: RobotState | None) -> None:
        """Semi-implicit Euler step from ``t`` to ``t + dt`` [s]."""
        velocity = self.velocity + self.forces(t, robot) * dt
        speed = np.hypot(velocity[:, 0], velocity[:, 1])
        cap = self.params.max_speed_factor * self.v0
        velocity *= np.minimum(1.0, cap / np.maximum(speed, 1e-12))[:, None]
        self.velocity = velocity
        self.position = self.position + velocity * dt
        moving = speed > 0.05
        self.heading = np.where(moving, np.arctan2(velocity[:, 1], velocity[:, 0]), self.heading)


def synthesise_crowd(
    *,
    seed: int = 0,
    count: int = 14,
    duration: float = 40.0,
    size: tuple[float, float] = (16.0, 12.0),
    sample_period: float = 0.4,
    dt: float = 0.05,
) -> Tracks:
    """A synthetic crowd of social-force walkers crossing a ``size`` [m] rectangle.

    Walkers enter from the four edges at random times in the first half of ``duration`` [s],
    cross to the opposite edge at 0.8-1.4 m/s, and are sampled every ``sample_period`` [s] (the
    ETH/UCY rate by default). Deterministic for a given ``seed``; this generated the bundled
    ``safety_filter/data/synthetic_crowd.csv``.
    """
    rng = np.random.default_rng(seed)
    width, height = size
    agents = []
    for i in range(count):
        side = i % 4
        a, b = rng.uniform(0.15, 0.85, size=2)
        start, goal = {
            0: ((0.0, a * height), (width, b * height)),
            1: ((width, a * height), (0.0, b * height)),
            2: ((a * width, 0.0), (b * width, height)),
            3: ((a * width, height), (b * width, 0.0)),
        }[side]
        agents.append(
            SocialForceAgent(
                id=i + 1,
                position=start,
                goal=goal,
                desired_speed=float(rng.uniform(0.8, 1.4)),
                start_time=float(rng.uniform(0.0, duration / 2)),
            )
        )
    crowd = SocialForceCrowd(agents)
    every = round(sample_period / dt)
    samples: dict[int | str, list[tuple[float, float, float, float, float, float]]] = {}
    steps = round(duration / dt)
    for k in range(steps + 1):
        t = k * dt
        if k % every == 0:
            for i, agent in enumerate(agents):
                started = t >= agent.start_time
                arrived = (
                    np.hypot(*(crowd.goal[i] - crowd.position[i])) <= crowd.params.goal_tolerance
                )
                if started and not arrived:
                    (x, y), (vx, vy) = crowd.position[i].tolist(), crowd.velocity[i].tolist()
                    samples.setdefault(agent.id, []).append(
                        (t, x, y, vx, vy, float(crowd.heading[i]))
                    )
        crowd.advance(t, dt, None)
    tracks = []
    for track_id, rows in samples.items():
        data = np.round(np.array(rows), 4)
        tracks.append(Track(track_id, data[:, 0], data[:, 1:3], data[:, 3:5], data[:, 5]))
    tracks.sort(key=lambda track: track.start)
    return Tracks(tuple(tracks), f"synthesise_crowd(seed={seed})")


__all__ = ["SocialForceAgent", "SocialForceCrowd", "SocialForceParams", "synthesise_crowd"]
