"""A simulated AgileX Scout Mini on a python-can bus (``virtual`` in tests), protocol V2.

Like the base it powers up in standby and ignores 0x111 until 0x421 selects CAN control; it stops
by itself when no 0x111 arrives for 500 ms; it publishes 0x211 (status) every 100 ms and 0x221
(motion feedback) and 0x311 (wheel odometry) every 20 ms from its integrated motion. It moves at
the commanded speeds (clamped to the hardware limits) with no lag, as a unicycle.

Faults can be injected: an e-stop or any other vehicle state (the base stops and reports it),
error bits (reported; the base keeps obeying, so a test sees what the client sends), the RC
transmitter taking over, and V1 firmware (only 0x151 frames are sent, V2 frames are ignored).
"""

from __future__ import annotations

import math
import time
from typing import Any

from safety_filter.exceptions import ProtocolError
from safety_filter.types import Command

from .scout_mini_protocol import (
    CONTROL_CAN,
    CONTROL_MODE_ID,
    CONTROL_RC,
    CONTROL_STANDBY,
    MOTION_COMMAND_ID,
    MOTION_FEEDBACK_ID,
    ODOMETRY_ID,
    SCOUT_MINI_LIMITS,
    SYSTEM_STATUS_ID,
    VEHICLE_ESTOP,
    VEHICLE_NORMAL,
    ScoutStatus,
    decode_control_mode,
    decode_motion,
    encode_motion_feedback,
    encode_odometry,
    encode_status,
    load_python_can,
)
from .simulated_robot import SimulatedRobot

#: The base stops when no 0x111 arrives for this long [s].
COMMAND_TIMEOUT = 0.5
#: Publication periods of 0x221/0x311 and of 0x211 [s].
MOTION_PERIOD = 0.02
STATUS_PERIOD = 0.1
#: V1 firmware's system-status frame id.
V1_STATUS_ID = 0x151


