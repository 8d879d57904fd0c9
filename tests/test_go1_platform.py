"""The Go1 UDP client closing the loop through the simulated Go1 on 127.0.0.1, and its faults."""

from __future__ import annotations

import errno
import math
import socket
import sys
import time

import pytest
from platform_helpers import drive, wait_for, within_attempts

from platforms.base import VelocityLimits
from platforms.go1 import Go1, SimulatedGo1, pack_high_cmd
from safety_filter.exceptions import InvalidInputError, MissingDependencyError, PlatformError
from safety_filter.types import Command

pytestmark = pytest.mark.usefixtures("no_thread_left")


def client(sim: SimulatedGo1, **kwargs) -> Go1:
    host, port = sim.address
    return Go1(host, port, 0, local_host="127.0.0.1", **kwargs)


def assert_stopped(sim: SimulatedGo1) -> None:
    command = sim.last_command
    assert command is not None and command.mode == 1
    assert command.velocity == (0.0, 0.0) and command.yaw_speed == 0.0
    assert sim.velocity == (0.0, 0.0, 0.0)


def test_closed_loop_moves_the_pose_and_reports_velocity():
    with SimulatedGo1() as sim:
        with client(sim) as dog:
            started = time.monotonic()
            drive(dog, Command(0.5, 0.0, 0.5), 0.5)
            state = dog.state()
            x, y, yaw = sim.pose
            elapsed = time.monotonic() - started
            command = sim.last_command
            assert (command.mode, command.gait_type, command.level_flag) == (2, 1, 0xEE)
            assert command.velocity == (0.5, 0.0) and command.yaw_speed == 0.5
            assert state.velocity == pytest.approx((0.5, 0.0, 0.5))
            assert state.mode == "walk" and state.battery_percent == 90.0
            assert state.faults == () and state.feedback_age < 0.1
            # 0.5 rad/s for at most the time elapsed, at least half the 0.5 s of driving
            assert 0.5 * 0.25 < yaw <= 0.5 * elapsed
            assert x == pytest.approx(math.sin(yaw), rel=0.05)  # arc of radius 1 m
            assert y == pytest.approx(1.0 - math.cos(yaw), rel=0.1)
            assert state.odometry == pytest.approx((x, y, yaw), abs=0.02)
        assert_stopped(sim)
        assert sim.crc_errors == 0 and sim.malformed == 0


def test_sender_sends_at_up_to_500_hz():
    """Real time: never faster than 500 Hz, and not far slower even on a loaded machine (the
    exact pacing is tested on a simulated clock in test_platform_base)."""

    def trial():
        with SimulatedGo1() as sim, client(sim) as dog:
            dog.send(Command(0.2))
            before, started = sim.packets_received, time.monotonic()
            time.sleep(0.3)
            packets, elapsed = sim.packets_received - before, time.monotonic() - started
        if packets > 500 * elapsed + 3:  # never faster than the rate, even after a stall
            return f"{packets} packets in {elapsed:.3f} s: faster than 500 Hz"
        if packets < 0.25 * 500 * elapsed:
            return f"{packets} packets in {elapsed:.3f} s: under 25 % of 500 Hz"
        return None

    within_attempts(trial)


def test_zero_command_stands_and_level_flag_zero_is_accepted():
    with SimulatedGo1() as sim, client(sim, level_flag=0x00) as dog:
        drive(dog, Command(0.3), 0.1)
        assert sim.last_command.level_flag == 0x00 and sim.velocity[0] == pytest.approx(0.3)
        dog.stop()
        assert wait_for(lambda: sim.last_command.mode == 1)
        assert sim.velocity == (0.0, 0.0, 0.0)


def test_speeds_are_clamped_to_gait_and_user_limits():
    with SimulatedGo1() as sim:
        with client(sim) as dog:
            drive(dog, Command(3.0, -2.0, 5.0), 0.1)
            state = dog.state()
            assert state.clamped and "vx 3.000 -> 1.500" in state.clamp_report
            assert sim.velocity == pytest.approx((1.5, -1.0, 4.0))
        user = VelocityLimits(vx=(-0.2, 0.4), vy=(-0.1, 0.1), wz=(-1.0, 1.0))
        with client(sim, limits=user, gait_type=3) as dog:  # stair gait: vx <= 0.25
            drive(dog, Command(1.0, 0.5, -2.0), 0.1)
            assert sim.velocity == pytest.approx((0.25, 0.1, -0.7))
            assert sim.last_command.gait_type == 3


