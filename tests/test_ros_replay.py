"""``safety-filter replay``: bags written with rosbags (sqlite3 and mcap) through the filter."""

import json
import sys

import pytest
from ros_helpers import read_bag, write_approach_bag

from safety_filter.cli import main
from safety_filter.ros.params import NodeParams
from safety_filter.ros.replay import SAFE_CMD_TOPIC, STATE_TOPIC, replay


@pytest.fixture(scope="module", params=["sqlite3", "mcap"])
def replayed(request, tmp_path_factory):
    root = tmp_path_factory.mktemp(request.param)
    bag = write_approach_bag(root / "in", request.param, duration=4.5, people_gap=(4.0, 4.5))
    return bag, root / "out", replay(bag, root / "out")


def test_output_bag_has_the_originals_and_the_safe_command(replayed):
    bag, out, result = replayed
    original, written = read_bag(bag), read_bag(out / "bag")
    for topic, messages in original.items():
        assert [t for t, _ in written[topic]] == [t for t, _ in messages]
    assert (out / "bag" / ("bag.mcap" if bag.joinpath("in.mcap").exists() else "bag.db3")).exists()
    safe = written[SAFE_CMD_TOPIC]
    assert len(safe) == result.metrics["published"] > 80
    assert all(type(m).__msgtype__ == "geometry_msgs/msg/Twist" for _, m in safe)
    assert all(-1e-9 <= m.linear.x <= 0.8 + 1e-9 for _, m in safe)
    assert min(m.linear.x for _, m in safe) < 0.05  # it stopped before the person
    states = [m.data for _, m in written[STATE_TOPIC]]
    assert "free" in states and "constrained" in states
    assert any(s.startswith("stop: people stale") for s in states)


def test_report_and_metrics(replayed):
    out = replayed[1]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["statuses"]["constrained"] > 0 and metrics["not_copied"] == []
    assert metrics["people"]["alice"]["min_margin"] == pytest.approx(metrics["min_margin"])
    report = (out / "report.md").read_text()
    assert "| constrained |" in report and "| alice |" in report
    assert (out / "replay.png").stat().st_size > 10_000


def test_stale_people_stop_within_the_timeout(replayed):
    """People stop at 4.0 s (last at 3.9 s): the stop comes once they are source_timeout old."""
    _, _, result = replayed
    stale = [e for e in result.episodes if e["reason"].startswith("people stale")]
    assert len(stale) == 1
    timeout, period = NodeParams().source_timeout, NodeParams().period
    assert 3.902 + timeout < stale[0]["start"] <= 3.902 + timeout + period + 1e-9


def test_stamped_commands_give_stamped_output(tmp_path):
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=1.0, stamped=True)
    replay(bag, tmp_path / "out")
    safe = read_bag(tmp_path / "out" / "bag")[SAFE_CMD_TOPIC]
    assert {type(m).__msgtype__ for _, m in safe} == {"geometry_msgs/msg/TwistStamped"}
    assert safe[-1][1].header.frame_id == "base_link"
    assert max(m.twist.linear.x for _, m in safe) == pytest.approx(0.8)


def test_planner_silence_brings_a_stop(tmp_path):
    """Commands end at 0.95 s, the bag at 1.5 s (/chatter): silent once source_timeout passed."""
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=1.0)
    result = replay(bag, tmp_path / "out")
    silent = [row for row in result.ticks if row[4].startswith("planner silent")]
    assert silent and silent[0][0] == pytest.approx(0.95 + 0.5, abs=0.051)
    assert silent[-1][2] < silent[0][2] <= 0.8  # decelerating


def test_cli_json_and_topics(tmp_path, capsys):
    bag = write_approach_bag(tmp_path / "in", "sqlite3", duration=1.0)
    code = main(
        [
            "replay",
            str(bag),
            "--out",
            str(tmp_path / "out"),
            "--json",
            "--cmd-topic",
            "cmd_vel_nav",
            "--people-topic",
            "/people",
            "--odom-topic",
            "odom",
        ]
    )
    assert code == 0
    metrics = json.loads(capsys.readouterr().out)
    assert (
        metrics["storage"] == "sqlite3" and metrics["ticks"] == 31
    )  # 0 to 1.5 s (the last /chatter)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--cmd-topic", "/nope"], "--cmd-topic: no topic /nope in the bag"),
        (["--odom-topic", "/people"], "--odom-topic: /people carries people_msgs/msg/People"),
    ],
)
def test_cli_errors_are_one_line(tmp_path, capsys, extra, message):
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=0.5)
    assert main(["replay", str(bag), "--out", str(tmp_path / "out"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_refuses_a_missing_bag_and_an_existing_output(tmp_path, capsys):
    assert main(["replay", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "BAG: " in capsys.readouterr().err
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=0.5)
    (tmp_path / "o" / "bag").mkdir(parents=True)
    assert main(["replay", str(bag), "--out", str(tmp_path / "o")]) == 2
    assert "--out: " in capsys.readouterr().err


def test_odometry_in_another_frame_is_refused(tmp_path):
    """Odometry outside odom_frame_id stops the robot with the reason."""
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=1.0)
    result = replay(bag, tmp_path / "out", NodeParams(odom_frame_id="map"))
    reasons = {e["reason"] for e in result.episodes}
    assert any("odometry in frame 'odom', expected odom_frame_id 'map'" in r for r in reasons)


def test_params_yaml_is_used(tmp_path):
    yaml_file = tmp_path / "p.yaml"
    yaml_file.write_text("safety_filter:\n  ros__parameters:\n    rate: 10.0\n    robot: go1\n")
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=1.0)
    code = main(["replay", str(bag), "--out", str(tmp_path / "out"), "--params", str(yaml_file)])
    assert code == 0
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["ticks"] == 16 and metrics["robot"] == "go1"


def test_cli_without_rosbags_is_one_line(tmp_path, capsys, monkeypatch):
    bag = write_approach_bag(tmp_path / "in", "mcap", duration=0.5)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    assert main(["replay", str(bag), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "rosbags is required for reading and writing bags" in err and err.count("\n") == 1
