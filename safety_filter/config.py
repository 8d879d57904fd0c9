"""Validated settings: robot profiles (Scout Mini, Go1) and the filter configuration, with TOML I/O.

Every field has SI units. Unknown keys are rejected with :class:`ConfigError`. The preset values
and where they come from are documented on :data:`PROFILES`.

TOML: :meth:`FilterConfig.from_toml` / :meth:`FilterConfig.to_toml` (``examples/config.toml``
lists every key with its unit and default) and :meth:`RobotProfile.from_toml` (top-level keys or
a ``[robot]`` table; ``base = "go1"`` starts from a preset and the other keys replace its
values). A robot profile file (``*.toml``) is accepted wherever a robot is, e.g.
``FilterConfig(robot="robot.toml")``.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Literal, cast

import tomli_w

from .arrival import EquilibriumRules
from .exceptions import ConfigError
from .facing import FacingRules
from .groups import GroupRules
from .habituation import HabituationRules
from .proxemics.attention import AttentionRules
from .proxemics.params import PAPER_ROBOT_SIZE, ProxemicParams

Kinematics = Literal["unicycle", "holonomic"]

#: Command axes of each kinematic model, in the order of the QP's decision variables.
AXES: dict[str, tuple[str, ...]] = {"unicycle": ("vx", "wz"), "holonomic": ("vx", "vy", "wz")}
#: What the speed-limit field limits (:attr:`FilterConfig.speed_rule`): the robot's speed
#: ("paper", [G] Eq. 3) or its velocity component towards each person ("closing").
SPEED_RULES: tuple[str, ...] = ("paper", "closing")


def _check_vector(owner: str, name: str, value: Any, size: int, *, positive: bool) -> tuple:
    try:
        items = tuple(float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{owner}.{name}: expected {size} numbers, got {value!r}") from err
    if len(items) != size:
        raise ConfigError(f"{owner}.{name}: expected {size} numbers, got {len(items)}")
    for item in items:
        if not math.isfinite(item) or (positive and item <= 0):
            raise ConfigError(
                f"{owner}.{name}: values must be finite{' and > 0' if positive else ''}"
            )
    return items


def _check_number(owner: str, name: str, value: Any, *, low: float = 0.0, strict: bool = True):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{owner}.{name}: expected a number, got {value!r}")
    bad = value <= low if strict else value < low
    if not math.isfinite(value) or bad:
        raise ConfigError(f"{owner}.{name}: must be finite and {'>' if strict else '>='} {low}")
    return float(value)


def _reject_unknown(cls: type, data: dict) -> None:
    known = {item.name for item in fields(cls)}
    unknown = set(data) - known
    if unknown:
        raise ConfigError(f"unknown {cls.__name__} settings: {sorted(unknown)}")


def _tomllib() -> Any:
    """The standard library's TOML reader (``tomli`` on Python 3.10)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # Python 3.10
        import tomli as tomllib
    return tomllib


def load_toml(path: str | Path) -> dict:
    """The TOML file at ``path`` as a mapping (ConfigError when unreadable)."""
    tomllib = _tomllib()
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"cannot read {path}: {err}") from err


def parse_toml(text: str) -> dict | None:
    """``text`` read as TOML, or None when it is not TOML."""
    tomllib = _tomllib()
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return None


def _without_none(data: dict) -> dict:
    """``data`` without its None values (TOML has no null), recursively."""
    return {
        key: _without_none(value) if isinstance(value, dict) else value
        for key, value in data.items()
        if value is not None
    }


