"""The campaign's files in ``--out``: per-case results (CSV, appended and flushed row by row) and
the settings they were computed with (``settings.json``).

An interrupted campaign loses nothing but the case that was running: every finished case is one
complete CSV line on disk. A line cut off by a kill is dropped when the campaign resumes.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any, cast

from ..config import parse_toml
from ..exceptions import ConfigError

RESULTS_FILE = "results.csv"
SETTINGS_FILE = "settings.json"

#: What a case came to (the ``outcome`` column): it passed, it violated the requirement, the
#: requirement does not apply, or it could not be evaluated (``error`` holds the reason; such a
#: case neither passes nor violates, and its ``passed`` and ``margin`` cells are empty).
OUTCOMES: tuple[str, ...] = ("pass", "violation", "not_applicable", "error")

#: CSV columns and their types, in file order. Empty cells are None.
COLUMNS: dict[str, type] = {
    "case_id": str,
    "kind": str,
    "robot": str,
    "standard": str,
    "outcome": str,
    "passed": bool,
    "applicable": bool,
    "margin": float,
    "required": float,
    "budget": float,
    "robot_speed": float,
    "human_speed": float,
    "human_closing_speed": float,
    "approach_angle_deg": float,
    "cruise_speed": float,
    "lateral_offset": float,
    "side": int,
    "reaction_time": float,
    "position_noise": float,
    "velocity_noise": float,
    "dropout": float,
    "appear_extra": float,
    "index": int,
    "seed": int,
    "min_separation": float,
    "rest_separation": float,
    "moved_towards_inside": bool,
    "violation_ticks": int,
    "worst_time": float,
    "worst_person": str,
    "fallback_ticks": int,
    "terms": dict,
    "error": str,
}


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, Mapping):
        return json.dumps(value, sort_keys=True)
    return str(value)


def _parse(kind: type, text: str) -> Any:
    if text == "":
        return None
    if kind is bool:
        return text == "true"
    if kind is dict:
        return json.loads(text)
    return kind(text)


_ABSENT = object()


def differences(stored: Any, wanted: Any, key: str = "") -> list[str]:
    """The dotted keys at which the settings ``stored`` and ``wanted`` differ, in sorted order
    (a key only one of them has counts; a TOML text, such as a filter configuration, is compared
    key by key)."""
    if isinstance(stored, str) and isinstance(wanted, str) and stored != wanted:
        stored, wanted = parse_toml(stored) or stored, parse_toml(wanted) or wanted
    if isinstance(stored, Mapping) and isinstance(wanted, Mapping):
        found: list[str] = []
        for name in sorted(set(stored) | set(wanted), key=str):
            inner = f"{key}.{name}" if key else str(name)
            found += differences(stored.get(name, _ABSENT), wanted.get(name, _ABSENT), inner)
        return found
    return [] if stored == wanted else [key]


class ResultsStore:
    """Reads and appends ``results.csv`` and keeps ``settings.json`` in ``out_dir``."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.results_path = self.out_dir / RESULTS_FILE
        self.settings_path = self.out_dir / SETTINGS_FILE
        self._handle: IO[str] | None = None
        self._writer: csv.DictWriter | None = None

    def open(self, settings: dict[str, Any], *, resume: bool) -> set[str]:
        """Start (or, with ``resume``, continue) the campaign; returns the finished case ids.

        Resuming requires the stored settings to equal ``settings`` (the keys that decide the
        results); otherwise a :class:`ConfigError` says which differ. Without ``resume`` any
        earlier results in ``out_dir`` are replaced.
        """
        self.out_dir.mkdir(parents=True, exist_ok=True)
        finished: set[str] = set()
        if resume and self.settings_path.exists():
            stored = json.loads(self.settings_path.read_text(encoding="utf-8"))
            differ = differences(stored, settings)
            if differ:
                raise ConfigError(
                    f"--resume: {self.out_dir} holds a campaign with other settings "
                    f"({', '.join(differ)}); use another --out or run without --resume"
                )
            self._check_header()
            finished = {row["case_id"] for row in self.read()}
        else:
            self.results_path.unlink(missing_ok=True)
            self.settings_path.write_text(
                json.dumps(settings, indent=2, sort_keys=True) + "\n", encoding="utf-8"
            )
        self._drop_partial_line()
        new = not self.results_path.exists() or self.results_path.stat().st_size == 0
        self._handle = open(self.results_path, "a", newline="", encoding="utf-8")
        self._writer = csv.DictWriter(self._handle, fieldnames=list(COLUMNS), extrasaction="raise")
        if new:
            self._writer.writeheader()
            self._flush()
        return finished

    def _check_header(self) -> None:
        """Refuse to resume a results file whose columns differ from :data:`COLUMNS`."""
        if not self.results_path.exists():
            return
        with open(self.results_path, encoding="utf-8", newline="") as handle:
            header = next(csv.reader(handle), list(COLUMNS))
        if header != list(COLUMNS):
            raise ConfigError(
                f"--resume: {self.results_path} has other columns (written by another "
                "version); use another --out or run without --resume"
            )

    def _drop_partial_line(self) -> None:
        """Cut a last line that a kill left without its newline."""
        if not self.results_path.exists():
            return
        data = self.results_path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.results_path, "r+b") as handle:
                handle.truncate(data.rfind(b"\n") + 1)

    def _flush(self) -> None:
        handle = cast(IO[str], self._handle)  # open
        handle.flush()
        os.fsync(handle.fileno())

    def append(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Write ``rows`` (mappings with keys from :data:`COLUMNS`) and flush them to disk."""
        if self._writer is None:
            raise RuntimeError("ResultsStore.open() first")
        for row in rows:
            self._writer.writerow({key: _cell(row.get(key)) for key in COLUMNS})
        self._flush()

    def read(self) -> list[dict[str, Any]]:
        """Every complete row of the results file, typed per :data:`COLUMNS`."""
        if not self.results_path.exists():
            return []
        text = self.results_path.read_text(encoding="utf-8")
        if text and not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]
        reader = csv.DictReader(text.splitlines())
        return [
            {k: _parse(COLUMNS[k], v or "") for k, v in row.items() if k in COLUMNS}
            for row in reader
        ]

    def close(self) -> None:
        """Close the results file."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
            self._writer = None

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["COLUMNS", "OUTCOMES", "RESULTS_FILE", "SETTINGS_FILE", "ResultsStore"]
