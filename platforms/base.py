"""The :class:`Platform` interface and the sender thread every robot shares.

A platform owns one sender thread that transmits the latest command at the robot's rate. The
thread, written once here, applies the safety rules every robot needs:

- the command is clamped to the robot's limits when :meth:`Platform.send` receives it, and the
  clamping is reported in :meth:`Platform.state`;
- zero velocity is sent while :meth:`Platform.send` has not been called for longer than
  ``command_timeout`` [s] (the watchdog; reported as ``watchdog_tripped``);
- zero velocity is sent while any fault that stops motion is active (stale feedback, e-stop, ...);
- a fault the robot reports latches (see :class:`Fault`): zero velocity is sent after it has gone
  until :meth:`Platform.clear_faults` acknowledges it, which refuses while a fault that stops
  motion is still active (as IEC 60204-1 / ISO 13850 require of an e-stop reset);
- an exception inside the thread is logged, recorded as a fault, the robot is commanded to stop
  and the error is re-raised to the caller by the next :meth:`Platform.send` or
  :meth:`Platform.close`;
- :meth:`Platform.close` sends several stop frames, joins the thread, then closes the transport.

A robot implements four hooks: ``_open`` (transport and handshake), ``_transmit`` (one frame),
``_feedback`` (its latest measurements) and ``_close_transport``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass, field
from types import TracebackType
from typing import cast

from safety_filter.exceptions import InvalidInputError, PlatformError
from safety_filter.types import Command

logger = logging.getLogger(__name__)

#: How long :meth:`Platform.close` waits for the sender thread to finish [s].
JOIN_TIMEOUT = 2.0
#: A measured speed is implausible beyond this multiple of the limits (largest magnitude per
#: axis) ...
IMPLAUSIBLE_FACTOR = 2.0
#: ... or beyond this, whichever is larger [m/s, rad/s] (an axis limited to zero still measures
#: noise).
IMPLAUSIBLE_FLOOR = 0.5
#: Code of the fault reported while latched faults await :meth:`Platform.clear_faults`.
LATCHED = "fault_latched"


@dataclass(frozen=True)
class Fault:
    """An active fault.

    Attributes:
        code: stable identifier, e.g. ``"feedback_timeout"``, ``"estop"``, ``"sender_failed"``.
        message: human-readable explanation.
        stops_motion: True if zero velocity is sent while the fault lasts.
        latches: True if a fault that stops motion keeps stopping it after it has gone, until
            :meth:`Platform.clear_faults`. Faults the robot reports (e-stop, error bits, invalid
            feedback) latch; timeouts and link errors, which say our information is stale rather
            than that the robot reported a hazard, do not.
    """

    code: str
    message: str
    stops_motion: bool = True
    latches: bool = True


def _range(name: str, bounds: tuple[float, float]) -> tuple[float, float]:
    low, high = (float(b) for b in bounds)
    if not (math.isfinite(low) and math.isfinite(high)) or not low <= 0.0 <= high:
        raise InvalidInputError(
            f"VelocityLimits.{name}", f"need finite low <= 0 <= high, got {bounds}"
        )
    return (low, high)


@dataclass(frozen=True)
class VelocityLimits:
    """Body-frame velocity limits, each a (low, high) range containing zero.

    Attributes:
        vx: forward speed range [m/s].
        vy: leftward speed range [m/s]; (0, 0) for a robot that cannot move sideways.
        wz: yaw-rate range [rad/s].
    """

    vx: tuple[float, float]
    vy: tuple[float, float]
    wz: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("vx", "vy", "wz"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))

    def intersect(self, other: VelocityLimits) -> VelocityLimits:
        """The tighter of the two ranges on every axis."""
        return VelocityLimits(
            *(
                (max(a[0], b[0]), min(a[1], b[1]))
                for a, b in ((self.vx, other.vx), (self.vy, other.vy), (self.wz, other.wz))
            )
        )

    def clamp(self, command: Command) -> tuple[Command, str]:
        """``command`` clamped per axis, and a report of what changed ("" if nothing did)."""
        values = []
        changes = []
        for name, value, (low, high), unit in (
            ("vx", command.vx, self.vx, "m/s"),
            ("vy", command.vy, self.vy, "m/s"),
            ("wz", command.wz, self.wz, "rad/s"),
        ):
            limited = min(max(value, low), high)
            if limited != value:
                changes.append(f"{name} {value:.3f} -> {limited:.3f} {unit}")
            values.append(limited)
        return Command(*values), "; ".join(changes)

    def implausible(self, velocity: tuple[float, float, float]) -> str:
        """Why a measured (vx, vy, wz) [m/s, m/s, rad/s] cannot be believed, "" if it can.

        Non-finite, or beyond :data:`IMPLAUSIBLE_FACTOR` times the limit's largest magnitude on
        its axis (at least :data:`IMPLAUSIBLE_FLOOR`).
        """
        reasons = []
        for name, value, (low, high), unit in zip(
            ("vx", "vy", "wz"),
            velocity,
            (self.vx, self.vy, self.wz),
            ("m/s", "m/s", "rad/s"),
            strict=True,
        ):
            bound = max(IMPLAUSIBLE_FACTOR * max(-low, high), IMPLAUSIBLE_FLOOR)
            if not abs(value) <= bound:  # also NaN
                reasons.append(f"{name} {value} {unit} (plausible up to {bound:g})")
        return ", ".join(reasons)


@dataclass(frozen=True)
class Feedback:
    """What a robot last reported (filled in by each platform).

    Attributes:
        velocity: measured (vx, vy, wz) in the body frame [m/s, m/s, rad/s].
        odometry: the robot's own (x, y, yaw) estimate [m, m, rad], None if it has none.
        mode: the robot's operating mode, e.g. ``"walk"`` or ``"can"``.
        battery_percent: state of charge [%], None if not reported.
        battery_voltage: battery voltage [V], None if not reported.
        faults: faults the robot reports.
        received_at: ``time.monotonic()`` of the latest feedback [s], None if none yet.
        bad_packets: packets or frames rejected so far (bad CRC, length, id, error frames).
    """

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    odometry: tuple[float, float, float] | None = None
    mode: str = "unknown"
    battery_percent: float | None = None
    battery_voltage: float | None = None
    faults: tuple[Fault, ...] = ()
    received_at: float | None = None
    bad_packets: int = 0


@dataclass(frozen=True)
class PlatformState:
    """A snapshot of a platform: the robot's feedback and what the library is sending.

    Attributes:
        connected: True between :meth:`Platform.connect` and :meth:`Platform.close`.
        velocity: measured (vx, vy, wz) in the body frame [m/s, m/s, rad/s].
        odometry: the robot's own (x, y, yaw) estimate [m, m, rad], None if it has none.
        mode: the robot's operating mode as it reports it.
        battery_percent: state of charge [%], None if not reported.
        battery_voltage: battery voltage [V], None if not reported.
        faults: every active fault (robot, feedback timeout, sender failure).
        feedback_age: time since the latest feedback [s]; ``inf`` if none yet.
        commanded: the command last transmitted to the robot (after clamping, watchdog, faults).
        clamped: True if the latest :meth:`Platform.send` command was clamped to the limits.
        clamp_report: what the clamping changed, "" if nothing.
        watchdog_tripped: True while zero is sent because :meth:`Platform.send` went quiet.
        bad_packets: packets or frames rejected so far.
        latched: the latched faults (as first seen) that :meth:`Platform.clear_faults` must
            acknowledge before the robot moves again; while any is, ``faults`` holds a
            ``"fault_latched"`` fault.
    """

    connected: bool
    velocity: tuple[float, float, float]
    odometry: tuple[float, float, float] | None
    mode: str
    battery_percent: float | None
    battery_voltage: float | None
    faults: tuple[Fault, ...]
    feedback_age: float
    commanded: Command
    clamped: bool
    clamp_report: str
    watchdog_tripped: bool
    bad_packets: int = 0
    latched: tuple[Fault, ...] = ()
    fault_codes: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "fault_codes", tuple(f.code for f in self.faults))

    @property
    def motion_allowed(self) -> bool:
        """False while a fault that stops motion is active."""
        return not any(f.stops_motion for f in self.faults)


class Platform(ABC):
    """A robot base driven at its own rate by a sender thread.

    Args:
        rate_hz: send rate [Hz].
        command_timeout: zero velocity is sent when :meth:`send` has not been called for longer
            than this [s].
        feedback_timeout: a ``feedback_timeout`` fault (which stops motion) is raised when no
            feedback arrived for longer than this [s].
        limits: velocity limits every command is clamped to.
        stop_frames: stop frames sent when the sender thread ends (close or failure).
        link_timeout: transient send errors (see :meth:`_is_transient`) are retried for this
            long [s], reported as a ``link_errors`` fault, before the sender thread fails.
    """

    def __init__(
        self,
        *,
        rate_hz: float,
        command_timeout: float = 0.2,
        feedback_timeout: float,
        limits: VelocityLimits,
        stop_frames: int = 5,
        link_timeout: float = 0.5,
    ) -> None:
        for name, value in (
            ("rate_hz", rate_hz),
            ("command_timeout", command_timeout),
            ("feedback_timeout", feedback_timeout),
            ("link_timeout", link_timeout),
        ):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInputError(name, f"must be a positive number, got {value!r}")
        if not isinstance(limits, VelocityLimits):
            raise InvalidInputError("limits", f"expected VelocityLimits, got {limits!r}")
        if not isinstance(stop_frames, int) or stop_frames < 1:
            raise InvalidInputError("stop_frames", f"must be an int >= 1, got {stop_frames!r}")
        self.rate_hz = float(rate_hz)
        self.command_timeout = float(command_timeout)
        self.feedback_timeout = float(feedback_timeout)
        self.limits = limits
        self.stop_frames = stop_frames
        self.link_timeout = float(link_timeout)
        self._lock = threading.Lock()
        self._stop_requested = threading.Event()
        self._thread: threading.Thread | None = None
        self._open_transport = False
        # Latched faults by code, kept across reconnects: only clear_faults() clears them.
        self._latched: dict[str, Fault] = {}
        self._cleared_at = -math.inf
        self._reset_command_state()

    def _reset_command_state(self) -> None:
        self._latest = Command.zero()
        self._latest_at: float | None = None
        self._clamp_report = ""
        self._commanded = Command.zero()
        self._watchdog_tripped = False
        self._sender_error: Exception | None = None
        self._error_surfaced = False
        self._link_failing_since: float | None = None
        self._link_error: Exception | None = None

    # -- robot hooks ---------------------------------------------------------------------------

    @abstractmethod
    def _open(self) -> None:
        """Open the transport and complete the robot's handshake.

        Raise :class:`PlatformError` on failure, with the transport closed again.
        """

    @abstractmethod
    def _transmit(self, command: Command) -> None:
        """Send one frame commanding ``command`` (already clamped and gated); sender thread only."""

    @abstractmethod
    def _feedback(self) -> Feedback:
        """The robot's latest feedback (thread-safe)."""

    @abstractmethod
    def _close_transport(self) -> None:
        """Close the transport (the sender thread has ended)."""

    def _is_transient(self, error: Exception) -> bool:
        """True if a send error may clear by itself (no buffer space, network unreachable).

        Transient errors are retried at the send rate for up to ``link_timeout``; any other
        error fails the sender thread at once. The default treats none as transient.
        """
        return False

    # -- public API ----------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """True between :meth:`connect` and :meth:`close`."""
        return self._open_transport

    def connect(self) -> Platform:
        """Open the transport, complete the handshake and start the sender thread."""
        if self._open_transport:
            raise PlatformError(f"{type(self).__name__} is already connected")
        self._open()
        self._open_transport = True
        self._reset_command_state()
        self._stop_requested.clear()
        self._thread = threading.Thread(
            target=self._run, name=f"{type(self).__name__}-sender", daemon=True
        )
        self._thread.start()
        return self

    def send(self, command: Command) -> None:
        """Set the command the sender thread transmits, clamped to :attr:`limits`.

        Raises:
            PlatformError: not connected, or the sender thread failed (the original error is
                chained as ``__cause__``; raised on every call after a failure).
            InvalidInputError: ``command`` is not a :class:`Command`.
        """
        self._surface_sender_error()
        if not self._open_transport:
            raise PlatformError(f"{type(self).__name__} is not connected: call connect() first")
        if not isinstance(command, Command):
            raise InvalidInputError("command", f"expected a Command, got {command!r}")
        limited, report = self.limits.clamp(command)
        if report:
            logger.debug("%s: command clamped: %s", type(self).__name__, report)
        with self._lock:
            self._latest = limited
            self._latest_at = time.monotonic()
            self._clamp_report = report

    def stop(self) -> None:
        """Command zero velocity now (never raises; the robot keeps receiving stop frames)."""
        with self._lock:
            self._latest = Command.zero()
            self._latest_at = time.monotonic()
            self._clamp_report = ""

    def clear_faults(self) -> bool:
        """Acknowledge the latched faults (the reset after an e-stop or error has been released).

        Refused while any fault that stops motion is still active, or while not connected
        (nothing tells whether the condition is gone): the latch stays and False is returned
        (see :attr:`PlatformState.faults`). On success the latch is emptied and the command is
        zeroed, so the robot moves again only with the next :meth:`send`, never by the reset
        itself. The latch survives :meth:`close` and :meth:`connect`. Never raises.

        Returns:
            True if nothing is latched any more and no fault stops motion; False if refused.
        """
        with self._lock:
            if self._latched and not self._open_transport:
                logger.warning("%s: clear_faults() refused: not connected", type(self).__name__)
                return False
            active = [
                f for f in self._active_faults(self._feedback(), time.monotonic()) if f.stops_motion
            ]
            if active:
                logger.warning(
                    "%s: clear_faults() refused: %s still active",
                    type(self).__name__,
                    ", ".join(f.code for f in active),
                )
                return False
            if self._latched:
                logger.warning(
                    "%s: latched faults acknowledged: %s",
                    type(self).__name__,
                    ", ".join(self._latched),
                )
                self._latched.clear()
                self._cleared_at = time.monotonic()
                self._latest = Command.zero()
                self._latest_at = time.monotonic()
                self._clamp_report = ""
            return True

    def state(self) -> PlatformState:
        """The latest feedback, the active faults and what is being sent."""
        now = time.monotonic()  # before the feedback: see _faults
        feedback = self._feedback()
        faults = self._faults(feedback, now)
        with self._lock:
            return PlatformState(
                connected=self._open_transport,
                velocity=feedback.velocity,
                odometry=feedback.odometry,
                mode=feedback.mode,
                battery_percent=feedback.battery_percent,
                battery_voltage=feedback.battery_voltage,
                faults=faults,
                feedback_age=_age(feedback, now),
                commanded=self._commanded,
                clamped=bool(self._clamp_report),
                clamp_report=self._clamp_report,
                watchdog_tripped=self._watchdog_tripped,
                bad_packets=feedback.bad_packets,
                latched=tuple(self._latched.values()),
            )

    def close(self) -> None:
        """Stop the robot (several stop frames), join the sender thread, close the transport.

        Safe to call more than once. Raises :class:`PlatformError` afterwards if the sender thread
        failed and no :meth:`send` has reported it yet, or if the thread did not finish.
        """
        thread, self._thread = self._thread, None
        alive = False
        if thread is not None:
            self._stop_requested.set()
            thread.join(JOIN_TIMEOUT)
            alive = thread.is_alive()
        if self._open_transport:
            self._open_transport = False
            self._close_transport()
        if alive:
            raise PlatformError(
                f"{type(self).__name__} sender thread did not stop within {JOIN_TIMEOUT} s"
            )
        self._surface_sender_error(once=True)

    def __enter__(self) -> Platform:
        if not self._open_transport:
            self.connect()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- sender thread -------------------------------------------------------------------------

    def _latch(self, faults: Iterable[Fault], seen_at: float | None = None) -> None:
        """Latch every fault of ``faults`` that stops motion and latches (any thread).

        Robots call it for each frame they decode, so a fault shorter than a send period latches
        too; :meth:`_faults` calls it for the latest feedback. Nothing latches while not
        connected (e.g. a base that reports standby until the handshake selects CAN control).
        Faults of a feedback snapshot taken after ``seen_at`` [s, monotonic] are ignored if
        :meth:`clear_faults` succeeded since (it judged a newer snapshot).
        """
        with self._lock:
            if not self._open_transport or (seen_at is not None and seen_at < self._cleared_at):
                return
            for fault in faults:
                if fault.stops_motion and fault.latches and fault.code not in self._latched:
                    logger.warning(
                        "%s: fault latched until clear_faults(): %s: %s",
                        type(self).__name__,
                        fault.code,
                        fault.message,
                    )
                    self._latched[fault.code] = fault

    def _faults(self, feedback: Feedback, now: float) -> tuple[Fault, ...]:
        """The active faults, latched ones latched, and a ``"fault_latched"`` fault while any is.

        ``now`` [s, monotonic] must be taken before ``feedback``.
        """
        faults = self._active_faults(feedback, now)
        self._latch(faults, now)
        with self._lock:
            latched = tuple(self._latched)
        if latched:
            faults += (
                Fault(
                    LATCHED,
                    f"motion stays stopped until clear_faults() acknowledges: {', '.join(latched)}",
                ),
            )
        return faults

    def _active_faults(self, feedback: Feedback, now: float) -> tuple[Fault, ...]:
        """The faults active now: the robot's, feedback timeout, link errors, sender failure."""
        faults = list(feedback.faults)
        age = _age(feedback, now)
        if self._open_transport and age > self.feedback_timeout:
            faults.append(
                Fault(
                    "feedback_timeout",
                    f"no feedback for {age:.3f} s (limit {self.feedback_timeout} s)",
                    latches=False,
                )
            )
        failing_since = self._link_failing_since
        if failing_since is not None:
            faults.append(
                Fault(
                    "link_errors",
                    f"sending fails for {now - failing_since:.3f} s: {self._link_error!r}",
                    latches=False,
                )
            )
        error = self._sender_error
        if error is not None:
            # Not latched: it lasts until the next connect() anyway.
            faults.append(Fault("sender_failed", f"sender thread failed: {error!r}", latches=False))
        return tuple(faults)

    def _command_now(self, now: float) -> Command:
        """The command to transmit now: latest, or zero (watchdog, faults, latched faults)."""
        stopping = any(f.stops_motion for f in self._faults(self._feedback(), now))
        with self._lock:
            latest, latest_at = self._latest, self._latest_at
            expired = latest_at is None or now - latest_at > self.command_timeout
            moving = latest != Command.zero()
            if expired and moving and not self._watchdog_tripped:
                logger.warning(
                    "%s: no command for %.3f s (timeout %.3f s): sending zero velocity",
                    type(self).__name__,
                    now - cast(float, latest_at),  # moving: a command was received
                    self.command_timeout,
                )
            self._watchdog_tripped = expired and moving
        if expired or stopping:
            return Command.zero()
        return latest

    def _transmit_recorded(self, command: Command) -> None:
        """Transmit; tolerate transient link errors for up to ``link_timeout``, then raise."""
        try:
            self._transmit(command)
        except Exception as err:
            if not self._is_transient(err):
                raise
            now = time.monotonic()
            with self._lock:
                if self._link_failing_since is None:
                    self._link_failing_since = now
                    logger.warning("%s: sending failed (retrying): %r", type(self).__name__, err)
                self._link_error = err
                failing_for = now - self._link_failing_since
            if failing_for > self.link_timeout:
                raise
            return
        with self._lock:
            self._commanded = command
            if self._link_failing_since is not None:
                logger.warning("%s: sending works again", type(self).__name__)
                self._link_failing_since = None

    def _run(self) -> None:
        period = 1.0 / self.rate_hz
        next_tick = time.monotonic()
        try:
            while not self._stop_requested.is_set():
                self._transmit_recorded(self._command_now(time.monotonic()))
                next_tick += period
                delay = next_tick - time.monotonic()
                if delay < -period:  # fell behind (a stall): resume the rate, do not burst
                    next_tick = time.monotonic()
                self._stop_requested.wait(max(delay, 0.0))
        except Exception as err:  # flagged, logged, robot stopped below, re-raised to the caller
            logger.exception("%s: sender thread failed; stopping the robot", type(self).__name__)
            self._sender_error = err
        finally:
            self._send_stop_frames(period)

    def _send_stop_frames(self, period: float) -> None:
        for index in range(self.stop_frames):
            try:
                self._transmit_recorded(Command.zero())
            except Exception as err:  # the transport is gone: record it, the robot must know
                logger.exception("%s: could not send a stop frame", type(self).__name__)
                if self._sender_error is None:
                    self._sender_error = err
                return
            if index + 1 < self.stop_frames:
                time.sleep(period)

    def _surface_sender_error(self, *, once: bool = False) -> None:
        """Raise the sender thread's failure (every time, or only if never raised when ``once``)."""
        error = self._sender_error
        if error is not None and not (once and self._error_surfaced):
            self._error_surfaced = True
            raise PlatformError(
                f"{type(self).__name__} sender thread failed (robot commanded to stop): {error!r}"
            ) from error


def _age(feedback: Feedback, now: float) -> float:
    return math.inf if feedback.received_at is None else max(0.0, now - feedback.received_at)


__all__ = [
    "IMPLAUSIBLE_FACTOR",
    "IMPLAUSIBLE_FLOOR",
    "JOIN_TIMEOUT",
    "LATCHED",
    "Fault",
    "Feedback",
    "Platform",
    "PlatformState",
    "VelocityLimits",
]