@dataclass(frozen=True)
class RobotProfile:
    """A robot's kinematics and limits. Per-axis tuples follow :data:`AXES` of the kinematics.

    Attributes:
        name: label.
        kinematics: "unicycle" (commands (v, w)) or "holonomic" (commands (vx, vy, w)).
        max_velocity: largest command per axis [m/s, (m/s,) rad/s].
        min_velocity: smallest command per axis (negative: reverse) [m/s, (m/s,) rad/s].
        max_acceleration: normal acceleration limit per axis [m/s^2, rad/s^2] (smoothing, plan).
        max_jerk: normal jerk limit per axis [m/s^3, rad/s^3].
        emergency_deceleration: deceleration of the emergency stop per axis [m/s^2, rad/s^2];
            the braking constraint assumes exactly these (and the emergency jerk).
        emergency_jerk: jerk of the emergency stop per axis [m/s^3, rad/s^3].
        footprint: body (length, width) [m], a rectangle aligned with the body x axis.
        reference_offset: how far the reference point (the position RobotState reports, the
            sensor origin) lies ahead of the footprint's centre [m].
        robot_size: sensor origin to the leading edge [m] (the paper's term of Eq. 1).
        t1: system reaction time [s] (paper 0.15): time from a measurement to the robot
            reacting, at least one control period plus the platform's latency.
        t2: time for the robot to stop [s] (paper 1.0), used in the human term of Eq. 1.
        turn_rotation_limit: largest heading change [rad] the robot may make while stopping
            near people; it bounds the yaw rate there (see ``near_yaw_rate``).
    """

    name: str
    kinematics: Kinematics
    max_velocity: tuple[float, ...]
    min_velocity: tuple[float, ...]
    max_acceleration: tuple[float, ...]
    max_jerk: tuple[float, ...]
    emergency_deceleration: tuple[float, ...]
    emergency_jerk: tuple[float, ...]
    footprint: tuple[float, float]
    reference_offset: float
    robot_size: float
    t1: float = 0.15
    t2: float = 1.0
    turn_rotation_limit: float = math.pi / 4

    def __post_init__(self) -> None:
        owner = "RobotProfile"
        if self.kinematics not in AXES:
            raise ConfigError(f"{owner}.kinematics: expected one of {sorted(AXES)}")
        size = len(AXES[self.kinematics])
        set_ = object.__setattr__
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            set_(self, name, _check_vector(owner, name, getattr(self, name), size, positive=True))
        for name in ("emergency_deceleration", "emergency_jerk"):
            set_(self, name, _check_vector(owner, name, getattr(self, name), size, positive=True))
        set_(
            self,
            "min_velocity",
            _check_vector(owner, "min_velocity", self.min_velocity, size, positive=False),
        )
        if any(lo > 0 for lo in self.min_velocity):
            raise ConfigError(
                f"{owner}.min_velocity: must be <= 0 (standing still is always allowed)"
            )
        set_(self, "footprint", _check_vector(owner, "footprint", self.footprint, 2, positive=True))
        set_(
            self,
            "reference_offset",
            _check_number(owner, "reference_offset", self.reference_offset, low=-math.inf),
        )
        for name in ("robot_size", "t1", "t2"):
            set_(
                self,
                name,
                _check_number(owner, name, getattr(self, name), low=0.0, strict=name == "t1"),
            )
        limit = _check_number(owner, "turn_rotation_limit", self.turn_rotation_limit)
        if limit >= math.pi / 2:
            raise ConfigError(f"{owner}.turn_rotation_limit: must lie in (0, pi/2) [rad]")
        set_(self, "turn_rotation_limit", limit)
        for normal, emergency, label in (
            (self.max_acceleration, self.emergency_deceleration, "acceleration"),
            (self.max_jerk, self.emergency_jerk, "jerk"),
        ):
            if any(n > e for n, e in zip(normal, emergency, strict=True)):
                raise ConfigError(
                    f"{owner}: the normal {label} limit exceeds the emergency one on some axis; "
                    "the emergency stop must be at least as strong as normal driving"
                )

    # --- derived quantities (SI) -------------------------------------------------------------
    @cached_property
    def axes(self) -> tuple[str, ...]:
        """Command axes, e.g. ("vx", "wz")."""
        return AXES[self.kinematics]

    @cached_property
    def nu(self) -> int:
        """Number of command axes."""
        return len(self.axes)

    @cached_property
    def translational_axes(self) -> tuple[int, ...]:
        """Indices of the translational axes."""
        return (0,) if self.kinematics == "unicycle" else (0, 1)

    @cached_property
    def brake_deceleration(self) -> float:
        """Translational emergency deceleration the braking bound uses [m/s^2] (weakest axis)."""
        return min(self.emergency_deceleration[i] for i in self.translational_axes)

    @cached_property
    def brake_jerk(self) -> float:
        """Translational emergency jerk the braking bound uses [m/s^3] (weakest axis)."""
        return min(self.emergency_jerk[i] for i in self.translational_axes)

    @cached_property
    def max_speed(self) -> float:
        """Largest translational speed [m/s]."""
        return math.hypot(
            *(max(self.max_velocity[i], -self.min_velocity[i]) for i in self.translational_axes)
        )

    @cached_property
    def footprint_corners(self) -> tuple[tuple[float, float], ...]:
        """The footprint's corners relative to the reference point, body frame [m]."""
        half_l, half_w = self.footprint[0] / 2, self.footprint[1] / 2
        back = -self.reference_offset
        return tuple((back + sx * half_l, sy * half_w) for sx in (1, -1) for sy in (1, -1))

    @cached_property
    def footprint_radius(self) -> float:
        """Farthest footprint corner from the reference point [m]."""
        return max(math.hypot(x, y) for x, y in self.footprint_corners)

    @cached_property
    def max_yaw_rate(self) -> float:
        """Largest |yaw rate| [rad/s]."""
        return max(self.max_velocity[-1], -self.min_velocity[-1])

    @cached_property
    def near_yaw_rate(self) -> float:
        """Largest yaw rate near people [rad/s]: its emergency stop turns at most
        ``turn_rotation_limit`` (reaction time included)."""
        from .stopping import max_approach_speed

        yaw = self.nu - 1
        rate = max_approach_speed(
            self.turn_rotation_limit,
            decel=self.emergency_deceleration[yaw],
            jerk=self.emergency_jerk[yaw],
            reaction_time=self.t1,
        )
        return float(min(rate, self.max_velocity[yaw], -self.min_velocity[yaw]))

    # --- I/O ---------------------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str) -> RobotProfile:
        """The preset profile ``name`` ("scout_mini" or "go1")."""
        if name not in PROFILES:
            raise ConfigError(f"unknown robot {name!r}; expected one of {sorted(PROFILES)}")
        return PROFILES[name]

    @classmethod
    def load(cls, robot: str | Path) -> RobotProfile:
        """The preset named ``robot``, or the profile in the TOML file ``robot`` (``*.toml``)."""
        if str(robot).endswith(".toml"):
            return cls.from_toml(robot)
        if not isinstance(robot, str) or robot not in PROFILES:
            raise ConfigError(
                f"unknown robot {str(robot)!r}; expected one of {sorted(PROFILES)} "
                "or a robot profile file ending in .toml"
            )
        return PROFILES[robot]

    @classmethod
    def from_dict(cls, data: dict) -> RobotProfile:
        """A profile from a mapping; ``base = "<preset>"`` starts from a preset and the other
        keys replace its values, else every key without a default must be given."""
        data = dict(data)
        base = data.pop("base", None)
        _reject_unknown(cls, data)
        if base is not None:
            return replace(cls.preset(base), **data)
        required = [item.name for item in fields(cls) if item.default is MISSING]
        missing = [name for name in required if name not in data]
        if missing:
            label = f" {data['name']!r}" if "name" in data else ""
            raise ConfigError(
                f"robot profile{label}: missing keys {missing}; give them, or start from a "
                f"preset with base = one of {sorted(PROFILES)}"
            )
        return cls(**data)

    @classmethod
    def from_toml(cls, path: str | Path) -> RobotProfile:
        """Read a profile from a TOML file (top-level keys or a [robot] table)."""
        data = load_toml(path)
        robot = data.get("robot", data)
        if not isinstance(robot, dict):
            raise ConfigError(f"{path}: robot must be a table of RobotProfile keys")
        try:
            return cls.from_dict(robot)
        except ConfigError as err:
            raise ConfigError(f"{path}: {err}") from None

    def to_dict(self) -> dict:
        """The profile as a plain mapping (tuples as lists)."""
        return {key: list(v) if isinstance(v, tuple) else v for key, v in asdict(self).items()}


