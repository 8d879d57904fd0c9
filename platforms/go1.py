"""Unitree Go1 platform: high-level UDP client, with an optional official-SDK backend.

The client sends a HighCmd every ``1 / rate_hz`` seconds (500 Hz by default, as the SDK examples
do): mode 2 (walk) with the configured gait while the command is non-zero, the stand mode (1,
force stand, by default; or 0) with zero velocity when it is zero. It reads every HighState the
robot answers with (CRC checked, encrypted as the robot sends it) for the measured velocity,
odometry, mode and battery.

A CRC-valid HighState is still judged before it is used: non-finite or implausible velocities
(see :meth:`VelocityLimits.implausible`), a non-finite position or attitude, a mode outside 0-11
or a levelFlag other than 0xEE/0x00 is a fault that stops motion; the packet's values are not
reported, and the fault latches until :meth:`Go1.clear_faults` (see :mod:`platforms.base`).

Two backends produce the same packets:

- ``backend="udp"`` (default): this library's codec (:mod:`platforms.go1_protocol`) on a socket.
- ``backend="sdk"``: Unitree's binding ``unitree_legged_sdk.robot_interface`` (extra ``go1-sdk``).

The codec and the simulated robot are re-exported here: ``pack_high_cmd``, ``parse_high_state``,
``SimulatedGo1`` and friends.
"""

from __future__ import annotations

import errno
import logging
import math
import socket
import threading
import time
from typing import Literal, cast

from safety_filter.exceptions import (
    InvalidInputError,
    MissingDependencyError,
    PlatformError,
    ProtocolError,
)
from safety_filter.types import Command

