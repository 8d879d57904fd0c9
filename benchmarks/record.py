"""Record the benchmark's problem sets through the real SafetyFilter.

    python benchmarks/record.py --out DIR [--quick]

(see :func:`problem_sets`).
"""

from __future__ import annotations

from pathlib import Path

from problem_sets import ProblemSet, saved_sets


def problem_sets(folder: Path, quick: bool, record: bool) -> list[ProblemSet]:
    """The sets in ``folder``: recorded afresh first when ``record`` is True."""
    if record:
        raise NotImplementedError("recording lands with the filter")
    return [ProblemSet.load(folder, name) for name in saved_sets(folder)]
