"""The ROS node's logic without ROS: parameters, message conversion, timing rules, outputs."""

import importlib.util
import math
import re
import sys
from importlib import resources
from itertools import pairwise
from pathlib import Path

import pytest
from ros_helpers import odometry, people, person, twist

from safety_filter import Command
from safety_filter.cli import main
from safety_filter.exceptions import ConfigError, InvalidInputError
from safety_filter.ros import convert
from safety_filter.ros.core import NodeCore
from safety_filter.ros.outputs import diagnostic_values, zone_rings
from safety_filter.ros.params import NodeParams

EXAMPLE = resources.files("safety_filter.ros").joinpath("config", "safety_filter.yaml")


# --- parameters ------------------------------------------------------------------------------
def test_example_yaml_loads_with_nav2_names():
    params = NodeParams.from_yaml(EXAMPLE)
    assert params.cmd_vel_in_topic == "cmd_vel_nav" and params.cmd_vel_out_topic == "cmd_vel"
    assert params.filter_config().dt == pytest.approx(1 / params.rate)


def test_readme_shows_the_shipped_example():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    block = readme.split("```yaml\n", 1)[1].split("```", 1)[0]
    shipped = EXAMPLE.read_text()
    assert block in shipped and block.startswith("safety_filter:\n")


def test_yaml_accepts_the_wildcard_section_and_ints(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("/**:\n  ros__parameters:\n    rate: 10\n    source_timeout: 1\n")
    params = NodeParams.from_yaml(path)
    assert params.rate == 10.0 and isinstance(params.rate, float)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("safety_filter:\n  ros__parameters:\n    ratee: 10\n", "unknown parameter(s) ['ratee']"),
        ("safety_filter:\n  ros__parameters:\n    rate: -1\n", "parameter rate: must be finite"),
        (
            "safety_filter:\n  ros__parameters:\n    rate: fast\n",
            "parameter rate: expected a number",
        ),
        (
            "safety_filter:\n  ros__parameters:\n    enable_stamped_cmd_vel: 1\n",
            "parameter enable_stamped_cmd_vel: expected true or false",
        ),
        ("other:\n  ros__parameters: {}\n", "no 'safety_filter: ros__parameters:' section"),
        ("[1, 2", "cannot read"),
    ],
)
def test_bad_parameter_files_name_the_parameter(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(message)):
        NodeParams.from_yaml(path)