from .base import Fault, Feedback, Platform, VelocityLimits
from .go1_protocol import (
    ACCEPTED_LEVEL_FLAGS,
    GAIT_LIMITS,
    GAIT_NAMES,
    GAIT_TROT,
    HIGH_LEVEL,
    HIGH_STATE_SIZE,
    MODE_FORCE_STAND,
    MODE_IDLE,
    MODE_NAMES,
    MODE_WALK,
    HighCmd,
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
from .go1_sim import SimulatedGo1

logger = logging.getLogger(__name__)

#: Speeds below these are sent as a stand (``stand_mode``): the dog does not walk that slowly anyway
#: (about 0.1-0.2 m/s is the smallest speed that moves it) [m/s, rad/s].
STAND_BELOW = (1e-3, 1e-3)

Backend = Literal["udp", "sdk"]

#: errno values of a send that may succeed again (buffer full, network down or unreachable).
TRANSIENT_ERRNOS = frozenset(
    {errno.EAGAIN, errno.ENOBUFS, errno.ENETDOWN, errno.ENETUNREACH, errno.EHOSTUNREACH}
)

#: Packets read per cycle at most through the SDK backend (bounds the loop if the robot floods).
_SDK_MAX_READS = 64


class Go1(Platform):
    """A Unitree Go1 driven through its high-level UDP interface.

    Args:
        host: the robot's high-level address (192.168.12.1 over the dog's Wi-Fi).
        port: the robot's high-level UDP port.
        local_port: local UDP port to send from and receive on (the SDK uses 8080; 0 = any).
        local_host: local address to bind ("" = every interface).
        rate_hz: send rate [Hz] (the SDK's stated range is 100..1000).
        command_timeout: watchdog: zero velocity after this long without :meth:`send` [s].
        feedback_timeout: a ``feedback_timeout`` fault (zero velocity) after this long without a
            valid HighState [s].
        link_timeout: how long a transient send error (network unreachable, no buffer space:
            :data:`TRANSIENT_ERRNOS`) is retried before the sender thread fails [s].
        connect_timeout: :meth:`connect` fails when no HighState arrives within this [s].
        gait_type: walking gait for velocity commands (1 trot, 2 trot running, 3 climb stair).
        stand_mode: mode sent for zero velocity, during the handshake and on close: 1 (force
            stand, default) or 0 (idle, default stand).
        limits: the deployment's own velocity limits, intersected with the gait's ranges.
        backend: ``"udp"`` (this library's codec) or ``"sdk"`` (Unitree's binding).
        level_flag: 0xEE, or 0x00 for firmware that expects it (``"udp"`` backend only).
    """

    def __init__(
        self,
        host: str = "192.168.123.161",
        port: int = 8082,
        local_port: int = 8080,
        *,
        local_host: str = "",
        rate_hz: float = 500.0,
        command_timeout: float = 0.2,
        feedback_timeout: float = 0.25,
        connect_timeout: float = 1.0,
        link_timeout: float = 0.5,
        gait_type: int = GAIT_TROT,
        stand_mode: int = MODE_FORCE_STAND,
        limits: VelocityLimits | None = None,
        backend: Backend = "udp",
        level_flag: int = HIGH_LEVEL,
    ) -> None:
        if gait_type not in GAIT_LIMITS:
            raise InvalidInputError(
                "gait_type", f"must be a walking gait {sorted(GAIT_LIMITS)}, got {gait_type!r}"
            )
        if stand_mode not in (MODE_IDLE, MODE_FORCE_STAND):
            raise InvalidInputError("stand_mode", f"must be 0 or 1, got {stand_mode!r}")
        if backend not in ("udp", "sdk"):
            raise InvalidInputError("backend", f"must be 'udp' or 'sdk', got {backend!r}")
        gait_limits = GAIT_LIMITS[gait_type]
        super().__init__(
            rate_hz=rate_hz,
            command_timeout=command_timeout,
            feedback_timeout=feedback_timeout,
            limits=gait_limits if limits is None else gait_limits.intersect(limits),
            link_timeout=link_timeout,
        )
        if not (isinstance(connect_timeout, (int, float)) and connect_timeout > 0):
            raise InvalidInputError("connect_timeout", f"must be > 0, got {connect_timeout!r}")
        pack_high_cmd(level_flag=level_flag)  # validates level_flag
        self.host, self.port = host, int(port)
        self.local_host, self.local_port = local_host, int(local_port)
        self.connect_timeout = float(connect_timeout)
        self.gait_type = gait_type
        self.stand_mode = stand_mode
        self.backend = backend
        self.level_flag = level_flag
        self._link: _Link | None = None
        self._feedback_lock = threading.Lock()
        self._latest_state: HighState | None = None
        self._received_at: float | None = None
        self._state_faults: tuple[Fault, ...] = ()
        self._bad_packets = 0

    # -- Platform hooks ------------------------------------------------------------------------

    def _open(self) -> None:
        if self.backend == "sdk":
            link: _UdpLink | _SdkLink = _SdkLink(self.host, self.port, self.local_port)
        else:
            link = _UdpLink(self.host, self.port, self.local_host, self.local_port, self.level_flag)
        with self._feedback_lock:
            self._latest_state, self._received_at, self._bad_packets = None, None, 0
            self._state_faults = ()
        self._link = link
        deadline = time.monotonic() + self.connect_timeout
        try:
            while time.monotonic() < deadline:
                self._transmit(Command.zero())
                if self._received_at is not None:
                    return
                time.sleep(1.0 / self.rate_hz)
        except OSError as err:
            link.close()
            self._link = None
            raise PlatformError(f"Go1: cannot send to {self.host}:{self.port}: {err}") from err
        except BaseException:
            link.close()
            self._link = None
            raise
        link.close()
        self._link = None
        with self._feedback_lock:
            faults = self._state_faults
        if faults:
            raise PlatformError(
                f"Go1: no usable HighState from {self.host}:{self.port} within "
                f"{self.connect_timeout} s: {'; '.join(f.message for f in faults)}"
            )
        raise PlatformError(
            f"Go1: no HighState from {self.host}:{self.port} within {self.connect_timeout} s "
            f"(robot on, in high-level mode, and this computer on its network?)"
        )

    def _transmit(self, command: Command) -> None:
        """Read every HighState waiting, then send one HighCmd for ``command``."""
        for state, bad in cast("_Link", self._link).receive():
            faults = () if state is None else self._judge(state)
            with self._feedback_lock:
                if state is None:
                    self._bad_packets += bad
                    continue
                self._state_faults = faults
                if not faults:
                    self._latest_state, self._received_at = state, time.monotonic()
            self._latch(faults)
        if (
            abs(command.vx) < STAND_BELOW[0]
            and abs(command.vy) < STAND_BELOW[0]
            and (abs(command.wz) < STAND_BELOW[1])
        ):
            cast("_Link", self._link).send(self.stand_mode, 0, 0.0, 0.0, 0.0)
        else:
            cast("_Link", self._link).send(
                MODE_WALK, self.gait_type, command.vx, command.vy, command.wz
            )

    def _judge(self, state: HighState) -> tuple[Fault, ...]:
        """The faults a CRC-valid HighState reports (each stops motion and latches); () if it
        can be used."""
        faults = []
        if state.level_flag not in ACCEPTED_LEVEL_FLAGS:
            faults.append(
                Fault("invalid_level_flag", f"HighState levelFlag {state.level_flag:#04x}")
            )
        if state.mode not in MODE_NAMES:
            faults.append(Fault("invalid_mode", f"HighState mode {state.mode} (valid 0-11)"))
        velocity = (state.velocity[0], state.velocity[1], state.yaw_speed)
        reason = self.limits.implausible(velocity)
        if reason:
            faults.append(Fault("implausible_speed", f"HighState reports {reason}"))
        pose = (*state.position, *state.rpy)
        if not all(math.isfinite(v) for v in (*pose, state.velocity[2])):
            faults.append(
                Fault(
                    "invalid_state",
                    f"HighState position {state.position}, rpy {state.rpy}, velocity "
                    f"{state.velocity}: not all finite",
                )
            )
        return tuple(faults)

    def _feedback(self) -> Feedback:
        with self._feedback_lock:
            state, received_at, bad = self._latest_state, self._received_at, self._bad_packets
            faults = self._state_faults
        if state is None:
            return Feedback(mode="no feedback", faults=faults, bad_packets=bad)
        return Feedback(
            velocity=(state.velocity[0], state.velocity[1], state.yaw_speed),
            odometry=(state.position[0], state.position[1], state.rpy[2]),
            mode=MODE_NAMES.get(state.mode, f"mode {state.mode}"),
            battery_percent=float(state.battery_soc),
            faults=faults,
            received_at=received_at,
            bad_packets=bad,
        )

    def _is_transient(self, error: Exception) -> bool:
        return isinstance(error, OSError) and error.errno in TRANSIENT_ERRNOS

    def _close_transport(self) -> None:
        if self._link is not None:
            self._link.close()
            self._link = None

    @property
    def high_state(self) -> HighState | None:
        """The latest usable HighState (CRC-valid, no fault), every field (None before any)."""
        with self._feedback_lock:
            return self._latest_state


class _UdpLink:
    """This library's codec on a UDP socket."""

    def __init__(self, host: str, port: int, local_host: str, local_port: int, level_flag: int):
        try:
            self._peer = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)[0][4]
        except OSError as err:
            raise PlatformError(f"Go1: cannot resolve {host}:{port}: {err}") from err
        self._level_flag = level_flag
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind((local_host, local_port))
        except OSError as err:
            self._socket.close()
            raise PlatformError(f"Go1: cannot bind UDP {local_host}:{local_port}: {err}") from err
        self._socket.setblocking(False)

    def receive(self) -> list[tuple[HighState | None, int]]:
        """Every packet waiting: (state, 0) when valid, (None, 1) when rejected."""
        packets: list[tuple[HighState | None, int]] = []
        while True:
            try:
                data, source = self._socket.recvfrom(4096)
            except BlockingIOError:
                return packets
            if source[:2] != self._peer[:2]:
                continue  # not from the robot
            try:
                packets.append((parse_high_state(data), 0))
            except ProtocolError as err:
                logger.debug("Go1: rejected a state packet: %s", err)
                packets.append((None, 1))

    def send(self, mode: int, gait_type: int, vx: float, vy: float, wz: float) -> None:
        packet = pack_high_cmd(
            mode=mode, gait_type=gait_type, vx=vx, vy=vy, yaw_speed=wz, level_flag=self._level_flag
        )
        self._socket.sendto(packet, self._peer)

    def close(self) -> None:
        self._socket.close()