#: Preset profiles. Sources: robot_size, t1, t2 from the paper (Spurny et al. 2025, Eq. 1 and
#: section 4); hardware speeds from docs/protocols.md (Scout Mini ugv_sdk: 3.0 m/s, 2.52 rad/s;
#: Go1 trot gait: vx -1.1..1.5, vy +-1.0, yaw +-4.0), here reduced to deployment limits; body
#: sizes from the manufacturers' data sheets (Scout Mini 612 x 580 mm, Go1 645 x 280 mm).
#: Accelerations, jerks and emergency limits are conservative engineering values (wheel-ground
#: friction ~0.5 g allows ~5 m/s^2; quadruped trot braking ~3 m/s^2): replace them with the values
#: measured on the deployed robot.
PROFILES: dict[str, RobotProfile] = {
    "scout_mini": RobotProfile(
        name="scout_mini",
        kinematics="unicycle",
        max_velocity=(1.5, 2.0),
        min_velocity=(-1.0, -2.0),
        max_acceleration=(1.0, 2.0),
        max_jerk=(4.0, 8.0),
        emergency_deceleration=(2.5, 5.0),
        emergency_jerk=(15.0, 30.0),
        footprint=(0.612, 0.580),
        reference_offset=0.306 - PAPER_ROBOT_SIZE["scout_mini"],
        robot_size=PAPER_ROBOT_SIZE["scout_mini"],
    ),
    "go1": RobotProfile(
        name="go1",
        kinematics="holonomic",
        max_velocity=(1.5, 0.6, 2.0),
        min_velocity=(-1.0, -0.6, -2.0),
        max_acceleration=(1.5, 1.0, 3.0),
        max_jerk=(6.0, 4.0, 12.0),
        emergency_deceleration=(3.0, 2.0, 6.0),
        emergency_jerk=(20.0, 15.0, 40.0),
        footprint=(0.645, 0.280),
        reference_offset=0.3225 - PAPER_ROBOT_SIZE["go1"],
        robot_size=PAPER_ROBOT_SIZE["go1"],
    ),
}


