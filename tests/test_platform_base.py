"""The shared sender thread of platforms.base, on an in-memory robot."""

from __future__ import annotations

import itertools
import time

import pytest
from platform_helpers import drive, wait_for, within_attempts

import platforms.base
from platforms.base import Fault, Feedback, Platform, VelocityLimits
from safety_filter.exceptions import InvalidInputError, PlatformError
from safety_filter.types import Command

LIMITS = VelocityLimits(vx=(-1.0, 2.0), vy=(-0.5, 0.5), wz=(-1.0, 1.0))


pytestmark = pytest.mark.usefixtures("no_thread_left")


class FakeRobot(Platform):
    """Records every frame; can fail on demand and report faults."""

    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("rate_hz", 200.0)
        kwargs.setdefault("feedback_timeout", 1.0)
        kwargs.setdefault("limits", LIMITS)
        super().__init__(**kwargs)
        self.frames: list[tuple[float, Command]] = []
        self.fail_after: int | None = None
        self.fail_stops = False
        self.robot_faults: tuple[Fault, ...] = ()
        self.transport_open = False

    def _open(self) -> None:
        self.transport_open = True

    def _transmit(self, command: Command) -> None:
        if self.fail_after is not None and len(self.frames) >= self.fail_after:
            if self.fail_stops or command != Command.zero():
                raise OSError("link down")
        self.frames.append((time.monotonic(), command))

    def _feedback(self) -> Feedback:
        return Feedback(faults=self.robot_faults, received_at=time.monotonic())

    def _close_transport(self) -> None:
        self.transport_open = False


def test_limits_clamp_and_report():
    command, report = LIMITS.clamp(Command(3.0, -0.2, -2.0))
    assert command == Command(2.0, -0.2, -1.0)
    assert "vx 3.000 -> 2.000 m/s" in report and "wz -2.000 -> -1.000 rad/s" in report
    assert "vy" not in report
    assert LIMITS.clamp(Command(0.5, 0.1, 0.2)) == (Command(0.5, 0.1, 0.2), "")


def test_limits_intersect_and_validate():
    other = VelocityLimits(vx=(-0.5, 3.0), vy=(0.0, 0.0), wz=(-2.0, 0.5))
    both = LIMITS.intersect(other)
    assert both == VelocityLimits(vx=(-0.5, 2.0), vy=(0.0, 0.0), wz=(-1.0, 0.5))
    with pytest.raises(InvalidInputError, match="vx"):
        VelocityLimits(vx=(0.1, 1.0), vy=(0, 0), wz=(0, 0))
    with pytest.raises(InvalidInputError, match="wz"):
        VelocityLimits(vx=(0, 1), vy=(0, 0), wz=(float("nan"), 1.0))


def test_send_before_connect_and_bad_command():
    robot = FakeRobot()
    with pytest.raises(PlatformError, match="not connected"):
        robot.send(Command(0.1))
    with robot:
        with pytest.raises(InvalidInputError, match="command"):
            robot.send((0.1, 0.0, 0.0))  # type: ignore[arg-type]


def test_sends_latest_command_at_rate_and_clamps():
    with FakeRobot() as robot:
        robot.send(Command(5.0, 0.0, 0.3))
        assert wait_for(lambda: robot.state().commanded == Command(2.0, 0.0, 0.3))
        state = robot.state()
        assert state.clamped and "vx 5.000 -> 2.000" in state.clamp_report
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))
        assert not robot.state().clamped


class FakeClock:
    """Stands in for platforms.base's ``time``; the sender thread's waits advance it."""

    def __init__(self, end: float) -> None:
        self.now, self.end = 0.0, end

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += max(seconds, 0.0)

    # the sender thread's stop event
    def is_set(self) -> bool:
        return self.now >= self.end

    def wait(self, seconds: float) -> bool:
        self.sleep(seconds)
        return self.is_set()


