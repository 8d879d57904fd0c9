"""AgileX Scout Mini platform: CAN protocol V2 client on python-can (extra ``can``).

:meth:`ScoutMini.connect` opens the bus (the interface must already be up: no shell commands),
selects CAN control with 0x421 and re-sends it until a 0x211 status confirms CAN mode, or fails
with a :class:`PlatformError` saying what the base reported. The sender thread then sends 0x111
(linear and angular speed) every 20 ms. A :class:`can.Notifier` parses 0x211, 0x221 and 0x311.

Faults that stop motion (0x111 with zero speeds is sent while they last): e-stop, vehicle
exception, an unknown vehicle state (3-255), any error bit, the RC transmitter or any mode other
than CAN (unknown modes 4-255 included), a 0x221 reporting an implausible speed (see
:meth:`VelocityLimits.implausible`; the frame is not used), stale status or motion feedback, V1
frames. All but the stale ones latch, from the first frame that shows them: the base stays
commanded to stop after they have gone until :meth:`ScoutMini.clear_faults`. CAN error frames are
counted and reported without stopping (the base stops by itself when our frames do not reach it
for 500 ms). Control lost to standby or the RC transmitter is not re-selected behind the
operator's back: reconnect, then clear the latch, to take it again. A base that speaks V1 (0x151)
is refused.

The codec and the simulated base are re-exported here: ``encode_motion``, ``decode_status``,
``ScoutStatus``, ``SimulatedScoutMini`` and friends.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

from safety_filter.exceptions import InvalidInputError, PlatformError, ProtocolError
from safety_filter.types import Command

from .base import Fault, Feedback, Platform, VelocityLimits
from .scout_mini_protocol import (
    CONTROL_CAN,
    CONTROL_MODE_ID,
    CONTROL_MODE_NAMES,
    CONTROL_RC,
    ERROR_BITS,
    MOTION_COMMAND_ID,
    MOTION_FEEDBACK_ID,
    ODOMETRY_ID,
    SCOUT_MINI_LIMITS,
    SYSTEM_STATUS_ID,
    V1_IDS,
    VEHICLE_ESTOP,
    VEHICLE_EXCEPTION,
    VEHICLE_STATE_NAMES,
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
    load_python_can,
)
from .scout_mini_sim import SimulatedScoutMini

logger = logging.getLogger(__name__)

#: Period of the 0x421 re-send while waiting for CAN control to be confirmed [s].
CONTROL_RETRY = 0.05
#: Longest wait for room in the transmit queue [s].
SEND_TIMEOUT = 0.01
#: CAN error frames stay reported for this long after the last one [s].
ERROR_FRAME_HOLD = 1.0
#: Longest gap integrated as one odometry step; longer gaps are not integrated [s].
_MAX_ODOMETRY_STEP = 0.1


class ScoutMini(Platform):
    """An AgileX Scout Mini on a CAN bus (protocol V2).

    Args:
        channel: CAN channel (``"can0"`` on the robot; a unique name with ``"virtual"``).
        interface: python-can interface (``"socketcan"``, ``"virtual"``, ...).
        rate_hz: 0x111 send rate [Hz] (the base needs >= 50 Hz).
        command_timeout: watchdog: zero speed after this long without :meth:`send` [s].
        feedback_timeout: a fault (zero speed) after this long without 0x221 [s].
        status_timeout: a fault (zero speed) after this long without 0x211 [s].
        connect_timeout: how long :meth:`connect` waits for CAN control to be confirmed [s].
        link_timeout: how long ``can.CanOperationError`` on send (e.g. transmit buffer full) is
            retried before the sender thread fails [s].
        limits: the deployment's own limits, intersected with the hardware's.
        bus_options: extra keyword arguments for ``can.Bus`` (e.g. ``bitrate``).
    """

    def __init__(
        self,
        channel: str = "can0",
        interface: str = "socketcan",
        *,
        rate_hz: float = 50.0,
        command_timeout: float = 0.2,
        feedback_timeout: float = 0.15,
        status_timeout: float = 0.5,
        connect_timeout: float = 1.0,
        link_timeout: float = 0.5,
        limits: VelocityLimits | None = None,
        bus_options: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(
            rate_hz=rate_hz,
            command_timeout=command_timeout,
            feedback_timeout=feedback_timeout,
            limits=SCOUT_MINI_LIMITS if limits is None else SCOUT_MINI_LIMITS.intersect(limits),
            link_timeout=link_timeout,
        )
        for name, value in (
            ("status_timeout", status_timeout),
            ("connect_timeout", connect_timeout),
        ):
            if not (isinstance(value, (int, float)) and value > 0):
                raise InvalidInputError(name, f"must be > 0, got {value!r}")
        self.channel, self.interface = channel, interface
        self.status_timeout = float(status_timeout)
        self.connect_timeout = float(connect_timeout)
        self.bus_options = dict(bus_options or {})
        self._bus: Any = None  # a can.BusABC while open
        self._notifier = None
        self._reader = _FeedbackReader(self.limits, self._latch)

    # -- Platform hooks ------------------------------------------------------------------------

    def _open(self) -> None:
        can = load_python_can()
        self._message = can.Message
        self._operation_error = can.CanOperationError
        try:
            bus = can.Bus(channel=self.channel, interface=self.interface, **self.bus_options)
        except (can.CanError, OSError, ValueError) as err:
            raise PlatformError(
                f"Scout Mini: cannot open CAN {self.interface}:{self.channel}: {err}"
            ) from err
        self._reader = _FeedbackReader(self.limits, self._latch)
        self._bus = bus
        self._notifier = can.Notifier(bus, [self._reader], timeout=0.02)
        try:
            self._select_can_control()
        except can.CanError as err:
            self._close_transport()
            raise PlatformError(f"Scout Mini: cannot send on {self.channel}: {err}") from err
        except BaseException:
            self._close_transport()
            raise

    def _select_can_control(self) -> None:
        started = time.monotonic()
        deadline = started + self.connect_timeout
        while time.monotonic() < deadline:
            self._send_frame(CONTROL_MODE_ID, encode_control_mode(CONTROL_CAN))
            time.sleep(CONTROL_RETRY)
            reader = self._reader.snapshot()
            if reader.v1_frames:
                raise PlatformError(
                    "Scout Mini: the base speaks CAN protocol V1 (0x151 frames): this library "
                    "speaks V2 only; update the base's firmware to V2"
                )
            status = reader.status
            if (
                status is not None
                and reader.status_at > started
                and (status.control_mode == CONTROL_CAN)
            ):
                return
        reader = self._reader.snapshot()
        if reader.status is None:
            seen = "no 0x211 status frame received (base on? bus and bitrate 500 kbit/s right?)"
        elif reader.status.control_mode == CONTROL_RC:
            seen = "the RC transmitter has control (put switch SWB up for CAN control)"
        else:
            name = CONTROL_MODE_NAMES.get(reader.status.control_mode, reader.status.control_mode)
            seen = f"the base still reports control mode {name!r}"
        raise PlatformError(
            f"Scout Mini: CAN control not confirmed within {self.connect_timeout} s: {seen}"
        )

    def _send_frame(self, arbitration_id: int, data: bytes) -> None:
        message = self._message(arbitration_id=arbitration_id, data=data, is_extended_id=False)
        self._bus.send(message, timeout=SEND_TIMEOUT)

    def _is_transient(self, error: Exception) -> bool:
        return isinstance(error, self._operation_error)

    def _transmit(self, command: Command) -> None:
        self._send_frame(MOTION_COMMAND_ID, encode_motion(command.vx, command.wz))

    def _feedback(self) -> Feedback:
        reader = self._reader.snapshot()
        now = time.monotonic()
        status = reader.status
        faults = [] if status is None else list(status_faults(status))
        if reader.motion_fault is not None:
            faults.append(reader.motion_fault)
        if self.connected and now - reader.status_at > self.status_timeout:
            faults.append(
                Fault(
                    "status_timeout",
                    f"no 0x211 status for {now - reader.status_at:.3f} s",
                    latches=False,
                )
            )
        if reader.v1_frames:
            faults.append(Fault("protocol_v1", "V1 frames (0x151) on the bus"))
        if reader.error_frames and now - reader.error_frame_at < ERROR_FRAME_HOLD:
            faults.append(
                Fault(
                    "can_error_frames",
                    f"{reader.error_frames} CAN error frames so far, the latest "
                    f"{now - reader.error_frame_at:.3f} s ago",
                    stops_motion=False,
                )
            )
        if reader.failure is not None:
            faults.append(Fault("feedback_failed", f"feedback reader failed: {reader.failure!r}"))
        return Feedback(
            velocity=(reader.velocity[0], 0.0, reader.velocity[1]),
            odometry=reader.odometry,
            mode=CONTROL_MODE_NAMES.get(status.control_mode, "unknown") if status else "no status",
            battery_voltage=status.battery_voltage if status else None,
            faults=tuple(faults),
            received_at=reader.motion_at if reader.motion_at > -math.inf else None,
            bad_packets=reader.bad_frames + reader.error_frames,
        )

    def _close_transport(self) -> None:
        if self._notifier is not None:
            self._notifier.stop(timeout=1.0)
            self._notifier = None
        if self._bus is not None:
            self._bus.shutdown()
            self._bus = None

    @property
    def wheel_odometers(self) -> tuple[float, float] | None:
        """(left, right) wheel odometers of the latest 0x311 [m], None before any."""
        return self._reader.snapshot().wheels

    @property
    def status(self) -> ScoutStatus | None:
        """The latest 0x211 system status, None before any."""
        return self._reader.snapshot().status


def status_faults(status: ScoutStatus) -> tuple[Fault, ...]:
    """The faults a 0x211 system status reports (each stops motion and latches)."""
    faults = []
    if status.vehicle_state == VEHICLE_ESTOP:
        faults.append(Fault("estop", "the emergency stop is active"))
    elif status.vehicle_state == VEHICLE_EXCEPTION:
        faults.append(Fault("vehicle_exception", "the base reports an exception state"))
    elif status.vehicle_state not in VEHICLE_STATE_NAMES:
        faults.append(
            Fault("vehicle_state", f"the base reports unknown vehicle state {status.vehicle_state}")
        )
    if status.error_code:
        faults.append(
            Fault("error_bits", f"error code {status.error_code:#06x}: {', '.join(status.errors)}")
        )
    if status.control_mode == CONTROL_RC:
        faults.append(Fault("rc_override", "the RC transmitter has taken control"))
    elif status.control_mode not in CONTROL_MODE_NAMES:
        faults.append(
            Fault("control_mode", f"the base reports unknown control mode {status.control_mode}")
        )
    elif status.control_mode != CONTROL_CAN:
        name = CONTROL_MODE_NAMES[status.control_mode]
        faults.append(Fault("control_mode", f"the base is in {name!r} mode, not CAN"))
    return tuple(faults)


class _ReaderState:
    """A copy of what :class:`_FeedbackReader` has seen."""

    def __init__(self) -> None:
        self.status: ScoutStatus | None = None
        self.status_at = -math.inf
        self.velocity = (0.0, 0.0)
        self.motion_at = -math.inf
        self.motion_fault: Fault | None = None
        self.odometry = (0.0, 0.0, 0.0)
        self.wheels: tuple[float, float] | None = None
        self.v1_frames = 0
        self.bad_frames = 0
        self.error_frames = 0
        self.error_frame_at = -math.inf
        self.failure: Exception | None = None


class _FeedbackReader:
    """A python-can listener (called from the Notifier's thread) decoding the base's feedback.

    The pose in ``odometry`` is dead reckoning of 0x221 (linear, angular) from the moment the
    bus was opened [m, m, rad]. A 0x221 with an implausible speed for ``limits`` is not used: it
    is recorded as ``motion_fault`` (cleared by the next plausible one). ``on_faults`` is called
    with the faults of every status or motion frame that reports any, outside the reader's lock.
    """

    def __init__(self, limits: VelocityLimits, on_faults: Callable[[tuple[Fault, ...]], None]):
        self._lock = threading.Lock()
        self._state = _ReaderState()
        self._limits = limits
        self._on_faults = on_faults

    def snapshot(self) -> _ReaderState:
        copy = _ReaderState()
        with self._lock:
            copy.__dict__.update(self._state.__dict__)
        return copy

    def __call__(self, message) -> None:
        now = time.monotonic()
        faults: tuple[Fault, ...] = ()
        with self._lock:
            state = self._state
            if message.is_error_frame:
                state.error_frames += 1
                state.error_frame_at = now
                return
            if message.is_extended_id:
                return
            try:
                faults = self._decode(state, message.arbitration_id, bytes(message.data), now)
            except ProtocolError as err:
                state.bad_frames += 1
                logger.debug("Scout Mini: rejected frame %#05x: %s", message.arbitration_id, err)
        if faults:
            self._on_faults(faults)

    def _decode(
        self, state: _ReaderState, arbitration_id: int, data: bytes, now: float
    ) -> tuple[Fault, ...]:
        """Update ``state`` with one frame; return the faults it reports."""
        if arbitration_id == SYSTEM_STATUS_ID:
            state.status, state.status_at = decode_status(data), now
            return status_faults(state.status)
        if arbitration_id == MOTION_FEEDBACK_ID:
            linear, angular = decode_motion(data)
            reason = self._limits.implausible((linear, 0.0, angular))
            if reason:
                state.motion_fault = Fault(
                    "implausible_speed", f"0x221 motion feedback reports {reason}"
                )
                return (state.motion_fault,)
            state.motion_fault = None
            dt = now - state.motion_at
            if 0.0 < dt <= _MAX_ODOMETRY_STEP:
                x, y, yaw = state.odometry
                mid = yaw + 0.5 * angular * dt
                state.odometry = (
                    x + linear * math.cos(mid) * dt,
                    y + linear * math.sin(mid) * dt,
                    yaw + angular * dt,
                )
            state.velocity, state.motion_at = (linear, angular), now
        elif arbitration_id == ODOMETRY_ID:
            state.wheels = decode_odometry(data)
        elif arbitration_id in V1_IDS:
            state.v1_frames += 1
        return ()

    def on_error(self, error: Exception) -> None:
        """Called by the Notifier when reading the bus failed: recorded as a fault."""
        logger.error("Scout Mini: CAN reader failed: %r", error)
        with self._lock:
            self._state.failure = error


__all__ = [
    "CONTROL_MODE_NAMES",
    "ERROR_BITS",
    "SCOUT_MINI_LIMITS",
    "MotorSpeed",
    "ScoutMini",
    "ScoutStatus",
    "SimulatedScoutMini",
    "decode_control_mode",
    "decode_motion",
    "decode_motor_speed",
    "decode_odometry",
    "decode_status",
    "encode_control_mode",
    "encode_motion",
    "encode_motor_speed",
    "encode_odometry",
    "encode_status",
    "status_faults",
]