@dataclass(frozen=True)
class Weights:
    """Cost weights of the QP (dimensionless multipliers of squared SI quantities).

    The defaults make turning and sideways deviations cost more than forward-speed deviations,
    so the filter slows down rather than swerves.

    Attributes:
        track_speed: forward speed tracking [1/(m/s)^2].
        track_lateral: sideways speed tracking (holonomic) [1/(m/s)^2].
        track_turn: yaw-rate tracking [1/(rad/s)^2].
        smooth_speed: change of the translational commands between plan steps [1/(m/s)^2].
        smooth_turn: change of the yaw-rate command between plan steps [1/(rad/s)^2].
        speed_cap: L1 penalty on the speed-cap slack [1/(m/s)] (well above tracking).
        comfort: L1 penalty on the comfort-zone slack [1/m].
        slack_quadratic: small quadratic penalty on every slack (keeps the Hessian definite).
    """

    track_speed: float = 1.0
    track_lateral: float = 3.0
    track_turn: float = 1.0
    smooth_speed: float = 0.2
    smooth_turn: float = 0.05
    speed_cap: float = 20.0
    comfort: float = 0.5
    slack_quadratic: float = 0.1

    def __post_init__(self) -> None:
        for item in fields(self):
            value = _check_number("Weights", item.name, getattr(self, item.name), strict=False)
            object.__setattr__(self, item.name, value)
        if min(self.track_speed, self.track_lateral, self.track_turn, self.slack_quadratic) <= 0:
            raise ConfigError("Weights: tracking and slack_quadratic weights must be > 0")