def test_cli_ros_reports_a_bad_file_in_one_line(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text("safety_filter:\n  ros__parameters:\n    robot: 3\n")
    assert main(["ros", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == "safety-filter ros: error: parameter robot: expected a non-empty string\n"


def test_robot_toml_path(tmp_path):
    toml = tmp_path / "r.toml"
    toml.write_text('[robot]\nbase = "go1"\nt1 = 0.2\n')
    config = NodeParams(robot=str(toml)).filter_config()
    assert config.profile.kinematics == "holonomic" and config.profile.t1 == 0.2


# --- conversion ------------------------------------------------------------------------------
def test_odometry_twist_is_rotated_into_the_odom_frame():
    state = convert.robot_state(odometry(1.0, 2.0, yaw=math.pi / 2, vx=0.5, wz=0.1))
    assert state.position == (1.0, 2.0) and state.yaw == pytest.approx(math.pi / 2)
    assert state.velocity == pytest.approx((0.0, 0.5)) and state.yaw_rate == 0.1


def test_people_tags_and_transform():
    message = people(
        [
            person(
                "ann",
                1.0,
                0.0,
                vx=1.0,
                tags={
                    "height": "1.62",
                    "age": "30",
                    "gender": "Female",
                    "engaged": "true",
                    "heading": "0.5",
                    "other": "x",
                },
            ),
            person("", 2.0, 1.0),
        ]
    )
    ann, anon = convert.people_of(message, (10.0, 0.0, math.pi / 2))
    assert ann.id == "ann" and ann.engaged and ann.gender == "female"
    assert ann.height_cm == pytest.approx(162.0) and ann.age == 30.0
    assert ann.position == pytest.approx((10.0, 1.0)) and ann.velocity == pytest.approx((0, 1))
    assert ann.heading == pytest.approx(0.5 + math.pi / 2)
    assert anon.id == "#1" and anon.position == pytest.approx((9.0, 2.0)) and not anon.engaged


@pytest.mark.parametrize(
    ("tags", "field"),
    [
        ({"age": "old"}, "tag age"),
        ({"engaged": "maybe"}, "tag engaged"),
        ({"gender": "x"}, "Person.gender"),
        ({"height": "nan"}, "tag height"),
    ],
)
def test_bad_tags_are_named(tags, field):
    with pytest.raises(InvalidInputError, match=field):
        convert.people_of(people([person("bob", 1.0, 0.0, tags=tags)]))


def test_mismatched_tag_lists():
    entry = person("bob", 1.0, 0.0, tags={"age": "3"})
    entry.tags = []
    with pytest.raises(InvalidInputError, match="1 tagnames but 0 tags"):
        convert.people_of(people([entry]))


def test_twist_round_trip():
    command = convert.command_of(twist(0.3, 0.0, -0.2), stamped=False)
    out = twist()
    convert.fill_twist(out, command)
    assert (out.linear.x, out.angular.z) == (0.3, -0.2)


# --- timing rules ----------------------------------------------------------------------------
@pytest.fixture
def core():
    return NodeCore(NodeParams(source_timeout=0.5, stop_pub_timeout=1.0, rate=20.0))


def feed(core, now, *, cmd=0.5, odom=True, tracks=True, frame="odom"):
    if cmd is not None:
        core.on_command_message(twist(cmd), now)
    if odom:
        core.on_odometry_message(odometry(vx=0.5), now)
    if tracks:
        core.on_people_message(people([person("p", 30.0, 0.0)], frame=frame), now)


def run(core, start, stop, **inputs):
    """Tick at 20 Hz from start to stop [s], feeding the inputs each tick; the outputs."""
    outs = []
    for k in range(round((stop - start) * 20)):
        now = start + k / 20
        feed(core, now, **inputs)
        outs.append((now, core.tick(now)))
    return outs


def test_nothing_is_published_before_the_planner_speaks(core):
    out = core.tick(0.0)
    assert out.command is None and out.reason == "planner: no command received yet"


def test_free_driving_passes_the_command(core):
    outs = run(core, 0.0, 1.0)
    assert all(o.status == "free" for _, o in outs) and outs[-1][1].command.vx == 0.5


@pytest.mark.parametrize(
    ("source", "reason"), [("odom", "odometry stale"), ("tracks", "people stale")]
)
def test_a_stale_source_stops_within_source_timeout(core, source, reason):
    run(core, 0.0, 1.0)
    outs = run(core, 1.0, 3.0, **{source: False})
    stale = [t for t, o in outs if o.reason.startswith(reason)]
    assert stale[0] == pytest.approx(0.95 + 0.5 + 0.05)  # first tick past the timeout
    stops = [o for t, o in outs if t >= stale[0]]
    assert all(o.status == "stop" for o in stops)
    speeds = [o.command.vx for o in stops]
    assert all(b <= a + 1e-12 for a, b in pairwise(speeds))  # braking
    assert abs(speeds[-1]) < 1e-9
    assert run(core, 3.0, 3.2)[-1][1].status == "free"  # recovers when the source returns


def test_missing_source_is_named(core):
    core.on_command_message(twist(0.5), 0.0)
    core.on_odometry_message(odometry(), 0.0)
    assert core.tick(0.05).reason == "people: none received on people"


def test_planner_silence_zero_then_nothing(core):
    run(core, 0.0, 1.0)
    outs = run(core, 1.0, 6.0, cmd=None)
    silent = [(t, o) for t, o in outs if o.reason.startswith("planner silent")]
    assert silent[0][0] == pytest.approx(1.5)  # last command at 0.95 s, timeout 0.5 s
    published = [(t, o) for t, o in silent if o.command is not None]
    zero = next(t for t, o in published if o.command == Command.zero())
    last = published[-1][0]
    assert last - zero == pytest.approx(1.0, abs=0.051)  # zero for stop_pub_timeout
    assert all(o.command is None for t, o in silent if t > last)
    assert all(o.status == "stop" for _, o in silent)
    assert run(core, 6.0, 6.1)[-1][1].command.vx > 0  # the planner speaks again


def test_people_in_another_frame_need_a_transform(core):
    run(core, 0.0, 0.2)
    core.on_people_message(people([person("p", 1.0, 0.0)], frame="camera"), 0.2)
    out = core.tick(0.25)
    assert out.status == "stop"
    assert "people in frame 'camera', odometry in 'odom'" in out.reason and "refused" in out.reason
    seen = []

    def lookup(frame, stamp):
        seen.append(frame)
        return (29.0, 0.0, 0.0)

    core.on_people_message(people([person("p", 1.0, 0.0)], frame="camera"), 0.3, lookup)
    assert core.tick(0.3).status == "free" and seen == ["camera"]
    assert core.people[0].position == (30.0, 0.0)
    core.on_people_message(people([person("p", 1.0, 0.0)], frame="camera"), 0.35, lambda f, s: None)
    assert core.tick(0.35).reason == "people: no transform from 'camera' to 'odom'"


def test_odometry_frames_are_checked(core):
    core.on_command_message(twist(0.5), 0.0)
    core.on_people_message(people([]), 0.0)
    core.on_odometry_message(odometry(child="base_footprint"), 0.0)
    assert (
        "child frame 'base_footprint', expected base_frame_id 'base_link'" in core.tick(0.05).reason
    )


def test_a_non_finite_command_stops(core):
    run(core, 0.0, 0.5)
    core.on_command_message(twist(math.nan), 0.5)
    out = core.tick(0.5)
    assert out.status == "stop" and out.reason.startswith("planner: Command.vx")


# --- outputs ---------------------------------------------------------------------------------
def test_diagnostics_and_rings_near_a_person():
    core = NodeCore(NodeParams())
    core.on_command_message(twist(0.5), 0.0)
    core.on_odometry_message(odometry(vx=0.5), 0.0)
    core.on_people_message(people([person("p", 2.5, 0.0)]), 0.0)
    out = core.tick(0.05)
    level, text, values = diagnostic_values(out)
    values = dict(values)
    assert level == (1 if out.status == "constrained" else 0) and text == out.state_text
    assert values["closest_person"] == "p" and float(values["closest_distance"]) == 2.5
    assert float(values["smallest_margin"]) < 2.5 and float(values["tick_time"]) > 0
    assert float(values["closest_d_safety"]) > 0.45
    rings = zone_rings(out, core.people, core.filter.params.phi)
    assert [r.zone for r in rings] == ["safety", "physical_interaction", "near_social"]
    assert rings[1].radius == pytest.approx(rings[0].radius * core.filter.params.phi)
    assert float(values["closest_d_safety"]) == pytest.approx(rings[0].radius, abs=1e-3)


def test_diagnostics_of_a_stale_stop():
    core = NodeCore(NodeParams())
    core.on_command_message(twist(0.5), 0.0)
    level, text, values = diagnostic_values(core.tick(0.05))
    assert level == 2 and text.startswith("stop: odometry: none received")
    assert dict(values)["closest_person"] == ""


# --- the rclpy layer's missing dependencies --------------------------------------------------
def test_cli_ros_without_rclpy_is_one_line(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "rclpy", None)  # import rclpy raises ImportError
    assert main(["ros"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("safety-filter ros: error: rclpy is required for the ROS 2 node")
    assert "safety-filter[ros]" in err and err.count("\n") == 1


def test_cli_ros_without_people_msgs_is_one_line(monkeypatch, capsys):
    if importlib.util.find_spec("rclpy") is None:
        pytest.skip("rclpy is not installed (pip install '.[test]' installs the ROS 2 wheels)")
    monkeypatch.setitem(sys.modules, "people_msgs", None)
    monkeypatch.setitem(sys.modules, "people_msgs.msg", None)
    assert main(["ros"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("safety-filter ros: error: people_msgs is not installed")
    assert err.count("\n") == 1