class SimulatedScoutMini(SimulatedRobot):
    """A Scout Mini on ``channel`` of ``interface``.

    Args:
        channel: bus channel; use a unique name per test with the ``virtual`` interface.
        interface: python-can interface.
        battery_voltage: reported battery voltage [V].
        track_width: wheel track used for the 0x311 wheel odometers [m] (a simulation value).
        protocol_v1: behave as V1 firmware (send 0x151, ignore V2 frames).
    """

    def __init__(
        self,
        channel: str,
        interface: str = "virtual",
        *,
        battery_voltage: float = 25.2,
        track_width: float = 0.49,
        protocol_v1: bool = False,
    ) -> None:
        self._channel, self._interface = channel, interface
        self._battery = float(battery_voltage)
        self._track = float(track_width)
        self._v1 = bool(protocol_v1)
        super().__init__()
        self._bus: Any = None  # a can.BusABC while open
        self._pose = (0.0, 0.0, 0.0)
        self._wheels = (0.0, 0.0)
        self._commanded = (0.0, 0.0)
        self._commanded_at = -math.inf
        self._velocity = (0.0, 0.0)
        self._control_mode = CONTROL_STANDBY
        self._vehicle_state = VEHICLE_NORMAL
        self._error_code = 0
        self._count = 0
        self.last_command: tuple[float, float] | None = None
        self.frames_received = 0
        self.bad_frames = 0
        self.error_frames = 0

    # -- lifecycle (start, close, context manager: SimulatedRobot) -----------------------------

    def _open(self) -> None:
        can = load_python_can()
        self._bus = can.Bus(channel=self._channel, interface=self._interface)
        self._message = can.Message

    def _close_transport(self) -> None:
        if self._bus is not None:
            self._bus.shutdown()
            self._bus = None

    # -- observation and fault injection ---------------------------------------------------------

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) in the world frame the base started in [m, m, rad]."""
        with self._lock:
            return self._pose

    @property
    def velocity(self) -> tuple[float, float]:
        """(linear [m/s], angular [rad/s]) the base moves at."""
        with self._lock:
            return self._velocity

    @property
    def control_mode(self) -> int:
        """0 standby, 1 CAN, 3 RC."""
        with self._lock:
            return self._control_mode

    def set_estop(self, active: bool = True) -> None:
        """Press (or release) the emergency stop: the base stops and reports state 1."""
        self.set_vehicle_state(VEHICLE_ESTOP if active else VEHICLE_NORMAL)

    def set_vehicle_state(self, state: int) -> None:
        """Report 0x211 vehicle state ``state`` (0-255; 0 normal); the base moves only in 0."""
        with self._lock:
            self._vehicle_state = int(state)

    def set_error(self, code: int) -> None:
        """Report the 0x211 error-code bits ``code`` (0 clears)."""
        with self._lock:
            self._error_code = int(code)

    def set_rc_override(self, active: bool = True) -> None:
        """The RC transmitter takes control (mode 3); on release the base returns to standby."""
        with self._lock:
            self._control_mode = CONTROL_RC if active else CONTROL_STANDBY

    # -- robot ---------------------------------------------------------------------------------

    def _serve(self) -> None:
        now = time.monotonic()
        last, next_motion, next_status = now, now, now
        while not self._stop.is_set():
            message = self._bus.recv(max(0.0, min(next_motion, next_status) - now))
            now = time.monotonic()
            if message is not None:
                self._handle(message, now)
            self._integrate(now, now - last)
            last = now
            if now >= next_motion:
                next_motion = max(next_motion + MOTION_PERIOD, now)
                self._publish_motion()
            if now >= next_status:
                next_status = max(next_status + STATUS_PERIOD, now)
                self._publish_status()

    def _handle(self, message, now: float) -> None:
        if message.is_error_frame:
            self.error_frames += 1
            return
        if self._v1 or message.is_extended_id:
            return
        self.frames_received += 1
        try:
            if message.arbitration_id == CONTROL_MODE_ID:
                mode = decode_control_mode(message.data)
                with self._lock:
                    if self._control_mode != CONTROL_RC and mode in (CONTROL_STANDBY, CONTROL_CAN):
                        self._control_mode = mode
            elif message.arbitration_id == MOTION_COMMAND_ID:
                linear, angular = decode_motion(message.data)
                self.last_command = (linear, angular)
                limited, _ = SCOUT_MINI_LIMITS.clamp(Command(linear, 0.0, angular))
                with self._lock:
                    if self._control_mode == CONTROL_CAN:
                        self._commanded = (limited.vx, limited.wz)
                        self._commanded_at = now
        except ProtocolError:
            self.bad_frames += 1

    def _integrate(self, now: float, dt: float) -> None:
        with self._lock:
            obeying = (
                self._control_mode == CONTROL_CAN
                and self._vehicle_state == VEHICLE_NORMAL
                and now - self._commanded_at <= COMMAND_TIMEOUT
            )
            linear, angular = self._commanded if obeying else (0.0, 0.0)
            self._velocity = (linear, angular)
            x, y, yaw = self._pose
            mid = yaw + 0.5 * angular * dt
            self._pose = (
                x + linear * math.cos(mid) * dt,
                y + linear * math.sin(mid) * dt,
                yaw + angular * dt,
            )
            left, right = self._wheels
            half = 0.5 * self._track * angular
            self._wheels = (left + (linear - half) * dt, right + (linear + half) * dt)

    def _send(self, arbitration_id: int, data: bytes) -> None:
        self._bus.send(
            self._message(arbitration_id=arbitration_id, data=data, is_extended_id=False)
        )

    def _publish_motion(self) -> None:
        if self._v1:
            return
        with self._lock:
            linear, angular = self._velocity
            left, right = self._wheels
        self._send(MOTION_FEEDBACK_ID, encode_motion_feedback(linear, angular))
        self._send(ODOMETRY_ID, encode_odometry(left, right))

    def _publish_status(self) -> None:
        if self._v1:
            self._send(V1_STATUS_ID, bytes(8))
            return
        with self._lock:
            status = ScoutStatus(
                self._vehicle_state,
                self._control_mode,
                self._battery,
                self._error_code,
                self._count,
            )
            self._count = (self._count + 1) % 256
        self._send(SYSTEM_STATUS_ID, encode_status(status))


__all__ = ["COMMAND_TIMEOUT", "SimulatedScoutMini"]
