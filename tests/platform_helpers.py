"""Helpers shared by the platform tests (loopback robots, bounded waits)."""

import time

import pytest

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


def within_attempts(trial, attempts: int = 3) -> None:
    """Run ``trial`` until it returns None (it held), at most ``attempts`` times, else fail with
    every attempt's message.

    For checks of real time (watchdogs, send rates): a loaded machine may stall one attempt's
    threads for tens of milliseconds; a broken watchdog or sender misses every attempt.
    """
    misses = []
    for _ in range(attempts):
        miss = trial()
        if miss is None:
            return
        misses.append(miss)
    pytest.fail(f"missed in all {attempts} attempts: " + "; ".join(misses))
