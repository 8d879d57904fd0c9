"""Go1 HighCmd/HighState codec and CRC, against docs/protocols.md section 2 (layouts, CRC)."""

from __future__ import annotations

import random
import struct

import pytest

from platforms.go1 import (
    HighState,
    crc32_core,
    decrypt_crc,
    encrypt_crc,
    pack_high_cmd,
    pack_high_state,
    packet_crc,
    parse_high_cmd,
    parse_high_state,
)
from safety_filter.exceptions import ChecksumError, InvalidInputError, ProtocolError


def reference_crc(data: bytes) -> int:
    """Unitree's crc32_core written out bit by bit: 32-bit LE words, MSB first, poly 0x04C11DB7."""
    crc = 0xFFFFFFFF
    for (word,) in struct.iter_unpack("<I", data):
        for bit in range(31, -1, -1):
            top = crc & 0x80000000
            crc = (crc << 1) & 0xFFFFFFFF
            if top ^ (((word >> bit) & 1) << 31):
                crc ^= 0x04C11DB7
    return crc


def test_published_crc_vector():
    # docs/protocols.md section 2: HighCmd with only head FE EF and levelFlag 0xEE: CRC 0xD8FC0F0B.
    packet = b"\xfe\xef\xee" + bytes(126)
    assert packet_crc(packet) == 0xD8FC0F0B
    assert pack_high_cmd() == packet[:-4] + struct.pack("<I", 0xD8FC0F0B)


def test_crc_matches_bitwise_reference_on_random_data():
    rng = random.Random(5)
    for words in (1, 2, 31, 270):
        data = bytes(rng.randrange(256) for _ in range(4 * words))
        assert crc32_core(data) == reference_crc(data)
    with pytest.raises(InvalidInputError):
        crc32_core(b"abc")


def test_crc_encryption_is_inverse_and_a_rotation():
    rng = random.Random(1)
    for value in [0, 0xFFFFFFFF, 0xD8FC0F0B] + [rng.getrandbits(32) for _ in range(100)]:
        assert decrypt_crc(encrypt_crc(value)) == value
    x = 0x12345678 ^ 0xEDCAB9DE
    assert encrypt_crc(0x12345678) == ((x >> 8) | (x << 24)) & 0xFFFFFFFF


