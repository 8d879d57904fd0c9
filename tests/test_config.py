"""Robot profiles and FilterConfig: presets, validation, TOML round trips."""

from __future__ import annotations

import math
import re
from dataclasses import fields, replace
from pathlib import Path

import pytest

from safety_filter import FilterConfig, RobotProfile
from safety_filter.config import PROFILES, Weights
from safety_filter.exceptions import ConfigError
from safety_filter.proxemics import ProxemicParams


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_presets_are_consistent(name):
    profile = RobotProfile.preset(name)
    assert profile.nu == len(profile.max_velocity) == len(profile.emergency_jerk)
    assert profile.robot_size == {"go1": 0.15, "scout_mini": 0.20}[name]
    assert (profile.t1, profile.t2) == (0.15, 1.0)
    assert all(
        n <= e
        for n, e in zip(profile.max_acceleration, profile.emergency_deceleration, strict=True)
    )
    # The front of the footprint is robot_size ahead of the reference point (paper convention).
    front = max(corner[0] for corner in profile.footprint_corners)
    assert front == pytest.approx(profile.robot_size)
    assert 0 < profile.near_yaw_rate <= profile.max_velocity[-1]


def test_default_config_uses_paper_proxemics_for_the_robot():
    for name in ("scout_mini", "go1"):
        config = FilterConfig(robot=name)
        assert config.proxemics == ProxemicParams.paper(name)
        assert config.profile is RobotProfile.preset(name)
        assert (config.dt, config.horizon, config.max_people) == (0.05, 20, 20)
        assert sum(config.blocks) == config.horizon and config.blocks[0] == 1


@pytest.mark.parametrize(
    "kwargs",
    [
        {"robot": "tank"},
        {"robot": 3},
        {"dt": 0.0},
        {"dt": math.nan},
        {"horizon": 0},
        {"horizon": 2.5},
        {"max_people": True},
        {"blocks": (2, 18)},
        {"blocks": (1, 2)},
        {"time_limit": -1.0},
        {"solver": 3},
        {"blas_threads": -1},
        {"blas_threads": 1.0},
        {"blas_threads": False},
    ],
)
def test_invalid_settings_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        FilterConfig(**kwargs)


def test_unknown_keys_are_rejected():
    with pytest.raises(ConfigError, match="unknown"):
        FilterConfig.from_dict({"robot": "go1", "horizn": 10})
    with pytest.raises(ConfigError, match="unknown"):
        FilterConfig.from_dict({"weights": {"track_sped": 1.0}})
    with pytest.raises(ConfigError, match="unknown"):
        RobotProfile.from_dict({"base": "go1", "max_speeed": 1.0})


def test_profile_validation():
    base = RobotProfile.preset("scout_mini").to_dict()
    for change in (
        {"max_velocity": [1.0]},
        {"max_acceleration": [3.0, 2.0]},  # above the emergency deceleration
        {"min_velocity": [0.1, -1.0]},
        {"turn_rotation_limit": 2.0},
        {"kinematics": "tracked"},
    ):
        with pytest.raises(ConfigError):
            RobotProfile.from_dict({**base, **change})
    with pytest.raises(ConfigError):
        Weights(track_speed=0.0)


def test_toml_round_trip(tmp_path):
    config = FilterConfig(
        robot="go1", horizon=10, max_people=7, weights=Weights(comfort=2.0), blas_threads=0
    )
    path = tmp_path / "filter.toml"
    config.to_toml(path)
    again = FilterConfig.from_toml(path)
    assert again == config
    profile_path = tmp_path / "robot.toml"
    profile_path.write_text('[robot]\nbase = "scout_mini"\nmax_velocity = [1.0, 1.5]\n')
    profile = RobotProfile.from_toml(profile_path)
    assert profile.max_velocity == (1.0, 1.5) and profile.kinematics == "unicycle"


def test_unreadable_toml_is_a_config_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("robot = [")
    with pytest.raises(ConfigError):
        FilterConfig.from_toml(path)
    with pytest.raises(ConfigError):
        FilterConfig.from_toml(tmp_path / "missing.toml")


def test_toml_round_trip_of_names_with_newlines_and_control_characters(tmp_path):
    profile = replace(RobotProfile.preset("scout_mini"), name='scout\nmini\t"1"\\\x01')
    config = FilterConfig(robot=profile, personalization="rows\n.toml")
    path = tmp_path / "filter.toml"
    config.to_toml(path)
    assert FilterConfig.from_toml(path) == config


def test_a_robot_profile_file_is_accepted_wherever_a_robot_is(tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text('[robot]\nbase = "go1"\nname = "my_go1"\nmax_velocity = [1.0, 0.5, 1.5]\n')
    for given in (str(robot), robot):
        config = FilterConfig(robot=given)
        assert config.profile.name == "my_go1" and config.profile.max_velocity == (1.0, 0.5, 1.5)
        assert config.profile.kinematics == "holonomic"
    (tmp_path / "filter.toml").write_text('robot = "robot.toml"\nhorizon = 10\n')
    config = FilterConfig.from_toml(tmp_path / "filter.toml")  # relative to the config file
    assert config.profile.name == "my_go1" and config.horizon == 10
    with pytest.raises(ConfigError, match=r"unknown robot 'tank'.*\.toml"):
        FilterConfig(robot="tank")


def test_a_profile_without_base_names_its_missing_keys(tmp_path):
    path = tmp_path / "hovercraft.toml"
    path.write_text('name = "hovercraft"\nkinematics = "holonomic"\n')
    with pytest.raises(ConfigError) as caught:
        FilterConfig(robot=str(path))
    message = str(caught.value)
    assert "\n" not in message and "hovercraft" in message and "base" in message
    for key in ("max_velocity", "footprint", "robot_size", "emergency_jerk"):
        assert key in message
    assert "kinematics" not in message.split("missing keys")[1]


def test_the_example_configuration_names_every_key_and_gives_the_defaults():
    path = Path(__file__).resolve().parents[1] / "examples" / "config.toml"
    config = FilterConfig.from_toml(path)
    default = FilterConfig()
    for key, value in default.profile.to_dict().items():
        expected = value if isinstance(value, str) else pytest.approx(value, rel=1e-9)
        assert config.profile.to_dict()[key] == expected, key
    assert replace(config, robot=default.profile) == default
    text = path.read_text()
    written = set(re.findall(r"^#? *(\w+) =", text, flags=re.MULTILINE))
    written |= set(re.findall(r"^#? *\[(\w+)\]", text, flags=re.MULTILINE))
    for cls in (FilterConfig, RobotProfile, Weights, ProxemicParams):
        assert {item.name for item in fields(cls)} <= written, cls.__name__
