"""Shared fixtures and settings.

The suite runs the per-tick casadi functions in casadi's virtual machine: compiling each of
the many configurations the tests build would take minutes (``SAFETY_FILTER_NATIVE=off``;
tests/test_native.py compiles a small one). Subprocesses inherit the setting.
"""

import os
import threading
import time
from pathlib import Path

import pytest

os.environ.setdefault("SAFETY_FILTER_NATIVE", "off")
# The project's ETH/UCY data beside the checkout (tests skip what needs it when it is absent).
os.environ.setdefault(
    "SAFETY_FILTER_PEDESTRIANS",
    str(Path(__file__).resolve().parents[2] / "shared" / "data" / "pedestrians"),
)


@pytest.fixture
def no_thread_left():
    """Fail the test if it leaves a thread running (2 s grace for threads winding down)."""
    before = set(threading.enumerate())
    yield
    deadline = time.monotonic() + 2.0
    while set(threading.enumerate()) - before and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not set(threading.enumerate()) - before
