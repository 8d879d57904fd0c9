"""Lifecycle shared by the simulated robots: open a transport, run one thread, close both."""

from __future__ import annotations

import threading
from types import TracebackType
from typing import TypeVar

_Robot = TypeVar("_Robot", bound="SimulatedRobot")

#: How long :meth:`SimulatedRobot.close` waits for the robot's thread [s].
JOIN_TIMEOUT = 2.0


class SimulatedRobot:
    """Base of a loopback robot: subclasses define ``_open``, ``_serve`` and ``_close_transport``.

    ``_serve`` runs in the robot's thread until ``self._stop`` is set; ``self._lock`` guards the
    state it shares with the caller. Use as a context manager, or call :meth:`start` and
    :meth:`close`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _open(self) -> None:
        """Open the robot's transport (socket, bus)."""
        raise NotImplementedError

    def _serve(self) -> None:
        """The robot's loop, until ``self._stop`` is set."""
        raise NotImplementedError

    def _close_transport(self) -> None:
        """Close what :meth:`_open` opened (idempotent)."""
        raise NotImplementedError

    def start(self: _Robot) -> _Robot:
        """Open the transport and start the robot's thread."""
        name = type(self).__name__
        if self._thread is not None:
            raise RuntimeError(f"{name} already started")
        self._open()
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name=name, daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the robot's thread and close its transport (idempotent)."""
        thread, self._thread = self._thread, None
        if thread is not None:
            self._stop.set()
            thread.join(JOIN_TIMEOUT)
        self._close_transport()

    def __enter__(self: _Robot) -> _Robot:
        return self.start() if self._thread is None else self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
