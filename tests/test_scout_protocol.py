"""Scout Mini CAN V2 codec, with the user manual's byte examples (docs/protocols.md section 3)."""

from __future__ import annotations

import sys

import pytest

from platforms.scout_mini import (
    MotorSpeed,
    ScoutStatus,
    decode_control_mode,
    decode_motion,
    decode_motor_speed,
    decode_odometry,
    decode_status,
    encode_control_mode,
    encode_motion,
    encode_motor_speed,
    encode_odometry,
    encode_status,
)
from platforms.scout_mini_protocol import load_python_can
from safety_filter.exceptions import InvalidInputError, MissingDependencyError, ProtocolError


def test_manual_motion_examples():
    # Scout user manual: 0.15 m/s forward and 0.05 rad/s.
    assert encode_motion(0.15, 0.0) == bytes.fromhex("00 96 00 00 00 00 00 00")
    assert encode_motion(0.0, 0.05) == bytes.fromhex("00 00 00 32 00 00 00 00")


def test_motion_sign_rounding_and_round_trip():
    assert encode_motion(-0.15, -0.05) == bytes.fromhex("ff 6a ff ce 00 00 00 00")
    assert encode_motion(0.57, 0.0)[:2] == (570).to_bytes(2, "big")  # rounded, not truncated
    assert decode_motion(encode_motion(1.234, -2.5)) == (1.234, -2.5)
    assert decode_motion(bytes.fromhex("00 96 00 32 00 00 00 00")) == (0.15, 0.05)


@pytest.mark.parametrize(
    ("linear", "angular", "field"),
    [(float("nan"), 0.0, "linear"), (0.0, float("inf"), "angular"), (40.0, 0.0, "linear")],
)
def test_motion_rejects_unencodable_speeds(linear, angular, field):
    with pytest.raises(InvalidInputError, match=field):
        encode_motion(linear, angular)


def test_status_decoding():
    # normal, CAN control, 25.2 V (0x00FC x 0.1 V), error 0x0004 (RC signal lost), count 42
    status = decode_status(bytes.fromhex("00 01 00 fc 00 04 00 2a"))
    assert status == ScoutStatus(0, 1, 25.2, 0x0004, 42)
    assert not status.estop and status.errors == ("RC signal lost",)
    estop = decode_status(bytes.fromhex("01 03 01 00 01 01 00 ff"))
    assert estop.estop and estop.control_mode == 3 and estop.battery_voltage == 25.6
    assert estop.errors == ("battery fault", "motor driver")
    assert ScoutStatus(error_code=0x8000).errors == ("unknown bits 0x8000",)
    assert encode_status(status) == bytes.fromhex("00 01 00 fc 00 04 00 2a")
    with pytest.raises(ProtocolError, match="8 data bytes"):
        decode_status(bytes(7))
    with pytest.raises(InvalidInputError):
        encode_status(ScoutStatus(count=256))


def test_control_mode_frame():
    assert encode_control_mode() == b"\x01"
    assert encode_control_mode(0) == b"\x00"
    assert decode_control_mode(b"\x01") == 1
    assert decode_control_mode(b"\x01" + bytes(7)) == 1  # padded by some SDKs
    with pytest.raises(ProtocolError):
        decode_control_mode(b"")
    with pytest.raises(InvalidInputError):
        encode_control_mode(3)  # RC cannot be selected over CAN


def test_odometry_and_motor_frames():
    data = encode_odometry(1.234, -0.5)
    assert data == (1234).to_bytes(4, "big", signed=True) + (-500).to_bytes(4, "big", signed=True)
    assert decode_odometry(data) == (1.234, -0.5)
    speed = MotorSpeed(rpm=-1200, current=3.4, pulses=123456)
    data = encode_motor_speed(speed)
    assert data == bytes.fromhex("fb 50 00 22 00 01 e2 40")
    assert decode_motor_speed(data) == speed
    with pytest.raises(ProtocolError):
        decode_odometry(bytes(4))


def test_missing_python_can_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "can", None)  # makes `import can` fail
    with pytest.raises(MissingDependencyError, match=r"safety-filter\[can\]"):
        load_python_can()
