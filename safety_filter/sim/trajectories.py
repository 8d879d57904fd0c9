"""Recorded pedestrian tracks: ETH/UCY text files and this library's CSV track format.

ETH/UCY (as distributed with Trajectron++): whitespace-separated ``frame ped_id x y`` rows, x and
y in [m] in a fixed world frame, frames numbered in steps of 10 with one step = 0.4 s (2.5 Hz), so
``t = frame * 0.04 s``.

CSV track format (this library's own, for recorded tracks)::

    # comment lines start with '#'
    t,id,x,y,vx,vy,heading
    0.00,7,1.20,3.40,0.90,0.05,0.06

- ``t`` time [s], ``id`` track id (an integer, or any text without commas), ``x``, ``y``
  position [m] in one world frame; optional ``vx``, ``vy`` velocity [m/s] and ``heading`` body
  orientation [rad]. The header row is required; the optional columns are all-or-nothing per
  column (present in the header means present in every row; an empty ``heading`` cell means
  "unknown": the heading there is interpolated from the person's known headings).
- Rows may come in any order; each track's samples are sorted by time.

Tracks are interpolated linearly to any query time. Velocities not given in the file are
estimated by finite differences of the samples (second-order central differences inside a track,
one-sided at its ends) and interpolated the same way. A person exists from their first to their
last sample; a gap longer than ``max_gap`` [s] between two samples splits the track (the person
is absent in between).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..exceptions import TrajectoryFormatError
from ..types import Person

#: Seconds per ETH/UCY frame number (10 frames = 0.4 s).
ETH_UCY_SECONDS_PER_FRAME: float = 0.04

CSV_REQUIRED: tuple[str, ...] = ("t", "id", "x", "y")
CSV_OPTIONAL: tuple[str, ...] = ("vx", "vy", "heading")


@dataclass(frozen=True)
class Track:
    """One person's samples, sorted by time.

    Attributes:
        id: track id. t: (n,) sample times [s]. position: (n, 2) [m]. velocity: (n, 2) [m/s].
        heading: (n,) body orientation [rad], NaN where unknown.
    """

    id: int | str
    t: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    heading: NDArray[np.float64]

    @property
    def start(self) -> float:
        """First sample time [s]."""
        return float(self.t[0])

    @property
    def end(self) -> float:
        """Last sample time [s]."""
        return float(self.t[-1])


@dataclass(frozen=True)
class Tracks:
    """A set of tracks (one scene) that can be sampled at any time.

    Attributes:
        tracks: the tracks, in order of first appearance.
        source: where they came from (a path or a description), for messages.
    """

    tracks: tuple[Track, ...]
    source: str = ""

    def __len__(self) -> int:
        return len(self.tracks)

    @property
    def start(self) -> float:
        """Earliest sample time [s]."""
        return min(track.start for track in self.tracks)

    @property
    def end(self) -> float:
        """Latest sample time [s]."""
        return max(track.end for track in self.tracks)

    def people(self, t: float, *, offset: tuple[float, float] = (0.0, 0.0)) -> list[Person]:
        """The people present at time ``t`` [s], interpolated, shifted by ``offset`` [m]."""
        out = []
        for track in self.tracks:
            if not track.start <= t <= track.end:
                continue
            pos = _interp(t, track.t, track.position)
            vel = _interp(t, track.t, track.velocity)
            out.append(
                Person(
                    id=track.id,
                    position=(pos[0] + offset[0], pos[1] + offset[1]),
                    velocity=(vel[0], vel[1]),
                    heading=_interp_heading(t, track.t, track.heading),
                )
            )
        return out

    def count(self, t: float) -> int:
        """Number of people present at ``t`` [s]."""
        return sum(track.start <= t <= track.end for track in self.tracks)


def _interp(t: float, times: NDArray, values: NDArray) -> tuple[float, float]:
    return (float(np.interp(t, times, values[:, 0])), float(np.interp(t, times, values[:, 1])))


def _interp_heading(t: float, times: NDArray, heading: NDArray) -> float | None:
    """Heading [rad] at ``t`` [s] from the known (finite) samples only, unwrapped so it turns
    the short way; held at the first/last known value outside them; None when none is known."""
    known = np.isfinite(heading)
    if not known.any():
        return None
    return math.remainder(float(np.interp(t, times[known], np.unwrap(heading[known]))), math.tau)


def finite_difference_velocity(t: NDArray, position: NDArray) -> NDArray:
    """(n, 2) velocity [m/s] from (n,) times [s] and (n, 2) positions [m] (zero for one sample)."""
    if len(t) < 2:
        return np.zeros_like(position)
    return np.stack([np.gradient(position[:, k], t) for k in range(2)], axis=1)


def build_tracks(
    rows: Iterable[tuple[int | str, float, float, float, float, float, float]],
    *,
    source: str = "",
    max_gap: float = math.inf,
    has_velocity: bool = False,
) -> Tracks:
    """Tracks from ``(id, t, x, y, vx, vy, heading)`` rows (vx, vy ignored unless has_velocity)."""
    by_id: dict[int | str, list[tuple[float, ...]]] = {}
    for row in rows:
        by_id.setdefault(row[0], []).append(row[1:])
    tracks = []
    for track_id, samples in by_id.items():
        data = np.array(sorted(samples), dtype=float)
        if np.any(np.diff(data[:, 0]) <= 0):
            dup = data[1:, 0][np.diff(data[:, 0]) <= 0][0]
            raise TrajectoryFormatError(f"{source}: track {track_id!r} has two samples at t={dup}")
        splits = np.nonzero(np.diff(data[:, 0]) > max_gap)[0] + 1
        for piece in np.split(data, splits):
            t, pos = piece[:, 0], piece[:, 1:3]
            vel = piece[:, 3:5] if has_velocity else finite_difference_velocity(t, pos)
            tracks.append(Track(track_id, t, pos, vel, piece[:, 5]))
    if not tracks:
        raise TrajectoryFormatError(f"{source}: no trajectory rows")
    tracks.sort(key=lambda track: track.start)
    return Tracks(tuple(tracks), source)


def _read_text(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise TrajectoryFormatError(f"{path}: cannot read: {err}") from err


def _number(path: Path, line: int, name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TrajectoryFormatError(f"{path}:{line}: {name} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise TrajectoryFormatError(f"{path}:{line}: {name} is not finite: {text!r}")
    return value


def _track_id(text: str) -> int | str:
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number.is_integer() else text


def read_eth_ucy(
    path: str | Path, *, seconds_per_frame: float = ETH_UCY_SECONDS_PER_FRAME
) -> Tracks:
    """Read an ETH/UCY ``frame id x y`` file (see the module docstring).

    Raises:
        TrajectoryFormatError: unreadable file or a malformed row (message names file and line).
    """
    path = Path(path)
    rows = []
    for line_no, line in enumerate(_read_text(path), start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        if len(fields) != 4:
            raise TrajectoryFormatError(
                f"{path}:{line_no}: expected 4 fields 'frame id x y', got {len(fields)}"
            )
        frame = _number(path, line_no, "frame", fields[0])
        x = _number(path, line_no, "x", fields[2])
        y = _number(path, line_no, "y", fields[3])
        rows.append((_track_id(fields[1]), frame * seconds_per_frame, x, y, 0.0, 0.0, math.nan))
    # Gaps longer than 1.5 annotation steps (0.4 s) split a track.
    return build_tracks(rows, source=str(path), max_gap=1.5 * 10 * seconds_per_frame)


def read_csv_tracks(path: str | Path, *, max_gap: float = math.inf) -> Tracks:
    """Read this library's CSV track format (see the module docstring).

    Raises:
        TrajectoryFormatError: unreadable file, bad header, or a malformed row (names file, line).
    """
    path = Path(path)
    lines = [(no, text) for no, text in enumerate(_read_text(path), start=1)]
    content = [
        (no, text) for no, text in lines if text.strip() and not text.lstrip().startswith("#")
    ]
    if not content:
        raise TrajectoryFormatError(f"{path}: empty file (expected a header 't,id,x,y,...')")
    header_no, header_text = content[0]
    header = [name.strip() for name in next(csv.reader([header_text]))]
    unknown = set(header) - set(CSV_REQUIRED) - set(CSV_OPTIONAL)
    missing = [name for name in CSV_REQUIRED if name not in header]
    if missing or unknown or len(set(header)) != len(header):
        raise TrajectoryFormatError(
            f"{path}:{header_no}: header must name t,id,x,y[,vx,vy,heading]; got {header_text!r}"
        )
    has_velocity = "vx" in header or "vy" in header
    if has_velocity and not ("vx" in header and "vy" in header):
        raise TrajectoryFormatError(f"{path}:{header_no}: give both vx and vy, or neither")
    rows = []
    for line_no, text in content[1:]:
        cells = [cell.strip() for cell in next(csv.reader([text]))]
        if len(cells) != len(header):
            raise TrajectoryFormatError(
                f"{path}:{line_no}: expected {len(header)} fields ({','.join(header)}), "
                f"got {len(cells)}"
            )
        row = dict(zip(header, cells, strict=True))
        if not row["id"]:
            raise TrajectoryFormatError(f"{path}:{line_no}: empty id")
        values = {
            name: _number(path, line_no, name, row[name])
            for name in ("t", "x", "y", "vx", "vy")
            if name in row
        }
        heading = row.get("heading", "")
        rows.append(
            (
                _track_id(row["id"]),
                values["t"],
                values["x"],
                values["y"],
                values.get("vx", 0.0),
                values.get("vy", 0.0),
                _number(path, line_no, "heading", heading) if heading else math.nan,
            )
        )
    return build_tracks(rows, source=str(path), max_gap=max_gap, has_velocity=has_velocity)


def write_csv_tracks(
    path: str | Path, tracks: Tracks | Sequence[Track], *, comment: str = ""
) -> None:
    """Write tracks in the CSV track format (velocity and heading columns included)."""
    items = tracks.tracks if isinstance(tracks, Tracks) else tuple(tracks)
    rows = []
    for track in items:
        for k in range(len(track.t)):
            heading = "" if math.isnan(track.heading[k]) else f"{track.heading[k]:.4f}"
            rows.append(
                (
                    float(track.t[k]),
                    f"{track.t[k]:.3f},{track.id},{track.position[k, 0]:.4f},"
                    f"{track.position[k, 1]:.4f},{track.velocity[k, 0]:.4f},"
                    f"{track.velocity[k, 1]:.4f},{heading}",
                )
            )
    rows.sort(key=lambda row: row[0])
    lines = [f"# {line}" for line in comment.splitlines()]
    lines += ["t,id,x,y,vx,vy,heading", *(text for _, text in rows)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_tracks(path: str | Path) -> Tracks:
    """Read a trajectory file, choosing the format by extension: ``.csv`` CSV, else ETH/UCY."""
    path = Path(path)
    if not path.is_file():
        what = "not a file" if path.exists() else "no such file"
        raise TrajectoryFormatError(f"{path}: {what}")
    return read_csv_tracks(path) if path.suffix.lower() == ".csv" else read_eth_ucy(path)


__all__ = [
    "ETH_UCY_SECONDS_PER_FRAME",
    "Track",
    "Tracks",
    "build_tracks",
    "finite_difference_velocity",
    "read_csv_tracks",
    "read_eth_ucy",
    "read_tracks",
    "write_csv_tracks",
]