def test_packet_loss_is_survived():
    with SimulatedGo1(drop_fraction=0.3, seed=7) as sim:
        with client(sim) as dog:
            drive(dog, Command(0.4), 0.4)
            state = dog.state()
            assert state.faults == ()
            assert sim.velocity == pytest.approx((0.4, 0.0, 0.0))
            assert sim.pose[0] > 0.1
        assert_stopped(sim)  # 5 stop packets at 30 % loss: some got through
        share = sim.packets_dropped / (sim.packets_dropped + sim.packets_received)
        assert 0.2 < share < 0.4


def test_robot_that_stops_answering_is_a_fault_and_stops_motion():
    with SimulatedGo1() as sim:
        with client(sim, feedback_timeout=0.1) as dog:
            drive(dog, Command(0.5), 0.1)
            assert sim.velocity[0] == pytest.approx(0.5)
            sim.silent = True
            end = time.monotonic() + 0.4
            while time.monotonic() < end and "feedback_timeout" not in dog.state().fault_codes:
                dog.send(Command(0.5))
                time.sleep(0.01)
            assert "feedback_timeout" in dog.state().fault_codes
            drive(dog, Command(0.5), 0.05)
            assert dog.state().commanded == Command.zero()
            assert_stopped(sim)  # the robot still hears us: it was told to stand
            sim.silent = False
            assert wait_for(lambda: dog.state().faults == ())
            drive(dog, Command(0.5), 0.05)
            assert sim.velocity[0] == pytest.approx(0.5)
        assert_stopped(sim)


