"""Helpers shared by the platform tests (loopback robots, bounded waits)."""

import time

from safety_filter.types import Command


def drive(platform, command: Command, seconds: float, period: float = 0.02) -> None:
    """Call ``send`` like a filter at 1/period Hz for ``seconds`` [s]."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        platform.send(command)
        time.sleep(period)


def wait_for(predicate, timeout: float = 2.0) -> bool:
    """Poll ``predicate`` every 5 ms until it is true or ``timeout`` [s] passes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return False
