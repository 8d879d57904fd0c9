"""Two-core hygiene and the description of the machine a run came from.

:func:`single_thread_environment` must run before numpy (or any BLAS user) is imported, which is
why this module imports nothing heavy at load time.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import platform
import sys
import time
from collections.abc import Iterator
from importlib import metadata

#: Environment variables that fix BLAS/OpenMP pools to one thread when set before import.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

#: Distributions whose versions are recorded with every result.
PACKAGES = (
    "safety-filter",
    "numpy",
    "scipy",
    "qpsolvers",
    "osqp",
    "daqp",
    "clarabel",
    "quadprog",
    "piqp",
    "proxsuite",
    "casadi",
    "ruckig",
    "threadpoolctl",
)


def single_thread_environment() -> None:
    """Set every BLAS/OpenMP thread-count variable to 1 (call before importing numpy)."""
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"


def pin(cores: list[int]) -> list[int]:
    """Pin this process to ``cores`` (Linux ``sched_setaffinity``); returns the affinity now in
    force, which is the inherited one on systems without the call."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, cores)
        return sorted(os.sched_getaffinity(0))
    return cores


@contextlib.contextmanager
def pinned_to_one_core() -> Iterator[str]:
    """Within the block, this process on the last CPU it may use and the BLAS/OpenMP pools at
    one thread, where the system and threadpoolctl allow; yields what was done, as text. Both
    are restored at the end."""
    notes = []
    with contextlib.ExitStack() as restore:
        if hasattr(os, "sched_setaffinity"):
            cores = affinity()
            os.sched_setaffinity(0, {cores[-1]})
            restore.callback(os.sched_setaffinity, 0, cores)
            notes.append(f"pinned to core {cores[-1]}")
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            notes.append("threadpoolctl missing: BLAS threads not limited")
        else:
            restore.enter_context(threadpool_limits(1))
            notes.append("1 BLAS thread")
        yield ", ".join(notes)


@contextlib.contextmanager
def pinned_unless(leave: bool) -> Iterator[str]:
    """:func:`pinned_to_one_core`, or, when ``leave`` (a ``--no-pin``), the affinity and the BLAS
    threads left as they are; yields what was done, as text."""
    if leave:
        yield "not pinned"
        return
    with pinned_to_one_core() as done:
        yield done


#: Longest control period a timer accepts [s].
MAX_PERIOD = 10.0


def period(text: str) -> float:
    """A ``--period`` value [s] (an argparse type): a number from 0 to :data:`MAX_PERIOD`."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= MAX_PERIOD):
        raise argparse.ArgumentTypeError(f"expected 0 to {MAX_PERIOD:g} s, got {text}")
    return value


class Pacer:
    """Called before each tick: sleeps until one ``period`` [s] after the last call, as a control
    loop waits for its next tick (at once when that has passed: a late tick does not make the
    next one early). ``period`` 0: never sleeps (ticks back to back)."""

    def __init__(self, period: float = 0.0) -> None:
        self.period = period
        self._release = 0.0  # perf_counter [s] at which the next tick may start

    def __call__(self) -> None:
        if self.period <= 0.0:
            return
        now = time.perf_counter()
        if now < self._release:
            time.sleep(self._release - now)
            now = time.perf_counter()
        self._release = now + self.period


def affinity() -> list[int]:
    """The CPUs this process may run on (all of them where the call does not exist)."""
    if hasattr(os, "sched_getaffinity"):
        return sorted(os.sched_getaffinity(0))
    return list(range(os.cpu_count() or 1))


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo, else ``platform.processor()``."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def package_versions() -> dict[str, str]:
    """Installed version of each of :data:`PACKAGES` ("absent" when not installed)."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def source_revision(repo: str) -> dict:
    """The git commit of ``repo`` and its files with uncommitted changes (the code measured);
    empty when git or the repository is not there."""
    import subprocess

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", repo, *args], capture_output=True, text=True, timeout=10, check=True
        ).stdout

    try:
        commit = git("rev-parse", "HEAD").strip()
        status = git("status", "--porcelain").splitlines()
        changed = [line[3:] for line in status if not line.startswith("??")]
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"commit": commit, "uncommitted_changes": changed}


def describe() -> dict:
    """CPU, OS, Python, package versions, thread pools and load: recorded beside results."""
    from threadpoolctl import threadpool_info

    return {
        "cpu": cpu_model(),
        "logical_cpus": os.cpu_count(),
        "affinity": affinity(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "packages": package_versions(),
        "thread_variables": {name: os.environ.get(name) for name in THREAD_VARIABLES},
        "threadpools": [
            {key: pool.get(key) for key in ("internal_api", "num_threads", "version")}
            for pool in threadpool_info()
        ],
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