def stood_while_sending(sim: SimulatedGo1, dog: Go1, command: Command, seconds: float) -> bool:
    """Send ``command`` for ``seconds`` [s]; True if the robot stood all along."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        dog.send(command)
        last = sim.last_command
        if last.mode != 1 or last.velocity != (0.0, 0.0) or sim.velocity != (0.0, 0.0, 0.0):
            return False
        time.sleep(0.01)
    return True


NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(
    ("fields", "code", "text"),
    [
        ({"velocity": (NAN, 0.0, 0.0)}, "implausible_speed", "vx nan"),
        ({"velocity": (0.0, -INF, 0.0)}, "implausible_speed", "vy -inf"),
        ({"yaw_speed": NAN}, "implausible_speed", "wz nan"),
        ({"velocity": (40.0, 0.0, 0.0)}, "implausible_speed", "vx 40.0"),
        ({"velocity": (0.0, 0.0, INF)}, "invalid_state", "not all finite"),
        ({"position": (NAN, 0.0, 0.0)}, "invalid_state", "not all finite"),
        ({"rpy": (0.0, 0.0, INF)}, "invalid_state", "not all finite"),
        ({"mode": 12}, "invalid_mode", "mode 12"),
        ({"mode": 255}, "invalid_mode", "mode 255"),
        ({"level_flag": 0xFF}, "invalid_level_flag", "0xff"),
    ],
)
def test_crc_valid_but_invalid_state_stops_motion_and_latches(fields, code, text):
    with SimulatedGo1() as sim, client(sim) as dog:
        drive(dog, Command(0.4, 0.0, 0.2), 0.1)
        assert sim.velocity == pytest.approx((0.4, 0.0, 0.2))
        sim.set_state_fields(**fields)
        assert wait_for(lambda: code in dog.state().fault_codes)
        fault = next(f for f in dog.state().faults if f.code == code)
        assert text in fault.message and fault.stops_motion
        drive(dog, Command(0.4, 0.0, 0.2), 0.05)
        assert_stopped(sim)
        state = dog.state()  # the bad packet's values are not reported
        assert all(math.isfinite(v) for v in (*state.velocity, *state.odometry))
        assert state.mode in ("walk", "force_stand") and dog.high_state.level_flag == 0xEE
        assert not dog.clear_faults()  # refused while the robot still sends it
        sim.set_state_fields()  # the robot is sane again: nothing moves until acknowledged
        assert wait_for(lambda: code not in dog.state().fault_codes)
        assert stood_while_sending(sim, dog, Command(0.4, 0.0, 0.2), 0.25)
        assert [f.code for f in dog.state().latched] == [code]
        assert dog.clear_faults()
        drive(dog, Command(0.4, 0.0, 0.2), 0.1)
        assert sim.velocity == pytest.approx((0.4, 0.0, 0.2))
    assert_stopped(sim)


def test_connect_names_the_fault_of_an_unusable_robot():
    with SimulatedGo1() as sim:
        sim.set_state_fields(mode=200)
        with pytest.raises(PlatformError, match=r"no usable HighState.*mode 200"):
            client(sim, connect_timeout=0.2).connect()


def test_bad_crcs_are_counted_on_both_sides():
    with SimulatedGo1(corrupt_fraction=0.5, seed=3) as sim:
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            good = pack_high_cmd(mode=2, gait_type=1, vx=1.0)
            bad = good[:-1] + bytes([good[-1] ^ 0x01])
            for packet in (bad, bad, bad, good[:-2], b"\x00" * 129):
                raw.sendto(packet, sim.address)
        finally:
            raw.close()
        assert wait_for(lambda: sim.crc_errors == 3 and sim.malformed == 2)
        assert sim.packets_received == 0 and sim.velocity == (0.0, 0.0, 0.0)
        with client(sim) as dog:  # half the replies carry a wrong CRC: rejected, counted
            drive(dog, Command(0.2), 0.2)
            state = dog.state()
            assert state.bad_packets > 10 and state.faults == ()
            assert state.velocity[0] == pytest.approx(0.2)
        assert_stopped(sim)


def test_stalled_caller_watchdog_stops_robot_within_timeout():
    def trial():
        with SimulatedGo1() as sim, client(sim, command_timeout=0.2) as dog:
            drive(dog, Command(0.6, 0.0, 0.3), 0.1)
            dog.send(Command(0.6, 0.0, 0.3))
            last_send = time.monotonic()
            # the caller stalls: no more send()
            assert wait_for(lambda: sim.velocity == (0.0, 0.0, 0.0), timeout=1.0)
            stopped_after = time.monotonic() - last_send
            assert dog.state().watchdog_tripped
            assert_stopped(sim)
        if stopped_after > 0.2 + 0.1:
            return f"stopped {stopped_after:.3f} s after the last send (timeout 0.2 s)"
        return None

    within_attempts(trial)


def test_sender_failure_stops_and_is_reraised():
    with SimulatedGo1() as sim:
        dog = client(sim)
        dog.connect()
        drive(dog, Command(0.5), 0.05)
        dog._link._socket.close()  # the network goes away under the sender thread
        assert wait_for(lambda: "sender_failed" in dog.state().fault_codes)
        with pytest.raises(PlatformError, match="sender thread failed"):
            dog.send(Command(0.5))
        dog.close()
        assert not dog.connected


def test_connect_fails_clearly_when_nobody_answers():
    mute = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mute.bind(("127.0.0.1", 0))
    try:
        dog = Go1(*mute.getsockname(), 0, local_host="127.0.0.1", connect_timeout=0.2)
        with pytest.raises(PlatformError, match="no HighState"):
            dog.connect()
        assert not dog.connected
        with pytest.raises(PlatformError, match="not connected"):
            dog.send(Command(0.1))
    finally:
        mute.close()


def test_sdk_backend_names_its_extra_when_absent(monkeypatch):
    monkeypatch.setitem(sys.modules, "unitree_legged_sdk", None)  # import fails as if absent
    with pytest.raises(MissingDependencyError, match=r"safety-filter\[go1-sdk\]"):
        Go1("127.0.0.1", 9, 0, backend="sdk").connect()


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_sdk_backend_closes_the_loop():
    pytest.importorskip("unitree_legged_sdk.robot_interface")
    with SimulatedGo1() as sim:
        with Go1(*sim.address, free_udp_port(), backend="sdk") as dog:
            drive(dog, Command(0.5, 0.1, 0.5), 0.3)
            assert dog.state().velocity == pytest.approx((0.5, 0.1, 0.5), abs=1e-6)
            assert sim.crc_errors == 0 and sim.pose[0] > 0.05
            sim.set_state_fields(velocity=(NAN, 0.0, 0.0))  # judged like the UDP backend's
            assert wait_for(lambda: "implausible_speed" in dog.state().fault_codes)
            drive(dog, Command(0.5), 0.05)
            assert_stopped(sim)
        assert_stopped(sim)


def test_network_unreachable_for_a_moment_is_survived(monkeypatch):
    with SimulatedGo1() as sim, client(sim, link_timeout=0.5) as dog:
        drive(dog, Command(0.4), 0.05)
        real_send = dog._link.send
        down_until = time.monotonic() + 0.15

        def flaky_send(*args):
            if time.monotonic() < down_until:
                raise OSError(errno.ENETUNREACH, "Network is unreachable")
            real_send(*args)

        monkeypatch.setattr(dog._link, "send", flaky_send)
        assert wait_for(lambda: "link_errors" in dog.state().fault_codes)
        drive(dog, Command(0.4), 0.25)
        assert dog.state().faults == ()
        assert sim.velocity[0] == pytest.approx(0.4)
    assert_stopped(sim)


def test_stand_mode_idle_is_configurable():
    with SimulatedGo1() as sim:
        with client(sim, stand_mode=0) as dog:
            dog.stop()
            assert wait_for(lambda: sim.last_command is not None and sim.last_command.mode == 0)
        assert sim.last_command.mode == 0 and sim.velocity == (0.0, 0.0, 0.0)
    with pytest.raises(InvalidInputError, match="stand_mode"):
        Go1(stand_mode=2)
