"""AgileX Scout Mini CAN protocol V2: frame ids and the codec of the frames this library uses.

Standard 11-bit ids, 500 kbit/s, big-endian fields, no checksum (``docs/protocols.md`` section 3).
Each frame is one fixed :mod:`struct` layout: the five frames and the motor frames are a handful of
integers each, so a format string per frame is the shortest byte-exact description (a DBC file
would add the Motorola start-bit convention and a cantools dependency to the codec for no gain).

Scaled fields are rounded to the nearest unit, e.g. 0.15 m/s -> 150 mm/s.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from safety_filter.exceptions import InvalidInputError, MissingDependencyError, ProtocolError

from .base import VelocityLimits

MOTION_COMMAND_ID = 0x111
CONTROL_MODE_ID = 0x421
SYSTEM_STATUS_ID = 0x211
MOTION_FEEDBACK_ID = 0x221
ODOMETRY_ID = 0x311
#: Motor high-speed feedback of motors 1..4.
MOTOR_SPEED_IDS = (0x251, 0x252, 0x253, 0x254)
#: Frames only V1 firmware sends (motion and system feedback).
V1_IDS = (0x131, 0x151)

#: 0x421 byte 0 / 0x211 byte 1 values.
CONTROL_STANDBY, CONTROL_CAN, CONTROL_UART, CONTROL_RC = 0, 1, 2, 3
CONTROL_MODE_NAMES = {0: "standby", 1: "can", 2: "uart", 3: "rc"}
#: 0x211 byte 0 values.
VEHICLE_NORMAL, VEHICLE_ESTOP, VEHICLE_EXCEPTION = 0, 1, 2
VEHICLE_STATE_NAMES = {0: "normal", 1: "e-stop", 2: "exception"}
#: 0x211 error-code bits.
ERROR_BITS = {
    0x0001: "battery fault",
    0x0002: "battery warning",
    0x0004: "RC signal lost",
    0x0008: "motor 1 communication",
    0x0010: "motor 2 communication",
    0x0020: "motor 3 communication",
    0x0040: "motor 4 communication",
    0x0080: "steering encoder",
    0x0100: "motor driver",
    0x0200: "high-level communication",
}

#: Hardware limits of the Scout Mini (ugv_sdk): linear 3.0 m/s, angular 2.5235 rad/s, no lateral.
SCOUT_MINI_LIMITS = VelocityLimits(vx=(-3.0, 3.0), vy=(0.0, 0.0), wz=(-2.5235, 2.5235))

_MOTION = struct.Struct(">hhhh")  # linear mm/s, angular mrad/s, lateral mm/s, steering mrad
_STATUS = struct.Struct(">BBHHBB")  # state, mode, voltage 0.1 V, error code, reserved, count
_ODOMETRY = struct.Struct(">ii")  # left, right wheel [mm]
_MOTOR_SPEED = struct.Struct(">hhi")  # rpm, current 0.1 A, pulse count


def load_python_can():
    """The ``can`` module (python-can), imported on first use; the codec itself does not need it.

    Raises:
        MissingDependencyError: python-can is not installed (extra ``can``).
    """
    try:
        import can
    except ImportError as err:
        raise MissingDependencyError("python-can", "can", "the Scout Mini CAN bus") from err
    return can


def _scaled_i16(name: str, value: float, scale: float) -> int:
    number = float(value)
    if not math.isfinite(number):
        raise InvalidInputError(name, f"must be finite, got {value!r}")
    units = round(number * scale)
    if not -32768 <= units <= 32767:
        raise InvalidInputError(name, f"{number} is outside the frame's int16 range")
    return units


def _length(data: bytes, size: int, what: str) -> bytes:
    data = bytes(data)
    if len(data) != size:
        raise ProtocolError(f"{what}: expected {size} data bytes, got {len(data)}")
    return data


def encode_motion(linear: float, angular: float) -> bytes:
    """The 8 data bytes of 0x111 for ``linear`` [m/s] and ``angular`` [rad/s] (lateral and
    steering 0, as on a skid-steer Scout Mini)."""
    return _MOTION.pack(
        _scaled_i16("linear", linear, 1000.0), _scaled_i16("angular", angular, 1000.0), 0, 0
    )


def decode_motion(data: bytes) -> tuple[float, float]:
    """(linear [m/s], angular [rad/s]) of a 0x111 command or a 0x221 feedback frame."""
    linear, angular, _, _ = _MOTION.unpack(_length(data, 8, "motion frame"))
    return (linear / 1000.0, angular / 1000.0)


#: 0x221 has the layout of 0x111's first two fields.
encode_motion_feedback = encode_motion
decode_motion_feedback = decode_motion


def encode_control_mode(mode: int = CONTROL_CAN) -> bytes:
    """The data of 0x421 (DLC 1, as in the manual)."""
    if mode not in (CONTROL_STANDBY, CONTROL_CAN, CONTROL_UART):
        raise InvalidInputError("mode", f"must be 0 standby, 1 CAN or 2 UART, got {mode!r}")
    return bytes((mode,))


def decode_control_mode(data: bytes) -> int:
    """The mode selected by a 0x421 frame (DLC 1, or padded to 8 as some SDKs send it)."""
    if len(data) not in (1, 8):
        raise ProtocolError(f"control-mode frame: expected 1 or 8 data bytes, got {len(data)}")
    return data[0]


@dataclass(frozen=True)
class ScoutStatus:
    """System status, frame 0x211.

    Attributes:
        vehicle_state: 0 normal, 1 e-stop, 2 exception.
        control_mode: 0 standby, 1 CAN, 2 UART, 3 RC.
        battery_voltage: [V].
        error_code: bit field, see :data:`ERROR_BITS`.
        count: rolling counter 0..255.
    """

    vehicle_state: int = VEHICLE_NORMAL
    control_mode: int = CONTROL_STANDBY
    battery_voltage: float = 0.0
    error_code: int = 0
    count: int = 0

    @property
    def estop(self) -> bool:
        """True while the emergency stop is active."""
        return self.vehicle_state == VEHICLE_ESTOP

    @property
    def errors(self) -> tuple[str, ...]:
        """Names of the error bits set (unknown bits as hex)."""
        names = [name for bit, name in ERROR_BITS.items() if self.error_code & bit]
        unknown = self.error_code & ~sum(ERROR_BITS)
        if unknown:
            names.append(f"unknown bits {unknown:#06x}")
        return tuple(names)


def encode_status(status: ScoutStatus) -> bytes:
    """The 8 data bytes of 0x211."""
    volts = round(status.battery_voltage * 10.0)
    try:
        return _STATUS.pack(
            status.vehicle_state, status.control_mode, volts, status.error_code, 0, status.count
        )
    except struct.error as err:
        raise InvalidInputError("ScoutStatus", f"a field is out of range: {err}") from err


def decode_status(data: bytes) -> ScoutStatus:
    """Decode the 8 data bytes of 0x211."""
    state, mode, volts, error, _, count = _STATUS.unpack(_length(data, 8, "status frame 0x211"))
    return ScoutStatus(state, mode, volts / 10.0, error, count)


def encode_odometry(left: float, right: float) -> bytes:
    """The 8 data bytes of 0x311 for wheel odometers ``left``, ``right`` [m]."""
    units = [round(float(v) * 1000.0) for v in (left, right)]
    if not all(-(2**31) <= u < 2**31 for u in units):
        raise InvalidInputError("odometry", f"{left}, {right} m is outside the int32 range")
    return _ODOMETRY.pack(*units)


def decode_odometry(data: bytes) -> tuple[float, float]:
    """(left, right) wheel odometers of 0x311 [m]."""
    left, right = _ODOMETRY.unpack(_length(data, 8, "odometry frame 0x311"))
    return (left / 1000.0, right / 1000.0)


@dataclass(frozen=True)
class MotorSpeed:
    """Motor high-speed feedback, frames 0x251-0x254: speed [rpm], current [A], pulse count."""

    rpm: int
    current: float
    pulses: int


def decode_motor_speed(data: bytes) -> MotorSpeed:
    """Decode the 8 data bytes of 0x251-0x254."""
    rpm, current, pulses = _MOTOR_SPEED.unpack(_length(data, 8, "motor speed frame"))
    return MotorSpeed(rpm, current / 10.0, pulses)


def encode_motor_speed(speed: MotorSpeed) -> bytes:
    """The 8 data bytes of 0x251-0x254."""
    try:
        return _MOTOR_SPEED.pack(speed.rpm, round(speed.current * 10.0), speed.pulses)
    except struct.error as err:
        raise InvalidInputError("MotorSpeed", f"a field is out of range: {err}") from err


__all__ = [
    "CONTROL_CAN",
    "CONTROL_MODE_ID",
    "CONTROL_MODE_NAMES",
    "CONTROL_RC",
    "CONTROL_STANDBY",
    "CONTROL_UART",
    "ERROR_BITS",
    "MOTION_COMMAND_ID",
    "MOTION_FEEDBACK_ID",
    "MOTOR_SPEED_IDS",
    "ODOMETRY_ID",
    "SCOUT_MINI_LIMITS",
    "SYSTEM_STATUS_ID",
    "V1_IDS",
    "VEHICLE_ESTOP",
    "VEHICLE_EXCEPTION",
    "VEHICLE_NORMAL",
    "VEHICLE_STATE_NAMES",
    "MotorSpeed",
    "ScoutStatus",
    "decode_control_mode",
    "decode_motion",
    "decode_motion_feedback",
    "decode_motor_speed",
    "decode_odometry",
    "decode_status",
    "encode_control_mode",
    "encode_motion",
    "encode_motion_feedback",
    "encode_motor_speed",
    "encode_odometry",
    "encode_status",
    "load_python_can",
]
