"""The Scout Mini CAN client closing the loop through the simulated base on python-can's virtual
bus (a unique channel per test), and its faults."""

from __future__ import annotations

import math
import time
import uuid

import pytest
from platform_helpers import drive, wait_for, within_attempts

can = pytest.importorskip("can")

from platforms.scout_mini import (  # noqa: E402
    ScoutMini,
    ScoutStatus,
    SimulatedScoutMini,
    encode_motion,
    encode_status,
)
from safety_filter.exceptions import PlatformError  # noqa: E402
from safety_filter.types import Command  # noqa: E402

pytestmark = pytest.mark.usefixtures("no_thread_left")


@pytest.fixture
def channel() -> str:
    return f"scout-{uuid.uuid4().hex}"


@pytest.fixture
def raw(channel):
    """A bus to inject frames on."""
    bus = can.Bus(channel=channel, interface="virtual")
    yield bus
    bus.shutdown()


def frame(arbitration_id: int, data: bytes) -> can.Message:
    return can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False)


def test_closed_loop_selects_can_control_and_moves(channel):
    with SimulatedScoutMini(channel) as sim:
        assert sim.control_mode == 0  # standby at power-up
        with ScoutMini(channel, "virtual") as base:
            assert sim.control_mode == 1
            started = time.monotonic()
            drive(base, Command(0.5, 0.0, 0.5), 0.6)
            state = base.state()
            x, y, yaw = sim.pose
            elapsed = time.monotonic() - started
            assert sim.last_command == (0.5, 0.5)  # linear and angular both sent
            assert state.velocity == pytest.approx((0.5, 0.0, 0.5))
            assert state.mode == "can" and state.battery_voltage == pytest.approx(25.2)
            assert state.faults == () and state.feedback_age < 0.1
            # 0.5 rad/s for at most the time elapsed (plus one simulation step, which the
            # simulated base integrates at the speed it just received), at least half the 0.6 s
            assert 0.5 * 0.3 < yaw <= 0.5 * (elapsed + 0.05)
            assert x == pytest.approx(math.sin(yaw), rel=0.05)  # arc of radius 1 m
            assert y == pytest.approx(1.0 - math.cos(yaw), rel=0.1)
            assert state.odometry == pytest.approx((x, y, yaw), abs=0.03)
            left, right = base.wheel_odometers
            assert right > left > 0
        assert sim.last_command == (0.0, 0.0)
        assert sim.velocity == (0.0, 0.0)


def test_lateral_speed_is_clamped_and_reported(channel):
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.2, 0.3, 0.0), 0.1)
        state = base.state()
        assert state.clamped and "vy 0.300 -> 0.000" in state.clamp_report
        assert sim.last_command == (0.2, 0.0)


def test_simulated_base_ignores_motion_in_standby_and_stops_after_500_ms(channel, raw):
    def trial():
        with SimulatedScoutMini(channel) as sim:
            for _ in range(5):
                raw.send(frame(0x111, encode_motion(0.5, 0.0)))
                time.sleep(0.02)
            assert sim.velocity == (0.0, 0.0) and sim.pose == (0.0, 0.0, 0.0)
            raw.send(frame(0x421, b"\x01"))
            assert wait_for(lambda: sim.control_mode == 1)
            went_quiet = time.monotonic()
            raw.send(frame(0x111, encode_motion(0.5, 0.0)))
            assert wait_for(lambda: sim.velocity == (0.5, 0.0))
            assert wait_for(lambda: sim.velocity == (0.0, 0.0), timeout=1.5)
            quiet_for = time.monotonic() - went_quiet
        if not 0.5 <= quiet_for <= 0.5 + 0.15:
            return f"stopped {quiet_for:.3f} s after the last 0x111 (timeout 0.5 s)"
        return None

    within_attempts(trial)


