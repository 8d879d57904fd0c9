"""Shared fixtures."""

import threading
import time

import pytest


@pytest.fixture
def no_thread_left():
    """Fail the test if it leaves a thread running (2 s grace for threads winding down)."""
    before = set(threading.enumerate())
    yield
    deadline = time.monotonic() + 2.0
    while set(threading.enumerate()) - before and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not set(threading.enumerate()) - before
