"""Closed-loop simulation of the safety filter: people, planners, perception, scenarios, metrics.

Quick use::

    from safety_filter.sim import run_scenario, SCENARIOS
    result = run_scenario("approach-standing", robot="scout_mini", seed=0)
    result.metrics.stop_zone            # "physical_interaction"
    result.log.robot_position           # (T, 2) [m]

Building blocks for your own runs: :class:`Simulation` (the loop), people models
(:class:`Standing`, :class:`ConstantVelocity`, :class:`WaypointWalker`, :class:`Replay`,
:class:`SocialForceCrowd`), planners (:class:`GoToGoal`, :class:`WaypointFollower`, or any
``Observation -> Command`` callable), :class:`Perception`, trajectory files
(:func:`read_tracks`, :func:`read_eth_ucy`, :func:`read_csv_tracks`, :func:`write_csv_tracks`),
the run log (:class:`RunLog`, JSON Lines) and :func:`compute_metrics`.
"""

from .kinematics import BaseLimits, SimulatedBase
from .log import LogWriter, PersonTrack, RunLog
from .metrics import MOVING_TOWARDS, STOP_SPEED, Metrics, compute_metrics
from .people import ConstantVelocity, PeopleModel, Replay, Standing, WaypointWalker
from .perception import Perception, PerceptionSettings
from .planners import ENGAGED, GoToGoal, Observation, Planner, WaypointFollower
from .scenarios import (
    ROBOTS,
    SCENARIOS,
    Scenario,
    ScenarioContext,
    ScenarioSetup,
    default_crowd_file,
    make_filter,
    run_scenario,
)
from .simulation import SimResult, SimState, Simulation
from .social_force import SocialForceAgent, SocialForceCrowd, SocialForceParams, synthesise_crowd
from .trajectories import (
    Track,
    Tracks,
    read_csv_tracks,
    read_eth_ucy,
    read_tracks,
    write_csv_tracks,
)

__all__ = [
    "ENGAGED",
    "MOVING_TOWARDS",
    "ROBOTS",
    "SCENARIOS",
    "STOP_SPEED",
    "BaseLimits",
    "ConstantVelocity",
    "GoToGoal",
    "LogWriter",
    "Metrics",
    "Observation",
    "PeopleModel",
    "Perception",
    "PerceptionSettings",
    "PersonTrack",
    "Planner",
    "Replay",
    "RunLog",
    "Scenario",
    "ScenarioContext",
    "ScenarioSetup",
    "SimResult",
    "SimState",
    "SimulatedBase",
    "Simulation",
    "SocialForceAgent",
    "SocialForceCrowd",
    "SocialForceParams",
    "Standing",
    "Track",
    "Tracks",
    "WaypointFollower",
    "WaypointWalker",
    "compute_metrics",
    "default_crowd_file",
    "make_filter",
    "read_csv_tracks",
    "read_eth_ucy",
    "read_tracks",
    "run_scenario",
    "synthesise_crowd",
    "write_csv_tracks",
]