def stopped_while_sending(sim, base, command: Command, seconds: float) -> bool:
    """Send ``command`` for ``seconds`` [s]; True if the base never moved nor got told to."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        base.send(command)
        if sim.last_command != (0.0, 0.0) or sim.velocity != (0.0, 0.0):
            return False
        time.sleep(0.01)
    return True


def wait_for_fault(base, code: str, command: Command, timeout: float = 1.0) -> bool:
    """Keep sending ``command`` until ``code`` is among the faults (True) or ``timeout`` [s]."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if code in base.state().fault_codes:
            return True
        base.send(command)
        time.sleep(0.01)
    return False


def test_estop_stops_motion_and_its_release_does_not_restart_it(channel):
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.4), 0.1)
        assert sim.velocity == (0.4, 0.0)
        sim.set_estop(True)
        assert wait_for_fault(base, "estop", Command(0.4))
        drive(base, Command(0.4), 0.06)
        assert sim.last_command == (0.0, 0.0) and base.state().commanded == Command.zero()
        assert not base.clear_faults()  # refused while the e-stop is pressed
        sim.set_estop(False)  # released while the caller keeps sending: nothing moves
        assert wait_for(lambda: "estop" not in base.state().fault_codes)
        assert stopped_while_sending(sim, base, Command(0.4), 0.3)
        state = base.state()
        assert state.fault_codes == ("fault_latched",) and not state.motion_allowed
        assert [f.code for f in state.latched] == ["estop"]
        assert base.clear_faults()  # the acknowledgement
        assert wait_for(lambda: base.state().faults == ())
        drive(base, Command(0.4), 0.06)
        assert sim.last_command == (0.4, 0.0)
    assert sim.last_command == (0.0, 0.0)  # close() left it commanded to stop


@pytest.mark.parametrize(
    ("inject", "release", "code", "text"),
    [
        (lambda sim: sim.set_error(0x0100), lambda sim: sim.set_error(0), "error_bits", "driver"),
        (lambda s: s.set_vehicle_state(5), lambda s: s.set_vehicle_state(0), "vehicle_state", "5"),
        (
            lambda sim: sim.set_vehicle_state(2),
            lambda sim: sim.set_vehicle_state(0),
            "vehicle_exception",
            "exception",
        ),
    ],
)
def test_robot_faults_stop_motion_and_latch(channel, inject, release, code, text):
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.3), 0.1)
        assert sim.velocity == (0.3, 0.0)
        inject(sim)
        assert wait_for_fault(base, code, Command(0.3))
        drive(base, Command(0.3), 0.06)
        fault = next(f for f in base.state().faults if f.code == code)
        assert text in fault.message and fault.stops_motion
        assert sim.last_command == (0.0, 0.0) and sim.velocity == (0.0, 0.0)
        assert not base.clear_faults()
        release(sim)
        assert wait_for(lambda: code not in base.state().fault_codes)
        assert stopped_while_sending(sim, base, Command(0.3), 0.25)
        assert base.clear_faults()
        drive(base, Command(0.3), 0.1)
        assert sim.last_command == (0.3, 0.0)
    assert sim.last_command == (0.0, 0.0)


@pytest.mark.parametrize(
    ("arbitration_id", "data", "code", "text"),
    [
        (0x211, encode_status(ScoutStatus(5, 1, 25.2)), "vehicle_state", "unknown vehicle state"),
        (0x211, encode_status(ScoutStatus(0, 9, 25.2)), "control_mode", "unknown control mode"),
        (0x211, encode_status(ScoutStatus(1, 1, 25.2)), "estop", "emergency stop"),
        (0x221, encode_motion(32.767, 0.0), "implausible_speed", "vx 32.767"),
        (0x221, encode_motion(0.0, -6.0), "implausible_speed", "wz -6.0"),
    ],
)
def test_one_bad_frame_stops_motion_until_acknowledged(
    channel, raw, arbitration_id, data, code, text
):
    """A single frame (the simulated base's next one is normal again) latches its fault."""
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.3), 0.1)
        assert sim.velocity == (0.3, 0.0)
        raw.send(frame(arbitration_id, data))
        end = time.monotonic() + 0.5
        while time.monotonic() < end and sim.last_command != (0.0, 0.0):
            base.send(Command(0.3))
            time.sleep(0.01)
        assert stopped_while_sending(sim, base, Command(0.3), 0.3)
        fault = next(f for f in base.state().latched if f.code == code)
        assert text in fault.message
        state = base.state()
        assert state.fault_codes == ("fault_latched",)
        assert state.velocity[0] in (0.0, 0.3)  # the implausible speed is not reported
        assert base.clear_faults()
        drive(base, Command(0.3), 0.1)
        assert sim.last_command == (0.3, 0.0)


