"""The ``safety-filter`` command. Each subcommand lives in ``safety_filter.commands.<name>``.

A command module defines ``register(subparsers)`` which adds its parser and sets ``func`` to a
callable ``(args) -> int`` (the exit code). Library errors become a one-line message and exit 2.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="safety-filter",
        description="Proxemic safety filter for mobile robots around people (SI units).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        import_module(f".commands.{name}", __package__).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code (0 ok, 1 check failed, 2 usage/input error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except SafetyFilterError as err:
        print(f"safety-filter {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"safety-filter {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
