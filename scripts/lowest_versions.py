"""Run the tests against the lowest versions that pyproject.toml allows.

    python scripts/lowest_versions.py [--venv DIR] [--extras test] [-- PYTEST ARGUMENTS]

Creates a fresh virtual environment (``--venv``, default a temporary folder), installs uv into it
from PyPI unless ``uv`` is on PATH, and has uv install every requirement that pyproject.toml names
(the core dependencies and those of ``--extras``, default ``test``: every extra the test suite
uses, pytest and hypothesis) at the lowest version allowed that has a wheel for this Python
(``uv pip install --resolution lowest-direct --only-binary <each of them>``; the requirements of
those packages resolve as usual, from source where they have no wheel, as ROS's empy). The
package itself is not installed: the tests import it from this
work tree. Prints each requirement's floor beside the version installed (a version above the
floor means the floor has no wheel for this Python), then runs pytest (default: the whole suite,
``-q``) and exits with pytest's exit code.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
#: A requirement's name and its lower bound (``name[extras]>=floor``), markers ignored.
REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?\s*(?:>=\s*([^,;\s]+))?")


def requirements(project: dict, extras: list[str]) -> list[str]:
    """The core dependencies and those of ``extras``; ``safety-filter[a,b]`` expands to the
    requirements of extras a and b."""
    out = list(project.get("dependencies", []))
    optional = project.get("optional-dependencies", {})
    todo, done = list(extras), set()
    while todo:
        extra = todo.pop()
        if extra in done:
            continue
        if extra not in optional:
            raise SystemExit(f"--extras: no extra {extra!r} in pyproject.toml")
        done.add(extra)
        for requirement in optional[extra]:
            name = REQUIREMENT.match(requirement)
            if name and name.group(1) == project["name"]:
                todo += re.search(r"\[([^\]]*)\]", requirement).group(1).split(",")
            elif requirement not in out:
                out.append(requirement)
    return out


def _release(version: str) -> tuple[int, ...]:
    """``"1.24"`` and ``"1.24.0"`` alike: the numeric release, trailing zeros dropped."""
    parts = [int(p) for p in re.findall(r"\d+", version.split("+")[0])[:4]]
    while parts and parts[-1] == 0:
        parts.pop()
    return tuple(parts)


def _run(argv: list[str], **kwargs) -> subprocess.CompletedProcess:
    print("+", " ".join(argv), flush=True)
    return subprocess.run(argv, check=True, **kwargs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--venv", type=Path, help="where to create the venv (default: temporary)")
    parser.add_argument(
        "--extras", default="test", help="comma-separated extras to install (default: test)"
    )
    parser.add_argument("pytest", nargs="*", help="pytest arguments (after --; default: -q)")
    args = parser.parse_args(argv)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    wanted = requirements(project, [e for e in args.extras.split(",") if e])
    venv = args.venv or Path(tempfile.mkdtemp(prefix="lowest-versions-"))
    if venv.exists() and any(venv.iterdir()):
        raise SystemExit(f"--venv {venv}: not empty (the environment must be fresh)")
    _run([sys.executable, "-m", "venv", str(venv)])
    python = venv / ("Scripts" if os.name == "nt" else "bin") / "python"
    uv = shutil.which("uv")
    if uv is None:
        _run([str(python), "-m", "pip", "install", "--quiet", "uv"])
        uv = str(python.parent / "uv")
    # wheels only for the requirements named here (their floors must have one); the packages
    # they pull in resolve as usual, sdists included (ROS's empy has no wheel)
    names = sorted({REQUIREMENT.match(requirement).group(1) for requirement in wanted})
    lowest = ["--resolution", "lowest-direct", *(f"--only-binary={name}" for name in names)]
    _run([uv, "pip", "install", "--python", str(python), *lowest, *wanted])
    listed = _run(
        [uv, "pip", "list", "--python", str(python), "--format", "json"],
        capture_output=True,
        text=True,
    )
    installed = {
        re.sub(r"[-_.]+", "-", item["name"]).lower(): item["version"]
        for item in json.loads(listed.stdout)
    }
    print(f"\n{'requirement':<60} {'floor':<10} installed")
    for requirement in wanted:
        name, floor = REQUIREMENT.match(requirement).groups()
        version = installed.get(re.sub(r"[-_.]+", "-", name).lower(), "-")
        above = floor is not None and version != "-" and _release(version) != _release(floor)
        note = "  (above the floor)" if above else ""
        print(f"{requirement:<60} {floor or '':<10} {version}{note}")
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    tests = args.pytest or ["-q"]
    print(flush=True)
    command = [str(python), "-m", "pytest", "-p", "no:cacheprovider", *tests]
    print("+", " ".join(command), flush=True)
    return subprocess.run(command, cwd=ROOT, env=environment).returncode


if __name__ == "__main__":
    sys.exit(main())
