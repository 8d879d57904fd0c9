"""The run log: one JSON object per line (JSON Lines), written and flushed tick by tick.

Line 1 is the header (``"type": "header"``): scenario, robot, seed, control period ``dt`` [s],
the proxemic settings the metrics use, the robot's kinematics and the goal. Then one
``"type": "tick"`` line per control tick, and a final ``"type": "end"`` line with why the run
ended. An interrupted run keeps every tick written so far (the reader ignores a cut-off last line).

A tick holds, all in SI units and the world frame unless noted:

- ``t`` [s]; ``robot``: ``x``, ``y`` [m], ``yaw`` [rad], ``vx``, ``vy`` [m/s], ``wz`` [rad/s];
- ``nominal``, ``command``: body-frame ``[vx, vy, wz]`` before and after the filter;
- ``status``, ``reason``: the filter's verdict; ``tick_time``: wall time of ``SafetyFilter.step``
  measured by the simulator [s];
- ``people``: the true people ``{"id", "x", "y", "vx", "vy", "heading", "radius", "engaged"}``;
- ``seen``: ids of the people the filter was given this tick;
- ``diagnostics``: the filter's diagnostics, converted to plain JSON.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..exceptions import TrajectoryFormatError
from ..proxemics import ProxemicParams


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data: dataclasses and mappings to dicts, arrays to lists,
    non-finite floats to None, enums to their value, anything else unknown to its str."""
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in value]
    enum_value = getattr(value, "value", None)
    if enum_value is not None and type(value).__module__ != "builtins":
        return jsonable(enum_value)
    return str(value)


class LogWriter:
    """Appends run-log lines to a file, flushing each one (use as a context manager)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] = self.path.open("w", encoding="utf-8")

    def write(self, record: Mapping[str, Any]) -> None:
        """Write one record as a JSON line and flush it."""
        self._file.write(json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class PersonTrack:
    """One person's true path in a run.

    Attributes:
        id: person id. tick: (n,) indices of the ticks they were present at.
        position: (n, 2) [m]. velocity: (n, 2) [m/s]. heading: (n,) [rad] (NaN unknown).
        engaged: whether they were the robot's interaction target.
    """

    id: int | str
    tick: NDArray[np.int64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    heading: NDArray[np.float64]
    engaged: bool


@dataclass
class RunLog:
    """A run's header and ticks (as written to the JSON Lines log), with array views."""

    header: dict[str, Any]
    ticks: list[dict[str, Any]] = field(default_factory=list)
    end: dict[str, Any] | None = None

    @classmethod
    def read(cls, path: str | Path) -> RunLog:
        """Read a log file; a truncated last line (interrupted run) is ignored."""
        path = Path(path)
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as err:
            raise TrajectoryFormatError(f"{path}: cannot read run log: {err}") from err
        records = []
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError as err:
                if number == len(lines):
                    break
                raise TrajectoryFormatError(f"{path}:{number}: not a JSON line: {err}") from err
        if not records or records[0].get("type") != "header":
            raise TrajectoryFormatError(f"{path}:1: not a run log (no header line)")
        log = cls(records[0])
        for record in records[1:]:
            if record.get("type") == "tick":
                log.ticks.append(record)
            elif record.get("type") == "end":
                log.end = record
        return log

    # -- array views ---------------------------------------------------------------------------

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.header["dt"])

    @property
    def params(self) -> ProxemicParams:
        """The proxemic settings of the run (as the filter used them)."""
        return ProxemicParams(**self.header["proxemics"])

    @property
    def t(self) -> NDArray[np.float64]:
        """(T,) tick times [s]."""
        return np.array([tick["t"] for tick in self.ticks], dtype=float)

    def robot(self, key: str) -> NDArray[np.float64]:
        """(T,) robot state component ``key`` (x, y, yaw, vx, vy, wz) [SI]."""
        return np.array([tick["robot"][key] for tick in self.ticks], dtype=float)

    @property
    def robot_position(self) -> NDArray[np.float64]:
        """(T, 2) [m]."""
        return np.stack([self.robot("x"), self.robot("y")], axis=1).reshape(-1, 2)

    @property
    def robot_velocity(self) -> NDArray[np.float64]:
        """(T, 2) world-frame velocity [m/s]."""
        return np.stack([self.robot("vx"), self.robot("vy")], axis=1).reshape(-1, 2)

    def commands(self, key: str = "command") -> NDArray[np.float64]:
        """(T, 3) body-frame ``command`` or ``nominal`` (vx, vy, wz)."""
        return np.array([tick[key] for tick in self.ticks], dtype=float).reshape(-1, 3)

    @property
    def status(self) -> list[str]:
        """(T,) filter status per tick."""
        return [tick["status"] for tick in self.ticks]

    @property
    def tick_time(self) -> NDArray[np.float64]:
        """(T,) wall time of each filter step [s]."""
        return np.array([tick["tick_time"] for tick in self.ticks], dtype=float)

    def people_tracks(self) -> dict[int | str, PersonTrack]:
        """Each person's true path, keyed by id, in order of first appearance."""
        rows: dict[int | str, list[tuple]] = {}
        engaged: dict[int | str, bool] = {}
        for k, tick in enumerate(self.ticks):
            for p in tick["people"]:
                heading = math.nan if p["heading"] is None else p["heading"]
                rows.setdefault(p["id"], []).append((k, p["x"], p["y"], p["vx"], p["vy"], heading))
                engaged[p["id"]] = engaged.get(p["id"], False) or bool(p["engaged"])
        tracks = {}
        for pid, items in rows.items():
            data = np.array(items, dtype=float)
            tracks[pid] = PersonTrack(
                pid,
                data[:, 0].astype(np.int64),
                data[:, 1:3],
                data[:, 3:5],
                data[:, 5],
                engaged[pid],
            )
        return tracks

    def engaged_id(self) -> int | str | None:
        """Id of the engaged person, or None."""
        for track in self.people_tracks().values():
            if track.engaged:
                return track.id
        return None


__all__ = ["LogWriter", "PersonTrack", "RunLog", "jsonable"]