@dataclass(frozen=True)
class FilterConfig:
    """Settings of :class:`~safety_filter.filter.SafetyFilter`.

    Attributes:
        robot: preset name ("scout_mini", "go1"), a robot profile TOML file (``*.toml``, see
            :meth:`RobotProfile.from_toml`) or a :class:`RobotProfile`.
        dt: control period [s].
        horizon: number of plan steps N (of dt each).
        blocks: lengths [steps] of the plan's piecewise-constant command blocks (move
            blocking), summing to ``horizon``, the first one 1 (u_0 is the command sent now);
            None = 1, 2, 3, 6, ... (the last shortened), e.g. (1, 2, 3, 6, 8) for N = 20.
        max_people: number of people K considered (nearest first).
        solver: backend name (see :func:`safety_filter.solvers.available_solvers`).
        proxemics: proxemic model settings; None = the paper preset for the robot.
        weights: cost weights.
        time_limit: largest wall-clock solve time per tick [s] for real-time use; a later
            answer is discarded and the tick is a "late" stop. None (or inf, as TOML writes
            it) = no wall-clock limit: only the solver's iteration budget bounds a solve, so
            results cannot depend on machine load (simulation and verification use this).
        allow_reverse: let the output's vx oppose the nominal's (default False: vx is never
            negative unless the nominal's is, never positive when the nominal reverses; a robot
            whose sensors face forward does not back into what it cannot see; sideways and yaw
            are free, a side-step or a turn away is an evasive move). The one exception is the
            equilibrium rule's back-off from the engaged person (``equilibrium``), at most
            ``EquilibriumRules.back_off_speed``.
        perception_latency: age of the people tracks when they reach the filter [s]; every
            person is predicted forward by it (constant velocity) before any geometric test.
        personalization: optional file of rubber-sheet coefficient rows for the engaged person.
        track_hold: how long [s] a person who vanished from the input is still considered,
            predicted with constant velocity (:mod:`~safety_filter.tracks`); None = the
            robot's t1 + t2; 0 = no hold.
        native: the per-tick casadi functions as compiled C (:mod:`~safety_filter.native`):
            "auto" (when a C compiler exists; compiled once per configuration and machine,
            then cached), "off" (casadi's virtual machine), "require" (error if impossible).
        habituation: rules of the habituation memory (:mod:`~safety_filter.habituation`):
            repeated calm encounters with a person relax their comfort terms (speed-field dip,
            comfort boundary; never the safety distance). None (default) = off: it relaxes
            comfort, so a deployment turns it on knowingly. It needs the tick time ``t``.
        habituation_path: the JSON file the memory is kept in across runs (None: this
            process only); loaded on construction, rewritten after every encounter.
        groups: rules of the group detection (:mod:`~safety_filter.groups`): the robot never
            drives through a conversational group's o-space or between the members of a
            walking group (hard rows, :mod:`~safety_filter.constraints.group_space`), also
            when the group holds the engaged person (approached as a unit). None = off.
        max_groups: group slots G of the QP (the nearest groups first).
        attention: rules for people who have not seen the robot
            (:mod:`~safety_filter.proxemics.attention`): facing away from it, their comfort
            boundary reaches further and their speed cap is lower. None = off.
        speed_rule: what each person's speed-limit field (Eq. 3) limits: "paper" the robot's
            speed, |v| <= the minimum over people (:mod:`~safety_filter.constraints.speed_cap`);
            "closing" the robot's velocity component towards each person, v . n_i <= f_i
            (:mod:`~safety_filter.constraints.closing_speed`; docs/filter.md section 13).
        equilibrium: rules for the robot in front of the engaged person
            (:class:`~safety_filter.arrival.EquilibriumRules`): it settles within a deadband of
            their comfortable distance, backs off (slowly, a bounded distance: the one reversal
            against the nominal's direction it makes) when they come closer, and approaches
            again after a dwell when they step back. None = the arrival hold (docs/filter.md
            section 11): it holds at the reached target and never backs off.
        facing: rules for the robot at an engaged group's boundary
            (:class:`~safety_filter.facing.FacingRules`): at rest there, it turns in place to
            face the group's o-space centre (Kendon's F-formation; docs/filter.md section 11).
            Needs ``groups``. None = off: the heading is the one the nominal leaves.
        blas_threads: threads of the process's BLAS pools, set process-wide when the filter is
            built (:mod:`~safety_filter.threads`): 1 (default), since more make none of the
            filter's small products faster and their waking stalls ticks by milliseconds on a
            2-core computer; 0 leaves the process's setting as it is.
    """

    robot: str | RobotProfile = "scout_mini"
    dt: float = 0.05
    horizon: int = 20
    blocks: tuple[int, ...] | None = None
    max_people: int = 20
    solver: str = "daqp"
    proxemics: ProxemicParams | None = None
    weights: Weights = field(default_factory=Weights)
    time_limit: float | None = 0.02
    personalization: str | None = None
    track_hold: float | None = None
    native: str = "auto"
    allow_reverse: bool = False
    perception_latency: float = 0.0
    habituation: HabituationRules | None = None
    habituation_path: str | None = None
    groups: GroupRules | None = field(default_factory=GroupRules)
    max_groups: int = 4
    attention: AttentionRules | None = field(default_factory=AttentionRules)
    speed_rule: str = "paper"
    equilibrium: EquilibriumRules | None = field(default_factory=EquilibriumRules)
    facing: FacingRules | None = field(default_factory=FacingRules)
    blas_threads: int = 1

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if isinstance(self.robot, (str, os.PathLike)):
            set_(self, "robot", RobotProfile.load(self.robot))
        elif not isinstance(self.robot, RobotProfile):
            raise ConfigError(
                "FilterConfig.robot: expected a preset name, a .toml file or a RobotProfile, "
                f"got {self.robot!r}"
            )
        set_(self, "dt", _check_number("FilterConfig", "dt", self.dt))
        integers = (
            ("horizon", 1, 200),
            ("max_people", 1, 500),
            ("max_groups", 1, 50),
            ("blas_threads", 0, 1024),
        )
        for name, low, high in integers:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ConfigError(f"FilterConfig.{name}: expected an integer in [{low}, {high}]")
        if self.blocks is None:
            from .constraints.base import default_blocks

            set_(self, "blocks", default_blocks(self.horizon))
        else:
            try:
                blocks = tuple(int(b) for b in self.blocks)
            except (TypeError, ValueError) as err:
                raise ConfigError("FilterConfig.blocks: expected a list of step counts") from err
            if sum(blocks) != self.horizon or min(blocks) < 1 or blocks[0] != 1:
                raise ConfigError(
                    "FilterConfig.blocks: positive step counts summing to horizon, the first 1"
                )
            set_(self, "blocks", blocks)
        from .native import MODES

        if self.native not in MODES:
            raise ConfigError(f"FilterConfig.native: expected one of {MODES}, got {self.native!r}")
        if not isinstance(self.solver, str):
            raise ConfigError(f"FilterConfig.solver: expected a backend name, got {self.solver!r}")
        if self.time_limit is not None and not (
            isinstance(self.time_limit, (int, float)) and self.time_limit == math.inf
        ):
            set_(self, "time_limit", _check_number("FilterConfig", "time_limit", self.time_limit))
        else:
            set_(self, "time_limit", None)
        if not isinstance(self.allow_reverse, bool):
            raise ConfigError(
                f"FilterConfig.allow_reverse: expected a bool, got {self.allow_reverse!r}"
            )
        latency = _check_number(
            "FilterConfig", "perception_latency", self.perception_latency, strict=False
        )
        if latency > 1.0:
            raise ConfigError("FilterConfig.perception_latency: must be at most 1 s")
        set_(self, "perception_latency", latency)
        if self.proxemics is None:
            set_(self, "proxemics", self._default_proxemics(self.profile))
        elif isinstance(self.proxemics, dict):
            set_(self, "proxemics", ProxemicParams().with_(**self.proxemics))
        elif not isinstance(self.proxemics, ProxemicParams):
            raise ConfigError("FilterConfig.proxemics: expected ProxemicParams")
        if isinstance(self.weights, dict):
            _reject_unknown(Weights, self.weights)
            set_(self, "weights", Weights(**self.weights))
        elif not isinstance(self.weights, Weights):
            raise ConfigError("FilterConfig.weights: expected Weights")
        if self.speed_rule not in SPEED_RULES:
            raise ConfigError(
                f"FilterConfig.speed_rule: expected one of {SPEED_RULES}, got {self.speed_rule!r}"
            )
        if self.personalization is not None and not isinstance(self.personalization, str):
            raise ConfigError("FilterConfig.personalization: expected a file path")
        optional_rules = (
            ("groups", GroupRules),
            ("attention", AttentionRules),
            ("equilibrium", EquilibriumRules),
            ("facing", FacingRules),
            ("habituation", HabituationRules),
        )
        for name, rules in optional_rules:  # None (off), the rules, or a TOML table of them
            set_(self, name, _optional_rules(name, getattr(self, name), rules))
        if self.habituation_path is not None and not isinstance(
            self.habituation_path, (str, os.PathLike)
        ):
            raise ConfigError("FilterConfig.habituation_path: expected a file path")
        if self.habituation_path is not None and self.habituation is None:
            raise ConfigError("FilterConfig.habituation_path: set habituation too")
        if self.track_hold is None:
            set_(self, "track_hold", self.profile.t1 + self.profile.t2)
        else:
            hold = _check_number("FilterConfig", "track_hold", self.track_hold, strict=False)
            set_(self, "track_hold", hold)
        if self.profile.t1 < self.dt:
            raise ConfigError("RobotProfile.t1 must be at least one control period dt")

    @staticmethod
    def _default_proxemics(profile: RobotProfile) -> ProxemicParams:
        return ProxemicParams(robot_size=profile.robot_size, t1=profile.t1, t2=profile.t2)

    @property
    def profile(self) -> RobotProfile:
        """The robot profile."""
        return self.robot  # type: ignore[return-value]

    @classmethod
    def from_dict(cls, data: dict) -> FilterConfig:
        """A configuration from a mapping (as TOML gives it); unknown keys raise ConfigError."""
        data = dict(data)
        _reject_unknown(cls, data)
        robot = data.get("robot", "scout_mini")
        if isinstance(robot, dict):
            data["robot"] = RobotProfile.from_dict(robot)
        if isinstance(data.get("weights"), dict):
            _reject_unknown(Weights, data["weights"])
            data["weights"] = Weights(**data["weights"])
        if isinstance(data.get("proxemics"), dict):
            data["proxemics"] = ProxemicParams().with_(**data["proxemics"])
        for optional in ("groups", "attention", "equilibrium", "facing"):  # TOML: false = off
            if data.get(optional) is False:
                data[optional] = None
        return cls(**data)

    @classmethod
    def from_toml(cls, path: str | Path) -> FilterConfig:
        """Read a configuration written by :meth:`to_toml` or by hand (see
        ``examples/config.toml``); a ``robot = "file.toml"`` is relative to this file."""
        data = load_toml(path)
        robot = data.get("robot")
        if isinstance(robot, str) and robot.endswith(".toml"):
            data["robot"] = str(Path(path).parent / robot)
        try:
            return cls.from_dict(data)
        except ConfigError as err:
            raise ConfigError(f"{path}: {err}") from None

    def to_toml(self, path: str | Path | None = None) -> str:
        """The configuration as TOML text; written to ``path`` when given."""
        top = {
            "dt": self.dt,
            "horizon": self.horizon,
            "blocks": self.blocks,
            "max_people": self.max_people,
            "solver": self.solver,
            "time_limit": math.inf if self.time_limit is None else self.time_limit,
            "personalization": self.personalization,
            "track_hold": self.track_hold,
            "native": self.native,
            "allow_reverse": self.allow_reverse,
            "perception_latency": self.perception_latency,
            "max_groups": self.max_groups,
            "speed_rule": self.speed_rule,
            "blas_threads": self.blas_threads,
            "habituation_path": None
            if self.habituation_path is None
            else str(self.habituation_path),
        }
        tables = {
            "robot": self.profile.to_dict(),
            "weights": asdict(self.weights),
            "proxemics": asdict(cast(ProxemicParams, self.proxemics)),
            "habituation": None if self.habituation is None else asdict(self.habituation),
            "groups": False if self.groups is None else asdict(self.groups),
            "attention": False if self.attention is None else asdict(self.attention),
            "equilibrium": False if self.equilibrium is None else asdict(self.equilibrium),
            "facing": False if self.facing is None else asdict(self.facing),
        }
        text = tomli_w.dumps(_without_none({**top, **tables}))
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text


def _optional_rules(name: str, value: Any, rules: type) -> Any:
    """``FilterConfig.<name>``: None, an instance of ``rules``, or a mapping of its fields."""
    if isinstance(value, dict):
        _reject_unknown(rules, value)
        return rules(**value)
    if value is not None and not isinstance(value, rules):
        raise ConfigError(f"FilterConfig.{name}: expected {rules.__name__} or None")
    return value


__all__ = ["AXES", "PROFILES", "SPEED_RULES", "FilterConfig", "RobotProfile", "Weights"]