def test_rc_override_stops_motion_and_control_is_not_retaken(channel):
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.3), 0.1)
        sim.set_rc_override(True)
        assert wait_for_fault(base, "rc_override", Command(0.3))
        drive(base, Command(0.3), 0.06)
        fault = next(f for f in base.state().faults if f.code == "rc_override")
        assert "RC" in fault.message and fault.stops_motion
        assert sim.last_command == (0.0, 0.0) and sim.velocity == (0.0, 0.0)
        sim.set_rc_override(False)  # the base returns to standby: still a fault
        assert wait_for(lambda: "control_mode" in base.state().fault_codes)
        assert not base.clear_faults()
        assert stopped_while_sending(sim, base, Command(0.3), 0.1)
    assert sim.last_command == (0.0, 0.0)


def test_can_error_frames_are_reported_without_losing_control(channel, raw):
    with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
        drive(base, Command(0.3), 0.06)
        for _ in range(3):
            raw.send(can.Message(is_error_frame=True, arbitration_id=0x20000004))
        assert wait_for(lambda: "can_error_frames" in base.state().fault_codes)
        drive(base, Command(0.3), 0.06)
        state = base.state()
        assert state.bad_packets >= 3 and state.motion_allowed
        assert sim.last_command == (0.3, 0.0) and sim.error_frames == 3
    assert sim.last_command == (0.0, 0.0)


def test_stalled_caller_watchdog_stops_base_within_timeout(channel):
    def trial():
        with SimulatedScoutMini(channel) as sim, ScoutMini(channel, "virtual") as base:
            drive(base, Command(0.5), 0.1)
            base.send(Command(0.5))
            last_send = time.monotonic()
            assert wait_for(lambda: sim.last_command == (0.0, 0.0), timeout=1.0)
            stopped_after = time.monotonic() - last_send
            assert base.state().watchdog_tripped
        if stopped_after > 0.2 + 0.1:
            return f"stopped {stopped_after:.3f} s after the last send (timeout 0.2 s)"
        return None

    within_attempts(trial)


def test_base_that_disappears_is_a_fault_and_close_still_works(channel):
    sim = SimulatedScoutMini(channel).start()
    try:
        base = ScoutMini(channel, "virtual").connect()
        drive(base, Command(0.3), 0.06)
    finally:
        sim.close()
    time.sleep(0.2)
    state = base.state()
    assert "feedback_timeout" in state.fault_codes and state.commanded == Command.zero()
    base.close()
    assert not base.connected


def test_v1_firmware_is_refused(channel):
    with SimulatedScoutMini(channel, protocol_v1=True) as sim:
        with pytest.raises(PlatformError, match="V1"):
            ScoutMini(channel, "virtual", connect_timeout=0.5).connect()
        assert sim.control_mode == 0


def test_connect_times_out_clearly(channel):
    with pytest.raises(PlatformError, match="no 0x211 status"):
        ScoutMini(channel, "virtual", connect_timeout=0.15).connect()
    with SimulatedScoutMini(channel) as sim:
        sim.set_rc_override(True)
        with pytest.raises(PlatformError, match="SWB"):
            ScoutMini(channel, "virtual", connect_timeout=0.25).connect()


def test_unknown_interface_is_a_platform_error():
    with pytest.raises(PlatformError, match="cannot open CAN"):
        ScoutMini("can0", "no-such-interface").connect()
