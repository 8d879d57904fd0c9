"""Run a campaign's cases: in this process, on a local process pool, or on Dask distributed.

Cases travel in chunks (many cheap analytic cases per task, one closed-loop case per task); each
finished chunk's rows go straight to ``on_rows`` (the results file), in completion order. Local
workers end when the campaign's process dies, however it dies (:func:`_end_with_parent`).
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import IO, Any

from ..exceptions import ConfigError, MissingDependencyError, SafetyFilterError
from .cases import Case

#: How often a worker checks that the campaign's process is alive [s].
PARENT_POLL = 0.2
#: prctl(2) option: the signal a process gets when its parent dies (Linux).
PR_SET_PDEATHSIG = 1

Row = dict[str, Any]
Evaluate = Callable[[Sequence[Case], Any], list[Row]]


def chunks(cases: Sequence[Case], analytic_chunk: int = 64) -> list[list[Case]]:
    """Cases grouped into tasks: ``analytic_chunk`` analytic cases, or one closed-loop case."""
    out: list[list[Case]] = []
    batch: list[Case] = []
    for case in cases:
        if case.kind != "analytic":
            out.append([case])
            continue
        batch.append(case)
        if len(batch) == analytic_chunk:
            out.append(batch)
            batch = []
    if batch:
        out.append(batch)
    return out


class Progress:
    """A one-line progress bar on ``stream`` (stderr): cases done, violations, errors, elapsed,
    ETA.

    On a terminal it redraws in place; otherwise it prints a line about every 10 %.
    """

    def __init__(self, total: int, *, stream: IO[str] | None = None, label: str = "verify") -> None:
        self.total = max(total, 0)
        self.done = 0
        self.violations = 0
        self.errors = 0
        self.stream = stream if stream is not None else sys.stderr
        self.label = label
        self.start = time.monotonic()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1

    def update(self, rows: Sequence[Row]) -> None:
        """Count ``rows`` as finished and redraw."""
        self.done += len(rows)
        self.violations += sum(row["outcome"] == "violation" for row in rows)
        self.errors += sum(row["outcome"] == "error" for row in rows)
        decile = math.floor(10 * self.done / self.total) if self.total else 10
        if self._tty or decile != self._last_decile:
            self._last_decile = decile
            self._draw()

    def _draw(self) -> None:
        width = 30
        frac = self.done / self.total if self.total else 1.0
        elapsed = time.monotonic() - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        bar = "#" * round(width * frac) + "." * (width - round(width * frac))
        text = (
            f"{self.label} [{bar}] {self.done}/{self.total} cases, {self.violations} violating, "
            f"{self.errors} errors, "
            f"{elapsed:5.1f} s elapsed, ETA {eta:5.1f} s"
        )
        end = "" if self._tty else "\n"
        self.stream.write(("\r" if self._tty else "") + text + end)
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()


def _serial(tasks: list[list[Case]], evaluate: Evaluate, context: Any) -> Iterator[list[Row]]:
    for task in tasks:
        yield evaluate(task, context)


def _end_with_parent(parent: int) -> None:
    """Worker initializer: end this worker as soon as the campaign's process ``parent`` dies,
    however it dies (SIGKILL included), so that no worker outlives it. On Linux the kernel kills
    the worker at once (prctl PR_SET_PDEATHSIG); everywhere, a daemon thread checks every
    PARENT_POLL s that the worker's parent is still ``parent``."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="verify-parent-watch", daemon=True).start()


def _local_pool(
    tasks: list[list[Case]], evaluate: Evaluate, context: Any, workers: int
) -> Iterator[list[Row]]:
    # "spawn": workers start clean (no forked solver or thread state), the same on every OS.
    executor = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=get_context("spawn"),
        initializer=_end_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        pending: set[Future] = set()
        queue = iter(tasks)
        task: list[Case] | None
        # Keep a bounded number of tasks in flight so an interrupt leaves little queued work.
        for task in queue:
            pending.add(executor.submit(evaluate, task, context))
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    rows = future.result()
                except BrokenProcessPool as err:
                    raise SafetyFilterError(
                        f"a worker process died ({err}); the finished cases are in the results "
                        "file: run again with --resume"
                    ) from err
                yield rows
                task = next(queue, None)
                if task is not None:
                    pending.add(executor.submit(evaluate, task, context))
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def require_distributed() -> None:
    """Raise MissingDependencyError (extra ``distributed``) unless Dask distributed imports."""
    try:
        import distributed  # noqa: F401
    except ImportError as err:
        raise MissingDependencyError("distributed", "distributed", "--scheduler (Dask)") from err


def _dask(
    tasks: list[list[Case]], evaluate: Evaluate, context: Any, scheduler: Any
) -> Iterator[list[Row]]:
    require_distributed()
    from distributed import Client, as_completed

    owns_client = not isinstance(scheduler, Client)
    if owns_client:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as err:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect: {err}") from err
    else:
        client = scheduler
    try:
        shared = client.scatter(context, broadcast=True)
        futures = [client.submit(evaluate, task, shared, pure=False) for task in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            client.cancel(futures)
    finally:
        if owns_client:
            client.close()


def run_tasks(
    tasks: list[list[Case]],
    evaluate: Evaluate,
    context: Any,
    *,
    workers: int = 1,
    scheduler: Any = None,
    on_rows: Callable[[list[Row]], None],
) -> None:
    """Evaluate every task and hand each finished task's rows to ``on_rows`` at once.

    Args:
        tasks: chunks of cases (see :func:`chunks`).
        evaluate: picklable ``(cases, context) -> rows`` (a module-level function).
        context: what every evaluation needs (picklable), sent once to each worker.
        workers: local processes; 1 runs in this process.
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a ``distributed.Client``;
            when given, ``workers`` is ignored.
    """
    if scheduler is not None:
        results = _dask(tasks, evaluate, context, scheduler)
    elif workers <= 1 or len(tasks) <= 1:
        results = _serial(tasks, evaluate, context)
    else:
        results = _local_pool(tasks, evaluate, context, workers)
    for rows in results:
        on_rows(rows)


__all__ = ["Progress", "chunks", "require_distributed", "run_tasks"]
