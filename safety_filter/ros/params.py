"""The node's parameters, from a standard ROS 2 parameter YAML (``<node>: ros__parameters:``).

Nav2's collision-monitor names are kept where the meaning is the same. Times in [s], the rate
in [Hz]. Unknown names and bad values raise :class:`~safety_filter.exceptions.ConfigError`
naming the parameter.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import ConfigError

if TYPE_CHECKING:
    from ..config import FilterConfig

#: The node's name, the YAML's top-level key.
NODE_NAME = "safety_filter"


@dataclass(frozen=True)
class NodeParams:
    """Settings of the ROS 2 node (and of ``safety-filter replay``).

    Attributes:
        cmd_vel_in_topic: nominal command from the planner (Twist or TwistStamped).
        cmd_vel_out_topic: safe command to the base (same type as the input).
        state_topic: std_msgs/String, "free", "constrained" or "stop: <reason>".
        people_topic: people_msgs/People.
        odom_topic: nav_msgs/Odometry.
        diagnostics_topic: diagnostic_msgs/DiagnosticArray.
        markers_topic: visualization_msgs/MarkerArray of each person's zones.
        base_frame_id: the robot's body frame (the odometry's child frame).
        odom_frame_id: the world frame the filter works in (the odometry's frame).
        source_timeout: odometry, people or the planner's command older than this [s] is stale.
        stop_pub_timeout: after the planner fell silent and the robot stopped, zero is
            published for this long [s], then nothing.
        enable_stamped_cmd_vel: TwistStamped instead of Twist, in and out.
        robot: preset name ("scout_mini", "go1") or a robot-profile TOML file.
        solver: QP backend name.
        rate: control rate [Hz] (the filter's period is 1 / rate).
    """

    cmd_vel_in_topic: str = "cmd_vel_nav"
    cmd_vel_out_topic: str = "cmd_vel"
    state_topic: str = "safety_filter_state"
    people_topic: str = "people"
    odom_topic: str = "odom"
    diagnostics_topic: str = "diagnostics"
    markers_topic: str = "safety_filter_zones"
    base_frame_id: str = "base_link"
    odom_frame_id: str = "odom"
    source_timeout: float = 0.5
    stop_pub_timeout: float = 2.0
    enable_stamped_cmd_vel: bool = False
    robot: str = "scout_mini"
    solver: str = "daqp"
    rate: float = 20.0

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if item.type == "str":
                if not isinstance(value, str) or not value:
                    raise ConfigError(f"parameter {item.name}: expected a non-empty string")
            elif item.type == "bool":
                if not isinstance(value, bool):
                    raise ConfigError(f"parameter {item.name}: expected true or false")
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ConfigError(f"parameter {item.name}: expected a number, got {value!r}")
                if not (math.isfinite(value) and value > 0):
                    raise ConfigError(f"parameter {item.name}: must be finite and > 0")
                object.__setattr__(self, item.name, float(value))

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate

    @classmethod
    def from_mapping(cls, data: dict) -> NodeParams:
        """Parameters from a ``ros__parameters`` mapping (unknown names raise ConfigError)."""
        known = {item.name for item in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown parameter(s) {unknown}; known: {sorted(known)}")
        return cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path) -> NodeParams:
        """Read ``<node name>: ros__parameters:`` (or ``/**:``) from a ROS 2 parameter file."""
        import yaml

        try:
            text = Path(path).read_text(encoding="utf-8")
            document = yaml.safe_load(text)
        except (OSError, yaml.YAMLError) as err:
            raise ConfigError(f"--params: cannot read {path}: {err}") from err
        if not isinstance(document, dict):
            raise ConfigError(f"--params: {path} is not a ROS 2 parameter file")
        for key in (NODE_NAME, f"/{NODE_NAME}", "/**"):
            section = document.get(key)
            if isinstance(section, dict) and isinstance(section.get("ros__parameters"), dict):
                return cls.from_mapping(section["ros__parameters"])
        raise ConfigError(f"--params: {path} has no '{NODE_NAME}: ros__parameters:' section")

    def to_mapping(self) -> dict[str, Any]:
        """The parameters as a plain mapping."""
        return asdict(self)

    def filter_config(self) -> FilterConfig:
        """The :class:`~safety_filter.config.FilterConfig` these parameters select."""
        from ..config import FilterConfig, RobotProfile

        robot: Any = self.robot
        if robot.endswith(".toml"):
            robot = RobotProfile.from_toml(robot)
        return FilterConfig(robot=robot, solver=self.solver, dt=self.period)


__all__ = ["NODE_NAME", "NodeParams"]
