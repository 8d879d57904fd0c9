"""``safety-filter run`` through the simulated robots reproduces ``simulate`` (loopback)."""

from __future__ import annotations

import json
import math
import signal
import socket
import subprocess
import sys
import time
import uuid

import numpy as np
import pytest

pytest.importorskip("can")  # scout-mini-sim runs on python-can

from safety_filter.cli import main
from safety_filter.commands.run import PlatformBase, run_on_platform
from safety_filter.sim import run_scenario
from safety_filter.types import Command, RobotState

pytestmark = pytest.mark.usefixtures("no_thread_left")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("platform", "robot"), [("go1-sim", "go1"), ("scout-mini-sim", "scout_mini")]
)
def test_run_through_simulated_robot_matches_simulate(platform, robot):
    duration = 2.5
    result, base = run_on_platform("approach-standing", platform, duration=duration)
    reference = run_scenario("approach-standing", robot=robot, duration=duration)
    ran, expected = result.log.robot_position, reference.log.robot_position
    assert len(ran) == len(expected)
    # the robot's own odometry follows the simulated base within a few centimetres
    assert np.abs(ran - expected).max() < 0.1
    assert ran[-1, 0] > 1.0  # it did move towards the person
    assert result.metrics.min_separation == pytest.approx(reference.metrics.min_separation, abs=0.1)
    assert result.metrics.ticks_inside_safety_moving_towards == 0
    assert result.metrics.status_counts == reference.metrics.status_counts
    assert not base.faults


@pytest.mark.slow
def test_run_command_prints_metrics_and_writes_the_log(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    args = ["run", "--platform", "go1-sim", "--scenario", "crossing", "--duration", "0.5"]
    code = main([*args, "--log", str(log), "--json"])
    body = json.loads(capsys.readouterr().out)
    metrics = body["metrics"]
    assert metrics["scenario"] == "crossing" and metrics["ticks"] >= 10
    # exit 1 exactly when the run reported faults, late ticks (a loaded machine) or a stop
    trouble = body["platform_faults"] or body["late_ticks"] or metrics["fallback_count"]
    assert code == (1 if trouble else 0)
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert lines[0]["type"] == "header" and lines[0]["platform"] == "go1-sim"
    assert lines[-1]["type"] == "end"


def test_unknown_scenario_is_a_usage_error(capsys):
    assert main(["run", "--platform", "go1-sim", "--scenario", "nope"]) == 2
    assert "scenario" in capsys.readouterr().err


class _Reading:
    def __init__(self, odometry, velocity=(0.0, 0.0, 0.0)):
        self.odometry, self.velocity, self.fault_codes = odometry, velocity, ()


class _StubPlatform:
    def __init__(self):
        self.reading = _Reading((5.0, 5.0, 1.0))
        self.sent = []

    def state(self):
        return self.reading

    def send(self, command):
        self.sent.append(command)


@pytest.mark.parametrize("start_yaw", [0.0, math.pi / 2, -2.0])
def test_platform_base_maps_odometry_into_the_scenario_frame(start_yaw):
    stub = _StubPlatform()
    base = PlatformBase(stub, RobotState((1.0, 2.0), start_yaw))
    assert base.state.position == pytest.approx((1.0, 2.0))
    assert base.state.yaw == pytest.approx(start_yaw)
    # the robot drives 1 m straight ahead (its odometry heading is 1.0 rad) at 0.5 m/s
    stub.reading = _Reading((5.0 + math.cos(1.0), 5.0 + math.sin(1.0), 1.0), (0.5, 0.0, 0.1))
    state = base.step(Command(0.5), 0.001)
    assert stub.sent == [Command(0.5)]
    ahead = (math.cos(start_yaw), math.sin(start_yaw))
    assert state.position == pytest.approx((1.0 + ahead[0], 2.0 + ahead[1]))
    assert state.velocity == pytest.approx((0.5 * ahead[0], 0.5 * ahead[1]))
    assert state.yaw_rate == 0.1


def test_real_platforms_without_a_robot_fail_cleanly(capsys):
    channel = f"run-{uuid.uuid4().hex}"
    args = ["run", "--scenario", "crossing", "--platform"]
    assert main([*args, "scout-mini", "--channel", channel, "--interface", "virtual"]) == 2
    assert "CAN control not confirmed" in capsys.readouterr().err
    mute = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mute.bind(("127.0.0.1", 0))
    try:
        port = str(mute.getsockname()[1])
        go1 = ["go1", "--host", "127.0.0.1", "--port", port, "--local-port", "0"]
        assert main([*args, *go1]) == 2
    finally:
        mute.close()
    assert "no HighState" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("faults", "late", "fallbacks", "code"),
    [({}, 0, 0, 0), ({"E_MOTOR": 3}, 0, 0, 1), ({}, 2, 0, 1), ({}, 0, 1, 1)],
)
def test_run_exit_code_reports_faults_late_ticks_and_stops(
    monkeypatch, capsys, faults, late, fallbacks, code
):
    from collections import Counter
    from dataclasses import fields, replace
    from types import SimpleNamespace

    from safety_filter.commands import run as run_command
    from safety_filter.sim import Metrics

    metrics = replace(Metrics(**{f.name: None for f in fields(Metrics)}), fallback_count=fallbacks)
    outcome = (
        SimpleNamespace(metrics=metrics),
        SimpleNamespace(faults=Counter(faults), late_ticks=late),
    )
    monkeypatch.setattr(run_command, "run_on_platform", lambda *a, **k: outcome)
    assert main(["run", "--platform", "go1-sim", "--scenario", "crossing", "--json"]) == code
    out, err = capsys.readouterr()
    body = json.loads(out)
    assert body["platform_faults"] == faults and body["late_ticks"] == late
    assert bool(err) == bool(code)  # each reason for exit 1 is said on stderr


@pytest.mark.slow
def test_sigterm_stops_the_robot_and_ends_the_log(tmp_path):
    """``safety-filter run`` on a Go1 (here a simulated one on loopback, in this process) ends on
    SIGTERM as on Ctrl-C: the platform is closed, so the robot's last command is a stop, the run
    log gets its end line, and the exit code is 143 with one line naming what happened."""
    from platforms.go1 import SimulatedGo1

    log = tmp_path / "run.jsonl"
    with SimulatedGo1() as robot:
        host, port = robot.address
        command = [sys.executable, "-m", "safety_filter.cli", "run", "--platform", "go1"]
        command += ["--scenario", "approach-standing", "--no-settle", "--duration", "60"]
        command += ["--host", host, "--port", str(port), "--local-port", "0", "--log", str(log)]
        child = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 60.0
            while robot.velocity[0] < 0.1 and child.poll() is None:
                assert time.monotonic() < deadline, "the robot never moved"
                time.sleep(0.05)
            assert child.poll() is None, child.stderr.read() if child.stderr else ""
            child.send_signal(signal.SIGTERM)
            _, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.communicate()
        assert child.returncode == 128 + signal.SIGTERM, err
        assert err.strip().splitlines()[-1] == "safety-filter run: terminated"
        # the robot's own thread may still be taking the last frames off its socket
        deadline = time.monotonic() + 10.0
        while robot.velocity != (0.0, 0.0, 0.0) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert robot.velocity == (0.0, 0.0, 0.0)
        last = robot.last_command
        assert last is not None and tuple(last.velocity) == (0.0, 0.0) and last.yaw_speed == 0.0
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert lines[-1] == {"type": "end", "reason": "interrupted", "ticks": len(lines) - 2}
