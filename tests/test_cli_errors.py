"""Every subcommand, given bad values, prints one line on stderr and exits non-zero (no traceback).

The mistakes are checked in-process through :func:`safety_filter.cli.main` (fast), and a few
through a real ``python -m safety_filter`` process.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from safety_filter.cli import main

ROOT = Path(__file__).resolve().parents[1]

#: (argv, text the one line must contain). ``{tmp}`` is a writable folder, ``{file}`` an
#: existing file in it, ``{csv}`` a valid personalization CSV, ``{robot}`` a profile without
#: ``base`` and with keys missing.
SIM = ["simulate", "--scenario", "crossing"]
RUN = ["run", "--platform", "go1-sim", "--scenario", "crossing"]
FIT = ["personalize", "fit", "{csv}", "--features", "theta"]
PREDICT = ["personalize", "predict", "--features", "theta"]
MISTAKES: list[tuple[list[str], str]] = [
    (["--log-level", "loud", "zones"], "--log-level"),
    (["demo", "--out", "{file}"], "--out"),
    (["demo", "--robot", "tank"], "--robot"),
    ([*SIM, "--seed", "-1"], "--seed"),
    ([*SIM, "--duration", "0"], "--duration"),
    ([*SIM, "--noise", "-0.1"], "--noise"),
    ([*SIM, "--dropout", "1"], "--dropout"),
    ([*SIM, "--latency", "nan"], "--latency"),
    ([*SIM, "--out", "{file}"], "--out"),
    ([*SIM, "--robot", "{tmp}/none.toml"], "--robot"),
    ([*SIM, "--robot", "{robot}"], "missing keys"),
    ([*SIM, "--config", "{tmp}/none.toml"], "--config"),
    ([*SIM, "--config", "{file}", "--robot", "go1"], "--robot"),
    (["simulate", "--scenario", "walk"], "--scenario"),
    (["plot-field", "--out", "field.txt"], "--out"),
    (["plot-field", "--out", "{tmp}"], "--out"),
    (["plot-field", "--out", "{tmp}/missing/field.png"], "--out"),
    (["plot-field", "--heading", "inf"], "--heading"),
    (["plot-field", "--speed", "-1"], "--speed"),
    (["plot-field", "--speed", "1e9"], "--speed"),
    (["plot-field", "--extent", "0"], "--extent"),
    (["plot-field", "--extent", "1e300"], "--extent"),
    (["plot-field", "--robot", "{robot}"], "missing keys"),
    (["zones", "--v-rel", "-1"], "--v-rel"),
    (["zones", "--v-rel", "1e308", "--json"], "--v-rel"),
    (["zones", "--v-rel", "fast"], "--v-rel"),
    (["zones", "--phi", "1"], "--phi"),
    (["zones", "--f-v", "2"], "--f-v"),
    (["zones", "--t1", "-0.1"], "--t1"),
    ([*FIT, "--out", "/nonexistent_dir/r.toml"], "--out"),
    ([*FIT, "--out", "{tmp}"], "--out"),
    ([*FIT, "--seed", "-1"], "--seed"),
    ([*FIT, "--test-fraction", "1"], "--test-fraction"),
    (["personalize", "fit", "{tmp}/none.csv", "--features", "theta"], "none.csv"),
    ([*PREDICT[:3], "theta,height", "--theta", "90", "--height", "-170"], "--height"),
    ([*PREDICT, "--theta", "inf"], "--theta"),
    ([*PREDICT, "--theta", "300", "--strict"], "--theta"),
    (["personalize", "predict", "--row", "{tmp}/none.toml", "--theta", "90"], "--row"),
    (["verify", "--seed", "-1"], "--seed"),
    (["verify", "--out", "{file}"], "--out"),
    (["verify", "--out", "/proc/nope"], "--out"),
    (["verify", "--cases", "-1"], "--cases"),
    (["verify", "--workers", "0"], "--workers"),
    (["verify", "--config", "{tmp}"], "--config"),
    ([*RUN, "--port", "70000"], "--port"),
    ([*RUN, "--local-port", "-1"], "--local-port"),
    ([*RUN, "--seed", "-1"], "--seed"),
    ([*RUN, "--duration", "-1"], "--duration"),
    ([*RUN, "--log", "/proc/nope/log.jsonl"], "--log"),
    ([*RUN, "--log", "{tmp}"], "--log"),
    (["run", "--platform", "tank", "--scenario", "crossing"], "--platform"),
    ([*RUN, "--people-file", "{file}"], "crowd-replay"),
    (["ros", "--params", "{tmp}/none.yaml"], "--params"),
    (["ros", "--params", "{file}"], "--params"),
    (["replay", "{tmp}/none", "--out", "{tmp}/out"], "BAG"),
    (["replay", "{file}", "--out", "{tmp}/out"], "BAG"),
]


@pytest.fixture
def places(tmp_path):
    file = tmp_path / "file.toml"
    file.write_text('robot = "go1"\n')
    csv = tmp_path / "samples.csv"
    rows = [f"{theta},{170 + theta % 7},{60 + theta / 10}" for theta in range(0, 200, 10)]
    csv.write_text("theta_deg,height_cm,distance_cm\n" + "\n".join(rows) + "\n")
    robot = tmp_path / "hovercraft.toml"
    robot.write_text('name = "hovercraft"\nkinematics = "holonomic"\n')
    return {"tmp": str(tmp_path), "file": str(file), "csv": str(csv), "robot": str(robot)}


def _fill(argv: list[str], places: dict[str, str]) -> list[str]:
    return [arg.format(**places) for arg in argv]


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "needle"), MISTAKES, ids=lambda v: " ".join(v) if isinstance(v, list) else None
)
def test_a_mistake_is_one_line_and_a_nonzero_exit(capsys, places, argv, needle):
    code = main(_fill(argv, places))
    out, err = capsys.readouterr()
    assert code != 0
    line = _one_line(err)
    assert line.startswith("safety-filter") and "error:" in line
    assert needle in line
    assert out == ""


def test_every_subcommand_has_a_mistake_listed():
    from safety_filter.cli import COMMANDS

    listed = {argv[0] if not argv[0].startswith("-") else argv[2] for argv, _ in MISTAKES}
    assert {name.replace("_", "-") for name in COMMANDS} <= listed


def test_a_bad_native_setting_in_the_environment_is_named(capsys, monkeypatch):
    monkeypatch.setenv("SAFETY_FILTER_NATIVE", "bogus")
    assert main(["zones"]) == 2
    assert "SAFETY_FILTER_NATIVE='bogus'" in _one_line(capsys.readouterr().err)


def test_zones_json_is_strict_json_for_large_finite_speeds(capsys):
    assert main(["zones", "--v-rel", "1e6", "--json"]) == 0
    body = json.loads(capsys.readouterr().out, parse_constant=pytest.fail)
    assert body["d_safety"] > 1e6


def test_log_level_shows_the_library_logging(capsys):
    assert main(["--log-level", "debug", "zones"]) == 0
    logging.getLogger("safety_filter.test").debug("visible")
    assert "safety-filter: DEBUG: safety_filter.test: visible" in capsys.readouterr().err
    assert main(["zones"]) == 0
    logging.getLogger("safety_filter.test").info("hidden")
    assert "hidden" not in capsys.readouterr().err
    assert main(["-v", "zones"]) == 0
    logging.getLogger("platforms.test").info("shown")
    assert "INFO: platforms.test: shown" in capsys.readouterr().err


def _process(*argv: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "safety_filter", *argv],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), **env},
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("argv", "env", "needle"),
    [
        ([*SIM, "--seed", "-1"], {}, "--seed"),
        (
            [*RUN, "--port", "70000"],
            {},
            "--port",
        ),
        (["zones"], {"SAFETY_FILTER_NATIVE": "bogus"}, "SAFETY_FILTER_NATIVE"),
    ],
)
def test_a_mistake_in_a_real_process(argv, env, needle):
    done = _process(*argv, **env)
    assert done.returncode == 2 and done.stdout == ""
    assert needle in _one_line(done.stderr)


def test_python_m_safety_filter_runs_the_command():
    done = _process("zones", "--v-rel", "1", "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["d_safety"] == pytest.approx(1.6)