def test_sender_keeps_its_rate_and_does_not_burst_after_a_stall(monkeypatch):
    """The sender's pacing on a simulated clock (exact, whatever the machine's load)."""
    clock = FakeClock(end=1.0)
    monkeypatch.setattr(platforms.base, "time", clock)

    class Timed(FakeRobot):
        def _transmit(self, command: Command) -> None:
            self.frames.append((clock.now, command))
            clock.now += 0.0002  # each frame costs 0.2 ms
            if len(self.frames) == 100:
                clock.now += 0.05  # a 50 ms stall

    robot = Timed(stop_frames=1)  # 200 Hz
    robot._stop_requested = clock
    robot._run()  # the sender thread's loop, here in the test's thread
    times = [t for t, _ in robot.frames[:-1]]  # the last frame is the stop frame
    periods = [b - a for a, b in itertools.pairwise(times)]
    assert len(times) == pytest.approx(200 - 10, abs=2)  # 1 s at 200 Hz less the stall
    assert min(periods) == pytest.approx(1 / 200.0, abs=1e-9)  # on schedule, no catch-up burst
    assert sorted(periods)[-2] == pytest.approx(1 / 200.0, abs=1e-9)
    assert max(periods) == pytest.approx(0.05 + 0.0002, abs=1e-9)  # only the stall is longer


def test_watchdog_zeroes_a_stale_command_within_timeout():
    def trial():
        with FakeRobot(command_timeout=0.1) as robot:
            robot.send(Command(1.0, 0.0, 0.5))
            sent_at = time.monotonic()
            assert wait_for(lambda: robot.state().watchdog_tripped, timeout=1.0)
            assert robot.state().commanded == Command.zero()
            moving = [t for t, c in robot.frames if c != Command.zero()]
            robot.send(Command(0.5))  # a fresh command resumes and clears the flag
            assert wait_for(lambda: robot.state().commanded == Command(0.5))
            assert not robot.state().watchdog_tripped
        if not moving:  # the sender was starved for the whole timeout
            return "no moving frame"
        if moving[-1] - sent_at > 0.1 + 0.05:
            return f"moving frame {moving[-1] - sent_at:.3f} s after send (timeout 0.1 s)"
        return None

    within_attempts(trial)


def test_stop_is_not_a_watchdog_trip():
    with FakeRobot(command_timeout=0.05) as robot:
        robot.send(Command(1.0))
        robot.stop()
        time.sleep(0.15)
        assert robot.state().commanded == Command.zero()
        assert not robot.state().watchdog_tripped


def test_close_sends_stop_frames_then_closes_transport():
    robot = FakeRobot(stop_frames=4)
    robot.connect()
    robot.send(Command(1.0))
    assert wait_for(lambda: robot.state().commanded == Command(1.0))
    robot.close()
    assert [c for _, c in robot.frames[-4:]] == [Command.zero()] * 4
    assert not robot.transport_open and not robot.connected
    robot.close()  # idempotent


def test_a_released_fault_stays_latched_until_clear_faults():
    with FakeRobot() as robot:
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))
        robot.robot_faults = (Fault("estop", "pressed"),)
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command.zero())
        assert "estop" in robot.state().fault_codes and not robot.state().motion_allowed
        assert not robot.clear_faults()  # refused while it is still pressed
        released = len(robot.frames)
        robot.robot_faults = (Fault("noise", "informational", stops_motion=False),)
        drive(robot, Command(1.0), 0.2)  # the caller keeps sending: nothing moves
        state = robot.state()
        assert state.fault_codes == ("noise", "fault_latched") and not state.motion_allowed
        assert [f.code for f in state.latched] == ["estop"]
        assert len(robot.frames) > released + 5
        assert {c for _, c in robot.frames[released:]} == {Command.zero()}
        assert robot.clear_faults()
        acknowledged = len(robot.frames)
        time.sleep(0.05)  # the reset itself starts nothing: the command was zeroed
        assert {c for _, c in robot.frames[acknowledged:]} == {Command.zero()}
        state = robot.state()
        assert state.latched == () and state.fault_codes == ("noise",) and state.motion_allowed
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))
        assert robot.clear_faults()  # nothing latched: nothing to refuse


def test_the_latch_survives_a_reconnect_and_is_not_cleared_while_disconnected():
    robot = FakeRobot()
    with robot:
        robot.robot_faults = (Fault("estop", "pressed"),)
        assert wait_for(lambda: robot.state().latched != ())
        robot.robot_faults = ()
    assert not robot.clear_faults()  # not connected: nothing says the condition is gone
    with robot:
        robot.send(Command(1.0))
        time.sleep(0.05)
        assert robot.state().commanded == Command.zero()
        assert robot.clear_faults()
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))


