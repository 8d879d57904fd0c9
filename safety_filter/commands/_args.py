"""Argument types of the command line: each checks one value as the user typed it.

A type raises :class:`argparse.ArgumentTypeError`; argparse then names the option
(``argument --heading: must be finite, got 'inf'``) and the parser of :mod:`safety_filter.cli`
prints that as one line and exits 2, before the command starts.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def finite(text: str) -> float:
    """A finite number."""
    return _float(text)


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    value = _float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive(text: str) -> float:
    """A finite number > 0."""
    value = _float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def in_range(low: float, high: float, *, low_open: bool = False) -> Callable[[str], float]:
    """A finite number in [low, high] (or (low, high] with ``low_open``)."""

    def check(text: str) -> float:
        value = _float(text)
        if value > high or value < low or (low_open and value == low):
            bracket = "(" if low_open else "["
            raise argparse.ArgumentTypeError(
                f"must lie in {bracket}{low:g}, {high:g}], got {text!r}"
            )
        return value

    return check


def count(low: int) -> Callable[[str], int]:
    """An integer >= ``low``."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text!r}")
        return value

    return check


#: A random seed: an integer >= 0 (numpy refuses negative seeds).
seed = count(0)


def port(low: int = 1) -> Callable[[str], int]:
    """A UDP/TCP port number, ``low``..65535 (0 lets the system choose a local port)."""

    def check(text: str) -> int:
        value = count(low)(text)
        if value > 65535:
            raise argparse.ArgumentTypeError(f"must be a port number {low}..65535, got {text!r}")
        return value

    return check


def output_file(*suffixes: str) -> Callable[[str], Path]:
    """A file to write: ends with one of ``suffixes`` (any when none), is not a folder, and its
    folder exists and is writable (it is not created)."""

    def check(text: str) -> Path:
        path = Path(text)
        if suffixes and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected a file name ending in {' or '.join(suffixes)}"
            )
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
        folder = path.parent
        if not folder.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r}: folder {str(folder)!r} does not exist")
        if not os.access(folder, os.W_OK):
            raise argparse.ArgumentTypeError(f"{text!r}: folder {str(folder)!r} is not writable")
        return path

    return check


def output_folder(text: str) -> Path:
    """A folder to write into: an existing writable folder, or a new one whose nearest existing
    parent is a writable folder (it is created when the command writes)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r}: {str(existing)!r} is not a writable folder")
    return path


def make_folder(path: Path, option: str) -> None:
    """Create the output folder ``path`` given with ``option`` (ConfigError naming it if not)."""
    from ..exceptions import ConfigError

    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{option} {path}: cannot create the folder: {err.strerror}") from None


def input_file(text: str) -> Path:
    """An existing file to read."""
    path = Path(text)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise argparse.ArgumentTypeError(f"{text!r} {what}; expected a file")
    return path


def robot(text: str) -> str:
    """A robot: a preset name, or a robot profile file ending in .toml (loaded and checked)."""
    from ..config import PROFILES, RobotProfile
    from ..exceptions import ConfigError

    if text in PROFILES:
        return text
    if not text.endswith(".toml"):
        raise argparse.ArgumentTypeError(
            f"expected {' or '.join(sorted(PROFILES))} or a robot profile file *.toml, got {text!r}"
        )
    try:
        RobotProfile.from_toml(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text
