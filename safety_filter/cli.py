"""The ``safety-filter`` command. Each subcommand lives in ``safety_filter.commands.<name>``.

A command module defines ``register(subparsers)`` which adds its parser and sets ``func`` to a
callable ``(args) -> int`` (the exit code). Arguments are checked as they are parsed (the types
of :mod:`safety_filter.commands._args`), so a mistake stops the command before it starts. A
usage mistake, and a library error (:class:`~.exceptions.SafetyFilterError`), prints one line
on stderr (``safety-filter COMMAND: error: ...``) and exits 2; any other exception is a bug and
keeps its traceback. SIGTERM (a process manager, ``docker stop``, ``kill``) ends a command as
Ctrl-C does: a :class:`Terminated` (a KeyboardInterrupt) unwinds it, so a platform is closed
(its stop frames sent), a run log gets its end line and the ROS node its final zero command;
the exit code is 128 + the signal (130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from importlib import import_module
from typing import NoReturn

from . import __version__
from .exceptions import SafetyFilterError

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "demo",
    "simulate",
    "plot_field",
    "zones",
    "personalize",
    "verify",
    "run",
    "ros",
    "replay",
)
#: ``--log-level`` choices; ``-v`` is info, ``-vv`` debug.
LOG_LEVELS: tuple[str, ...] = ("debug", "info", "warning", "error")
#: The loggers of this distribution (the filter, the simulator, the platform clients).
LOGGERS: tuple[str, ...] = ("safety_filter", "platforms")


class Terminated(KeyboardInterrupt):
    """The command received SIGTERM; unwinds like Ctrl-C."""

    signum = signal.SIGTERM


def _terminate(signum: int, frame: object) -> NoReturn:
    raise Terminated(f"signal {signum}")


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: the message and where to find help."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = Parser(
        prog="safety-filter",
        description="Proxemic safety filter for mobile robots around people (SI units).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        help="show the library's log messages from this level on (default warning)",
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="-v: same as --log-level info, -vv: debug",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        import_module(f".commands.{name}", __package__).register(subparsers)
    return parser


def _handler_level(args: argparse.Namespace) -> int:
    if args.log_level:
        return getattr(logging, args.log_level.upper())
    return {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)


def configure_logging(level: int) -> None:
    """Send the library's log records from ``level`` on to stderr, one line each."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("safety-filter: %(levelname)s: %(name)s: %(message)s"))
    handler.set_name("safety-filter-cli")
    for name in LOGGERS:
        logger = logging.getLogger(name)
        for old in [h for h in logger.handlers if h.get_name() == "safety-filter-cli"]:
            logger.removeHandler(old)
        logger.addHandler(handler)
        logger.setLevel(level)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code (0 ok, 1 check failed, 2 usage/input error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:  # --help, --version, or a usage error (already printed)
        return done.code if isinstance(done.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    configure_logging(_handler_level(args))
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        from .native import effective_mode

        effective_mode("auto")  # a bad SAFETY_FILTER_NATIVE stops every command, up front
        return int(args.func(args))
    except SafetyFilterError as err:
        print(f"safety-filter {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as stop:
        signum = getattr(stop, "signum", signal.SIGINT)
        how = "terminated" if signum == signal.SIGTERM else "interrupted"
        print(f"safety-filter {args.command}: {how}", file=sys.stderr)
        return 128 + int(signum)
    finally:
        if previous is not None:  # (None also when the old handler was not set from Python)
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