def test_a_fault_that_does_not_latch_stops_motion_only_while_it_lasts():
    with FakeRobot() as robot:
        robot.robot_faults = (Fault("stale", "old data", latches=False),)
        robot.send(Command(1.0))
        time.sleep(0.05)
        assert robot.state().commanded == Command.zero() and robot.state().latched == ()
        robot.robot_faults = ()
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))


def test_faults_during_the_handshake_do_not_latch():
    class Handshake(FakeRobot):
        def _open(self) -> None:
            super()._open()
            self._latch((Fault("control_mode", "standby until CAN control is selected"),))

    with Handshake() as robot:
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))
        assert robot.state().latched == ()


def test_implausible_measured_speeds():
    assert LIMITS.implausible((3.9, -0.9, 1.9)) == ""  # within twice the limits
    assert LIMITS.implausible((-0.3, 0.0, 0.0)) == ""
    assert "vx 4.1 m/s (plausible up to 4)" in LIMITS.implausible((4.1, 0.0, 0.0))
    assert "wz nan" in LIMITS.implausible((0.0, 0.0, float("nan")))
    assert "vy -inf" in LIMITS.implausible((0.0, float("-inf"), 0.0))
    still = VelocityLimits(vx=(0.0, 0.0), vy=(0.0, 0.0), wz=(0.0, 0.0))
    assert still.implausible((0.4, -0.4, 0.1)) == ""  # noise on an axis limited to zero
    assert still.implausible((0.6, 0.0, 0.0)).startswith("vx 0.6")


def test_sender_exception_is_recorded_stops_robot_and_is_reraised():
    robot = FakeRobot()
    robot.fail_after = 5  # moving frames fail from the 6th on; stop frames still go through
    robot.connect()
    robot.send(Command(1.0))
    assert wait_for(lambda: "sender_failed" in robot.state().fault_codes)
    assert robot.frames[-1][1] == Command.zero()  # commanded to stop after the failure
    with pytest.raises(PlatformError, match="link down") as info:
        robot.send(Command(1.0))
    assert isinstance(info.value.__cause__, OSError)
    with pytest.raises(PlatformError):  # every later send fails too
        robot.send(Command(1.0))
    robot.close()  # already reported by send: close does not raise again
    assert not robot.transport_open


def test_sender_exception_surfaces_on_close_when_unreported():
    robot = FakeRobot()
    robot.fail_after = 3
    robot.fail_stops = True  # even stop frames fail: the transport is gone
    robot.connect()
    assert wait_for(lambda: "sender_failed" in robot.state().fault_codes)
    with pytest.raises(PlatformError, match="link down"):
        robot.close()
    assert not robot.transport_open


def test_feedback_timeout_is_a_fault_that_stops_motion():
    class Mute(FakeRobot):
        fed_at = time.monotonic()  # one feedback, at class creation, then silence

        def _feedback(self) -> Feedback:
            return Feedback(received_at=self.fed_at)

    with Mute(feedback_timeout=0.05) as robot:
        robot.fed_at = time.monotonic()
        robot.send(Command(1.0))
        assert wait_for(lambda: "feedback_timeout" in robot.state().fault_codes)
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command.zero())
        assert robot.state().feedback_age > 0.05


class Flaky(FakeRobot):
    """Sending fails with a transient error while ``down`` is set."""

    down = False

    def _transmit(self, command: Command) -> None:
        if self.down:
            raise BlockingIOError("no buffer space")
        super()._transmit(command)

    def _is_transient(self, error: Exception) -> bool:
        return isinstance(error, BlockingIOError)


def test_transient_link_errors_are_retried_and_reported():
    with Flaky(link_timeout=0.3) as robot:
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().commanded == Command(1.0))
        robot.down = True
        assert wait_for(lambda: "link_errors" in robot.state().fault_codes)
        time.sleep(0.1)
        robot.down = False
        robot.send(Command(1.0))
        assert wait_for(lambda: robot.state().faults == ())
        assert wait_for(lambda: robot.state().commanded == Command(1.0))


def test_persistent_link_errors_fail_the_sender():
    robot = Flaky(link_timeout=0.1)
    robot.connect()
    robot.down = True
    assert wait_for(lambda: "sender_failed" in robot.state().fault_codes)
    with pytest.raises(PlatformError, match="no buffer space"):
        robot.close()
