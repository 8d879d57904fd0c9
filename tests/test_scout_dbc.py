"""platforms/scout_mini.dbc: cantools decodes (and encodes) every frame of the Scout Mini codec
exactly as platforms.scout_mini_protocol does, so candump logs can be read with it."""

from __future__ import annotations

import random

import pytest

cantools = pytest.importorskip("cantools")

from platforms import scout_mini_protocol as codec  # noqa: E402

DB = cantools.database.load_file(codec.DBC_FILE)
RANDOM = random.Random(13)
PAYLOADS = [bytes(RANDOM.getrandbits(8) for _ in range(8)) for _ in range(300)] + [
    bytes(8),
    b"\xff" * 8,
    b"\x80\x00" * 4,
    b"\x7f\xff" * 4,
]


def decoded(frame_id: int, data: bytes) -> tuple[dict, dict]:
    """cantools' (raw, scaled) signal values of one frame."""
    raw = DB.decode_message(frame_id, data, scaling=False, decode_choices=False)
    return raw, DB.decode_message(frame_id, data, decode_choices=False)


def same(codec_value: float, raw: int, scaled: float, scale: float) -> bool:
    """The codec's value is cantools' raw integer times the scale (to float rounding)."""
    return round(codec_value / scale) == raw and codec_value == pytest.approx(scaled, abs=1e-9)


def test_the_dbc_has_every_frame_of_the_codec():
    ids = {m.frame_id for m in DB.messages}
    assert ids == {
        codec.MOTION_COMMAND_ID,
        codec.CONTROL_MODE_ID,
        codec.SYSTEM_STATUS_ID,
        codec.MOTION_FEEDBACK_ID,
        codec.ODOMETRY_ID,
        *codec.MOTOR_SPEED_IDS,
    }
    assert all(not m.is_extended_frame for m in DB.messages)


@pytest.mark.parametrize("frame_id", [codec.MOTION_COMMAND_ID, codec.MOTION_FEEDBACK_ID])
def test_motion_frames(frame_id):
    for data in PAYLOADS:
        linear, angular = codec.decode_motion(data)
        raw, scaled = decoded(frame_id, data)
        assert same(linear, raw["LinearSpeed"], scaled["LinearSpeed"], 0.001)
        assert same(angular, raw["AngularSpeed"], scaled["AngularSpeed"], 0.001)
    data = codec.encode_motion(0.15, -0.05)
    signals = {"LinearSpeed": 0.15, "AngularSpeed": -0.05}
    if frame_id == codec.MOTION_COMMAND_ID:
        signals |= {"LateralSpeed": 0.0, "SteeringAngle": 0.0}
    assert DB.encode_message(frame_id, signals) == data


def test_system_status():
    for data in PAYLOADS:
        status = codec.decode_status(data)
        raw, scaled = decoded(codec.SYSTEM_STATUS_ID, data)
        assert raw["VehicleState"] == status.vehicle_state
        assert raw["ControlMode"] == status.control_mode
        assert same(status.battery_voltage, raw["BatteryVoltage"], scaled["BatteryVoltage"], 0.1)
        assert raw["ErrorCode"] == status.error_code and raw["Count"] == status.count
    status = codec.ScoutStatus(1, 3, 25.2, 0x0104, 7)
    assert DB.encode_message(
        codec.SYSTEM_STATUS_ID,
        {
            "VehicleState": 1,
            "ControlMode": 3,
            "BatteryVoltage": 25.2,
            "ErrorCode": 0x0104,
            "Count": 7,
        },
    ) == codec.encode_status(status)
    names = DB.decode_message(codec.SYSTEM_STATUS_ID, codec.encode_status(status))
    assert (str(names["VehicleState"]), str(names["ControlMode"])) == ("estop", "rc")


def test_odometry():
    for data in PAYLOADS:
        left, right = codec.decode_odometry(data)
        raw, scaled = decoded(codec.ODOMETRY_ID, data)
        assert same(left, raw["LeftWheel"], scaled["LeftWheel"], 0.001)
        assert same(right, raw["RightWheel"], scaled["RightWheel"], 0.001)
    signals = {"LeftWheel": 12.345, "RightWheel": -0.5}
    assert DB.encode_message(codec.ODOMETRY_ID, signals) == codec.encode_odometry(12.345, -0.5)


@pytest.mark.parametrize("frame_id", codec.MOTOR_SPEED_IDS)
def test_motor_speed(frame_id):
    for data in PAYLOADS:
        motor = codec.decode_motor_speed(data)
        raw, scaled = decoded(frame_id, data)
        assert raw["Rpm"] == motor.rpm and raw["Pulses"] == motor.pulses
        assert same(motor.current, raw["Current"], scaled["Current"], 0.1)
    motor = codec.MotorSpeed(-1200, 3.4, 123456)
    signals = {"Rpm": -1200, "Current": 3.4, "Pulses": 123456}
    assert DB.encode_message(frame_id, signals) == codec.encode_motor_speed(motor)


def test_control_mode():
    for mode in (codec.CONTROL_STANDBY, codec.CONTROL_CAN, codec.CONTROL_UART):
        data = codec.encode_control_mode(mode)
        assert DB.encode_message(codec.CONTROL_MODE_ID, {"ControlMode": mode}) == data
        for frame in (data, data + bytes(7)):  # DLC 1, or padded to 8 as some SDKs send it
            raw, _ = decoded(codec.CONTROL_MODE_ID, frame)
            assert raw["ControlMode"] == codec.decode_control_mode(frame) == mode