def test_high_cmd_layout():
    packet = pack_high_cmd(mode=2, gait_type=1, vx=0.5, vy=-0.25, yaw_speed=1.5, body_height=-0.1)
    assert len(packet) == 129
    assert packet[:3] == b"\xfe\xef\xee"
    assert packet[22] == 2 and packet[23] == 1
    assert struct.unpack_from("<f", packet, 29)[0] == pytest.approx(-0.1)
    assert struct.unpack_from("<2f", packet, 53) == (0.5, -0.25)
    assert struct.unpack_from("<f", packet, 61)[0] == 1.5
    assert packet[65] == 0  # never 0xA5: that switches the battery off
    assert packet[66:125] == bytes(59)
    assert struct.unpack_from("<I", packet, 125)[0] == packet_crc(packet)
    assert pack_high_cmd(level_flag=0x00)[2] == 0x00


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mode": 12}, "mode"),
        ({"gait_type": 5}, "gait_type"),
        ({"level_flag": 0xFF}, "level_flag"),
        ({"vx": float("nan")}, "vx"),
        ({"yaw_speed": float("inf")}, "yaw_speed"),
        ({"mode": True}, "mode"),
    ],
)
def test_high_cmd_rejects_bad_fields(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        pack_high_cmd(**kwargs)


def test_high_cmd_round_trip_and_errors():
    packet = pack_high_cmd(mode=2, gait_type=3, vx=0.25, vy=0.125, yaw_speed=-0.5, level_flag=0)
    cmd = parse_high_cmd(packet)
    assert (cmd.mode, cmd.gait_type, cmd.level_flag) == (2, 3, 0)
    assert cmd.velocity == (0.25, 0.125) and cmd.yaw_speed == -0.5 and cmd.bms_off == 0
    corrupted = bytearray(packet)
    corrupted[53] ^= 0x01
    with pytest.raises(ChecksumError):
        parse_high_cmd(bytes(corrupted))
    with pytest.raises(ProtocolError, match="129 bytes"):
        parse_high_cmd(packet[:-1])
    with pytest.raises(ProtocolError, match="head"):
        parse_high_cmd(b"\x00\x00" + packet[2:])


def sample_state(rng: random.Random) -> HighState:
    def floats(n):  # float32-exact values so the round trip compares equal
        return tuple(rng.randrange(-1000, 1000) / 64 for _ in range(n))

    return HighState(
        sn=(7, 9),
        version=(3, 8),
        quaternion=floats(4),
        gyroscope=floats(3),
        accelerometer=floats(3),
        rpy=floats(3),
        temperature=-5,
        motor_state=bytes(rng.randrange(256) for _ in range(760)),
        bms_version=(1, 2),
        bms_status=3,
        battery_soc=87,
        battery_current=-1500,
        battery_cycles=42,
        bq_ntc=(25, 26),
        mcu_ntc=(30, -1),
        cell_voltages=tuple(range(3600, 3610)),
        foot_force=(1, 2, 3, -4),
        foot_force_est=(5, 6, 7, 8),
        mode=2,
        progress=0.5,
        gait_type=1,
        foot_raise_height=0.0625,
        position=floats(3),
        body_height=0.28125,
        velocity=floats(3),
        yaw_speed=0.75,
        range_obstacle=floats(4),
        foot_position_to_body=floats(12),
        foot_speed_to_body=floats(12),
        wireless_remote=bytes(range(40)),
        reserve=11,
    )


def test_high_state_round_trip_and_layout():
    state = sample_state(random.Random(3))
    packet = pack_high_state(state)
    assert len(packet) == 1087 and packet[:3] == b"\xfe\xef\xee"
    assert parse_high_state(packet) == state
    assert pack_high_state(parse_high_state(packet)) == packet
    # offsets from docs/protocols.md section 2
    assert struct.unpack_from("<3f", packet, 22 + 16 + 12 + 12) == state.rpy
    assert packet[75 : 75 + 760] == state.motor_state
    assert packet[835 + 3] == 87  # bms.SOC
    assert struct.unpack_from("<4h", packet, 869) == state.foot_force
    assert packet[885] == 2 and packet[890] == 1
    assert struct.unpack_from("<3f", packet, 895) == state.position
    assert struct.unpack_from("<3f", packet, 911) == state.velocity
    assert struct.unpack_from("<f", packet, 923)[0] == 0.75
    assert packet[1039:1079] == bytes(range(40))
    # the stored CRC is the encrypted one
    assert struct.unpack_from("<I", packet, 1083)[0] == encrypt_crc(packet_crc(packet))


def test_high_state_crc_checks():
    state = HighState(mode=1, battery_soc=50)
    plain = pack_high_state(state, encrypt=False)
    with pytest.raises(ChecksumError, match="decrypted"):
        parse_high_state(plain)  # a Go1 never sends a plain CRC
    assert parse_high_state(plain, encrypted=False) == state
    packet = bytearray(pack_high_state(state))
    packet[911] ^= 0x40
    with pytest.raises(ChecksumError):
        parse_high_state(bytes(packet))
    with pytest.raises(ProtocolError, match="1087 bytes"):
        parse_high_state(bytes(packet[:-2]))
    with pytest.raises(ProtocolError, match="head"):
        parse_high_state(b"\xef\xfe" + bytes(packet[2:]))


def test_high_state_rejects_out_of_range_fields():
    with pytest.raises(InvalidInputError):
        pack_high_state(HighState(battery_soc=300))
    with pytest.raises(InvalidInputError, match="position"):
        pack_high_state(HighState(position=(0.0, 0.0)))