class _SdkLink:
    """Unitree's ``robot_interface`` binding (it packs, checks CRCs and owns the socket)."""

    def __init__(self, host: str, port: int, local_port: int) -> None:
        try:
            from unitree_legged_sdk import robot_interface
        except ImportError as err:
            raise MissingDependencyError(
                "unitree-legged-sdk", "go1-sdk", "the Go1 official SDK backend"
            ) from err
        self._udp = robot_interface.UDP(HIGH_LEVEL, local_port, host, port)
        self._cmd = robot_interface.HighCmd()
        self._state = robot_interface.HighState()
        self._udp.InitCmdData(self._cmd)

    def receive(self) -> list[tuple[HighState | None, int]]:
        """Every packet waiting. ``UDP.Recv()`` returns 0 for a valid state, -1 when nothing is
        waiting, other negative codes for a rejected packet (-3 bad CRC)."""
        packets: list[tuple[HighState | None, int]] = []
        for _ in range(_SDK_MAX_READS):
            code = self._udp.Recv()
            if code == -1:
                break
            if code != 0:
                packets.append((None, 1))
                continue
            self._udp.GetRecv(self._state)
            s = self._state
            packets.append(
                (
                    HighState(
                        mode=s.mode,
                        gait_type=s.gaitType,
                        position=tuple(s.position),
                        velocity=tuple(s.velocity),
                        yaw_speed=s.yawSpeed,
                        rpy=tuple(s.imu.rpy),
                        battery_soc=s.bms.SOC,
                    ),
                    0,
                )
            )
        return packets

    def send(self, mode: int, gait_type: int, vx: float, vy: float, wz: float) -> None:
        cmd = self._cmd
        cmd.mode, cmd.gaitType = mode, gait_type
        cmd.velocity = [vx, vy]
        cmd.yawSpeed = wz
        self._udp.SetSend(cmd)
        self._udp.Send()

    def close(self) -> None:
        """The binding closes its socket when the UDP object is released."""
        self._udp = None


#: The transport a Go1 talks through once open.
_Link = _UdpLink | _SdkLink


__all__ = [
    "GAIT_LIMITS",
    "GAIT_NAMES",
    "HIGH_STATE_SIZE",
    "MODE_NAMES",
    "STAND_BELOW",
    "TRANSIENT_ERRNOS",
    "Go1",
    "HighCmd",
    "HighState",
    "SimulatedGo1",
    "crc32_core",
    "decrypt_crc",
    "encrypt_crc",
    "pack_high_cmd",
    "pack_high_state",
    "packet_crc",
    "parse_high_cmd",
    "parse_high_state",
]
