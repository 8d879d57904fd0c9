"""The package type-checks: mypy, with the configuration in pyproject.toml, reports no error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_reports_no_errors():
    pytest.importorskip("mypy", reason="mypy is not installed (it is in the test extra)")
    casadi = pytest.importorskip("casadi")
    if not (Path(casadi.__file__).parent / "py.typed").is_file():  # casadi < 3.8
        pytest.skip(f"casadi {casadi.__version__} ships no type stubs (3.8 is the first)")
    done = subprocess.run(
        # files, Python version and overrides come from [tool.mypy] in pyproject.toml
        [sys.executable, "-m", "mypy", "--no-color-output", "--no-error-summary"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    errors = [line for line in done.stdout.splitlines() if ": error:" in line]
    assert done.returncode == 0 and not errors, done.stdout + done.stderr
