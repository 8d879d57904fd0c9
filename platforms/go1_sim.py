"""A simulated Unitree Go1: a UDP server on loopback that speaks the high-level protocol.

It accepts HighCmd packets (levelFlag 0xEE or 0x00), rejects and counts bad CRCs, integrates the
commanded body velocity into a planar pose, and answers every accepted command with a HighState
carrying the encrypted CRC, sent to the command's source address (as the robot does).

Mode semantics: mode 2 (walk) with a walking gait moves at the commanded velocity, clamped to that
gait's ranges; every other mode, or gait 0 (idle), stands still. Like the real SDK the robot has
no command watchdog of its own: it keeps the last command until told otherwise.
"""

from __future__ import annotations

import dataclasses
import math
import random
import socket
import time
from typing import Any, cast

from safety_filter.exceptions import ChecksumError, InvalidInputError, ProtocolError
from safety_filter.types import Command

from .go1_protocol import (
    GAIT_LIMITS,
    GAIT_NAMES,
    MODE_WALK,
    HighCmd,
    HighState,
    pack_high_state,
    parse_high_cmd,
)
from .simulated_robot import SimulatedRobot

#: Receive timeout of the server loop; also the pose integration step while no packet arrives [s].
_POLL = 0.005


class SimulatedGo1(SimulatedRobot):
    """A Go1 on ``host:port`` (port 0 picks a free one; see :attr:`address`).

    Args:
        host: address to listen on (loopback by default).
        port: UDP port, 0 for any free port.
        drop_fraction: share of incoming packets lost on the wire, in [0, 1).
        corrupt_fraction: share of replies sent with a wrong CRC, in [0, 1).
        seed: seed of the packet-loss and corruption draws.
        battery_percent: state of charge reported in HighState [%].

    Use as a context manager, or call :meth:`start` and :meth:`close`.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 0,
        *,
        drop_fraction: float = 0.0,
        corrupt_fraction: float = 0.0,
        seed: int = 0,
        battery_percent: int = 90,
    ) -> None:
        for name, value in (
            ("drop_fraction", drop_fraction),
            ("corrupt_fraction", corrupt_fraction),
        ):
            if not (isinstance(value, (int, float)) and 0.0 <= value < 1.0):
                raise InvalidInputError(name, f"must be in [0, 1), got {value!r}")
        self._bind = (host, port)
        self._drop_fraction = float(drop_fraction)
        self._corrupt_fraction = float(corrupt_fraction)
        self._random = random.Random(seed)
        self._battery = int(battery_percent)
        super().__init__()
        self._socket: socket.socket | None = None
        self._pose = (0.0, 0.0, 0.0)
        self._velocity = (0.0, 0.0, 0.0)
        self._last: HighCmd | None = None
        self._silent = False
        self._overrides: dict[str, Any] = {}
        self.crc_errors = 0
        self.malformed = 0
        self.packets_received = 0
        self.packets_dropped = 0
        self.replies_sent = 0
        self.replies_corrupted = 0

    # -- lifecycle (start, close, context manager: SimulatedRobot) -----------------------------

    def _open(self) -> None:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(self._bind)
            sock.settimeout(_POLL)
        except OSError:
            sock.close()
            raise
        self._socket = sock

    def _close_transport(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    # -- observation and fault injection ---------------------------------------------------------

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the robot listens on."""
        if self._socket is None:
            raise RuntimeError("SimulatedGo1 is not started")
        return self._socket.getsockname()[:2]

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) in the world frame the robot started in [m, m, rad]."""
        with self._lock:
            return self._pose

    @property
    def velocity(self) -> tuple[float, float, float]:
        """The body velocity (vx, vy, wz) it is moving at [m/s, m/s, rad/s]."""
        with self._lock:
            return self._velocity

    @property
    def last_command(self) -> HighCmd | None:
        """The latest accepted HighCmd, None before any."""
        with self._lock:
            return self._last

    @property
    def silent(self) -> bool:
        """True while the robot stops answering (it still receives and obeys commands)."""
        return self._silent

    @silent.setter
    def silent(self, value: bool) -> None:
        self._silent = bool(value)

    def set_state_fields(self, **fields: object) -> None:
        """Report these HighState fields in every reply instead of the simulated ones (a faulty
        robot: e.g. ``velocity=(math.nan, 0.0, 0.0)``, ``mode=200``, ``level_flag=0x55``); no
        arguments restores them. The CRC stays valid."""
        unknown = set(fields) - {f.name for f in dataclasses.fields(HighState)}
        if unknown:
            raise InvalidInputError("fields", f"not HighState fields: {sorted(unknown)}")
        with self._lock:
            self._overrides = dict(fields)

    # -- server --------------------------------------------------------------------------------

    def _serve(self) -> None:
        sock = cast(socket.socket, self._socket)  # set by _open, before the server starts
        last = time.monotonic()
        while not self._stop.is_set():
            try:
                data, source = sock.recvfrom(4096)
            except TimeoutError:
                data = None
            now = time.monotonic()
            self._integrate(now - last)
            last = now
            if data is None:
                continue
            if self._drop_fraction and self._random.random() < self._drop_fraction:
                self.packets_dropped += 1
                continue
            try:
                command = parse_high_cmd(data)
            except ChecksumError:
                self.crc_errors += 1
                continue
            except ProtocolError:
                self.malformed += 1
                continue
            try:
                self._obey(command)
            except InvalidInputError:  # a non-finite speed: a real robot would not move on it
                self.malformed += 1
                continue
            self.packets_received += 1
            if not self._silent:
                reply = self._high_state()
                if self._corrupt_fraction and self._random.random() < self._corrupt_fraction:
                    reply = reply[:-4] + bytes(b ^ 0xFF for b in reply[-4:])
                    self.replies_corrupted += 1
                sock.sendto(reply, source)
                self.replies_sent += 1

    def _obey(self, command: HighCmd) -> None:
        limits = GAIT_LIMITS.get(command.gait_type)
        if command.mode == MODE_WALK and limits is not None:
            moving, _ = limits.clamp(Command(*command.velocity, command.yaw_speed))
            vx, vy, wz = moving.as_tuple()
        else:
            vx = vy = wz = 0.0
        with self._lock:
            self._last = command
            self._velocity = (vx, vy, wz)

    def _integrate(self, dt: float) -> None:
        with self._lock:
            x, y, yaw = self._pose
            vx, vy, wz = self._velocity
            mid = yaw + 0.5 * wz * dt
            c, s = math.cos(mid), math.sin(mid)
            self._pose = (x + (c * vx - s * vy) * dt, y + (s * vx + c * vy) * dt, yaw + wz * dt)

    def _high_state(self) -> bytes:
        with self._lock:
            x, y, yaw = self._pose
            vx, vy, wz = self._velocity
            command = self._last
            overrides = self._overrides
        state = HighState(
            quaternion=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)),
            gyroscope=(0.0, 0.0, wz),
            accelerometer=(0.0, 0.0, 9.81),
            rpy=(0.0, 0.0, math.remainder(yaw, math.tau)),
            battery_soc=self._battery,
            mode=command.mode if command else 0,
            gait_type=command.gait_type if command and command.gait_type in GAIT_NAMES else 0,
            position=(x, y, 0.0),
            velocity=(vx, vy, 0.0),
            yaw_speed=wz,
        )
        return pack_high_state(dataclasses.replace(state, **overrides))


__all__ = ["SimulatedGo1"]
