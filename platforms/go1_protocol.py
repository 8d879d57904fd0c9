"""Unitree Go1 high-level UDP protocol: HighCmd/HighState codec and CRC (unitree_legged_sdk 3.8).

Byte layouts, CRC and its "encryption" follow ``docs/protocols.md`` (section 2): little-endian,
packed; HighCmd is 129 bytes with a plain CRC, HighState 1087 bytes with an encrypted CRC.

The CRC is CRC-32/MPEG-2 (polynomial 0x04C11DB7, initial value 0xFFFFFFFF, no reflection, no
final XOR) over the packet's 32-bit little-endian words with each word's bytes reversed, i.e.
fed most-significant byte first, as Unitree's ``crc32_core`` does.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass, fields

from safety_filter.exceptions import ChecksumError, InvalidInputError, ProtocolError

from .base import VelocityLimits

HEAD = b"\xfe\xef"
#: levelFlag of a high-level packet; some firmware also accepts 0x00.
HIGH_LEVEL = 0xEE
ACCEPTED_LEVEL_FLAGS = (HIGH_LEVEL, 0x00)

#: HighCmd.mode values (SDK comments).
MODE_NAMES: dict[int, str] = {
    0: "idle",
    1: "force_stand",
    2: "walk",
    3: "position_walk",
    4: "path",
    5: "stand_down",
    6: "stand_up",
    7: "damping",
    8: "recovery_stand",
    9: "backflip",
    10: "jump_yaw",
    11: "straight_hand",
}
MODE_IDLE, MODE_FORCE_STAND, MODE_WALK = 0, 1, 2

#: HighCmd.gaitType values (SDK comments).
GAIT_NAMES: dict[int, str] = {
    0: "idle",
    1: "trot",
    2: "trot_running",
    3: "climb_stair",
    4: "trot_obstacle",
}
GAIT_IDLE, GAIT_TROT = 0, 1

#: Body-velocity ranges of the walking gaits (SDK comments). Only vx is documented for trot
#: running; its vy and yaw ranges are taken from trot. Gait 4 (trot obstacle) has none documented.
GAIT_LIMITS: dict[int, VelocityLimits] = {
    1: VelocityLimits(vx=(-1.1, 1.5), vy=(-1.0, 1.0), wz=(-4.0, 4.0)),
    2: VelocityLimits(vx=(-2.5, 3.5), vy=(-1.0, 1.0), wz=(-4.0, 4.0)),
    3: VelocityLimits(vx=(-0.2, 0.25), vy=(-0.15, 0.15), wz=(-0.7, 0.7)),
}

#: XOR key of the HighState CRC "encryption" (with an 8-bit rotation).
CRC_KEY = 0xEDCAB9DE

# HighCmd, 129 bytes: head, levelFlag, frameReserve, SN[2], version[2], bandWidth, mode, gaitType,
# speedLevel, footRaiseHeight, bodyHeight, position[2], euler[3], velocity[2], yawSpeed,
# bms (off byte + 3 reserved), led[4] RGB, wirelessRemote[40], reserve, crc.
_HIGH_CMD = struct.Struct("<2sBB2I2IHBBBff2f3f2ffB3s12s40sII")
# HighState, 1087 bytes: head, levelFlag, frameReserve, SN[2], version[2], bandWidth,
# imu (quaternion[4], gyroscope[3], accelerometer[3], rpy[3], temperature i8), motorState[20]
# (38 bytes each, kept raw), bms (version_h, version_l, bms_status, SOC, current i32, cycle u16,
# BQ_NTC i8[2], MCU_NTC i8[2], cell_vol u16[10]), footForce i16[4], footForceEst i16[4], mode,
# progress, gaitType, footRaiseHeight, position[3], bodyHeight, velocity[3], yawSpeed,
# rangeObstacle[4], footPosition2Body[12], footSpeed2Body[12], wirelessRemote[40], reserve, crc.
_HIGH_STATE = struct.Struct("<2sBB2I2IH4f3f3f3fb760sBBBBiH2b2b10H4h4hBfBf3ff3ff4f12f12f40sII")
HIGH_CMD_SIZE = _HIGH_CMD.size
HIGH_STATE_SIZE = _HIGH_STATE.size


# Each byte with its 8 bits reversed: turns the non-reflected CRC into zlib's reflected CRC-32.
_BIT_REVERSED = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_core(data: bytes) -> int:
    """Unitree's CRC of ``data`` (length a multiple of 4): CRC-32/MPEG-2 over byte-reversed words.

    CRC-32/MPEG-2 (polynomial 0x04C11DB7, initial value 0xFFFFFFFF, MSB first, no final XOR) is
    computed with zlib's reflected CRC-32 (same polynomial, bit-reversed): feed it every byte with
    its bits reversed, undo zlib's final XOR, and bit-reverse the 32-bit result. This runs in C
    (about 100 times faster than a Python table loop, which matters at 500 packets/s).
    See :func:`packet_crc` for the part of a packet it covers.
    """
    if len(data) % 4:
        raise InvalidInputError("data", f"length must be a multiple of 4, got {len(data)}")
    words = len(data) // 4
    msb_first = struct.pack(f">{words}I", *struct.unpack(f"<{words}I", data))
    reflected = zlib.crc32(msb_first.translate(_BIT_REVERSED)) ^ 0xFFFFFFFF
    return int(f"{reflected:032b}"[::-1], 2)


def packet_crc(packet: bytes) -> int:
    """The plain CRC of a HighCmd or HighState: over its first ``len // 4 - 1`` words.

    That is bytes 0..123 of a HighCmd and 0..1079 of a HighState (the SDK's
    ``crc32_core(p, (sizeof(T) >> 2) - 1)``); the CRC itself sits in the last 4 bytes.
    """
    return crc32_core(packet[: (len(packet) // 4 - 1) * 4])


def encrypt_crc(crc: int) -> int:
    """The CRC as a Go1 writes it into HighState: rotr32(crc XOR key, 8)."""
    value = (crc ^ CRC_KEY) & 0xFFFFFFFF
    return ((value >> 8) | (value << 24)) & 0xFFFFFFFF


def decrypt_crc(value: int) -> int:
    """Inverse of :func:`encrypt_crc`: rotl32(value, 8) XOR key."""
    rotated = ((value << 8) | (value >> 24)) & 0xFFFFFFFF
    return rotated ^ CRC_KEY


def _finite(name: str, value: float) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise InvalidInputError(name, f"must be finite, got {value!r}")
    return number


def _byte_choice(name: str, value: int, allowed: range | tuple[int, ...]) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value not in allowed:
        raise InvalidInputError(name, f"must be one of {list(allowed)}, got {value!r}")
    return value


@dataclass(frozen=True)
class HighCmd:
    """The fields of a HighCmd packet this library reads (as the simulated Go1 sees them).

    Attributes:
        level_flag: 0xEE (high level) or 0x00.
        mode: see :data:`MODE_NAMES`.
        gait_type: see :data:`GAIT_NAMES`.
        foot_raise_height: delta [m]. body_height: delta [m].
        euler: roll, pitch, yaw posture in stand mode [rad].
        velocity: (vx, vy) body frame [m/s]. yaw_speed: [rad/s].
        bms_off: byte 65 (0xA5 would switch the battery off; this library always sends 0).
    """

    level_flag: int
    mode: int
    gait_type: int
    foot_raise_height: float
    body_height: float
    euler: tuple[float, float, float]
    velocity: tuple[float, float]
    yaw_speed: float
    bms_off: int


def pack_high_cmd(
    *,
    mode: int = MODE_IDLE,
    gait_type: int = GAIT_IDLE,
    vx: float = 0.0,
    vy: float = 0.0,
    yaw_speed: float = 0.0,
    body_height: float = 0.0,
    level_flag: int = HIGH_LEVEL,
) -> bytes:
    """A 129-byte HighCmd with the plain CRC; every other field zero (the battery byte included).

    Args:
        mode: 0..11, see :data:`MODE_NAMES`.
        gait_type: 0..4, see :data:`GAIT_NAMES`.
        vx: forward speed [m/s]. vy: leftward speed [m/s]. yaw_speed: [rad/s].
        body_height: body height delta [m] (SDK range -0.13..0.03).
        level_flag: 0xEE or 0x00.
    """
    body = _HIGH_CMD.pack(
        HEAD,
        _byte_choice("level_flag", level_flag, ACCEPTED_LEVEL_FLAGS),
        0,
        0,
        0,
        0,
        0,
        0,
        _byte_choice("mode", mode, range(len(MODE_NAMES))),
        _byte_choice("gait_type", gait_type, range(len(GAIT_NAMES))),
        0,
        0.0,
        _finite("body_height", body_height),
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        _finite("vx", vx),
        _finite("vy", vy),
        _finite("yaw_speed", yaw_speed),
        0,
        bytes(3),
        bytes(12),
        bytes(40),
        0,
        0,
    )[:-4]
    return body + struct.pack("<I", packet_crc(body + bytes(4)))


def _check(data: bytes, size: int, what: str) -> bytes:
    data = bytes(data)
    if len(data) != size:
        raise ProtocolError(f"{what}: expected {size} bytes, got {len(data)}")
    if data[:2] != HEAD:
        raise ProtocolError(f"{what}: bad head {data[:2].hex(' ')}, expected fe ef")
    return data


def parse_high_cmd(data: bytes) -> HighCmd:
    """Decode a HighCmd (plain CRC checked).

    Raises:
        ProtocolError: bad length, head or levelFlag.
        ChecksumError: the CRC does not match (a :class:`ProtocolError`).
    """
    data = _check(data, HIGH_CMD_SIZE, "HighCmd")
    (stored,) = struct.unpack_from("<I", data, HIGH_CMD_SIZE - 4)
    computed = packet_crc(data)
    if stored != computed:
        raise ChecksumError(f"HighCmd: CRC {stored:#010x} != computed {computed:#010x}")
    v = _HIGH_CMD.unpack(data)
    if v[1] not in ACCEPTED_LEVEL_FLAGS:
        raise ProtocolError(f"HighCmd: levelFlag {v[1]:#04x} is not high level (0xee or 0x00)")
    return HighCmd(
        level_flag=v[1],
        mode=v[8],
        gait_type=v[9],
        foot_raise_height=v[11],
        body_height=v[12],
        euler=(v[15], v[16], v[17]),
        velocity=(v[18], v[19]),
        yaw_speed=v[20],
        bms_off=v[21],
    )


@dataclass(frozen=True)
class HighState:
    """A Go1 HighState packet, every field (motor states kept as raw bytes).

    Units: quaternion (w, x, y, z); gyroscope [rad/s]; accelerometer [m/s^2]; rpy [rad];
    temperature [°C]; battery_soc [%]; battery_current [mA]; cell_voltages [mV]; foot forces raw;
    progress; foot_raise_height, body_height [m]; position (odometry, drifts) [m]; velocity
    (forward, sideways, rotation) body frame [m/s]; yaw_speed [rad/s]; range_obstacle [m];
    foot positions [m] and speeds [m/s] in the body frame, 4 legs x (x, y, z).
    """

    level_flag: int = HIGH_LEVEL
    frame_reserve: int = 0
    sn: tuple[int, int] = (0, 0)
    version: tuple[int, int] = (0, 0)
    bandwidth: int = 0
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    gyroscope: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accelerometer: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    temperature: int = 0
    motor_state: bytes = bytes(760)
    bms_version: tuple[int, int] = (0, 0)
    bms_status: int = 0
    battery_soc: int = 0
    battery_current: int = 0
    battery_cycles: int = 0
    bq_ntc: tuple[int, int] = (0, 0)
    mcu_ntc: tuple[int, int] = (0, 0)
    cell_voltages: tuple[int, ...] = (0,) * 10
    foot_force: tuple[int, int, int, int] = (0, 0, 0, 0)
    foot_force_est: tuple[int, int, int, int] = (0, 0, 0, 0)
    mode: int = MODE_IDLE
    progress: float = 0.0
    gait_type: int = GAIT_IDLE
    foot_raise_height: float = 0.0
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_height: float = 0.0
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_speed: float = 0.0
    range_obstacle: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    foot_position_to_body: tuple[float, ...] = (0.0,) * 12
    foot_speed_to_body: tuple[float, ...] = (0.0,) * 12
    wireless_remote: bytes = bytes(40)
    reserve: int = 0


# Number of struct items each HighState field spans, in packet order (head and crc excluded).
_STATE_WIDTHS = {
    "sn": 2,
    "version": 2,
    "quaternion": 4,
    "gyroscope": 3,
    "accelerometer": 3,
    "rpy": 3,
    "bms_version": 2,
    "bq_ntc": 2,
    "mcu_ntc": 2,
    "cell_voltages": 10,
    "foot_force": 4,
    "foot_force_est": 4,
    "position": 3,
    "velocity": 3,
    "range_obstacle": 4,
    "foot_position_to_body": 12,
    "foot_speed_to_body": 12,
}
# The dataclass lists the fields in packet order.
_STATE_ORDER = [f.name for f in fields(HighState)]


def pack_high_state(state: HighState, *, encrypt: bool = True) -> bytes:
    """A 1087-byte HighState; its CRC encrypted as a Go1 sends it (plain if ``encrypt=False``)."""
    items: list[object] = [HEAD]
    for name in _STATE_ORDER:
        value = getattr(state, name)
        width = _STATE_WIDTHS.get(name)
        if width is None:
            items.append(value)
        else:
            if len(value) != width:
                raise InvalidInputError(f"HighState.{name}", f"expected {width} items")
            items.extend(value)
    items.append(0)
    try:
        body = _HIGH_STATE.pack(*items)[:-4]
    except struct.error as err:
        raise InvalidInputError(
            "HighState", f"a field is out of its C type's range: {err}"
        ) from err
    crc = packet_crc(body + bytes(4))
    return body + struct.pack("<I", encrypt_crc(crc) if encrypt else crc)


def parse_high_state(data: bytes, *, encrypted: bool = True) -> HighState:
    """Decode a HighState, checking its CRC (encrypted, as a Go1 sends it, unless told otherwise).

    Raises:
        ProtocolError: bad length or head.
        ChecksumError: the CRC does not match (a :class:`ProtocolError`).
    """
    data = _check(data, HIGH_STATE_SIZE, "HighState")
    (stored,) = struct.unpack_from("<I", data, HIGH_STATE_SIZE - 4)
    crc = decrypt_crc(stored) if encrypted else stored
    computed = packet_crc(data)
    if crc != computed:
        kind = "decrypted CRC" if encrypted else "CRC"
        raise ChecksumError(f"HighState: {kind} {crc:#010x} != computed {computed:#010x}")
    items = _HIGH_STATE.unpack(data)[1:-1]
    values = {}
    index = 0
    for name in _STATE_ORDER:
        width = _STATE_WIDTHS.get(name)
        if width is None:
            values[name] = items[index]
            index += 1
        else:
            values[name] = tuple(items[index : index + width])
            index += width
    return HighState(**values)


__all__ = [
    "ACCEPTED_LEVEL_FLAGS",
    "GAIT_LIMITS",
    "GAIT_NAMES",
    "GAIT_TROT",
    "HEAD",
    "HIGH_CMD_SIZE",
    "HIGH_LEVEL",
    "HIGH_STATE_SIZE",
    "MODE_FORCE_STAND",
    "MODE_IDLE",
    "MODE_NAMES",
    "MODE_WALK",
    "HighCmd",
    "HighState",
    "crc32_core",
    "decrypt_crc",
    "encrypt_crc",
    "pack_high_cmd",
    "pack_high_state",
    "packet_crc",
    "parse_high_cmd",
    "parse_high_state",
]
