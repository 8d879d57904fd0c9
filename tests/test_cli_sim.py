"""The demo, simulate and plot-field commands: outputs, JSON on stdout, one-line errors."""

from __future__ import annotations

import json
from dataclasses import fields

import pytest

from safety_filter.cli import main
from safety_filter.sim import Metrics
from safety_filter.sim.metrics import json_key


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_json_is_one_object_with_the_metric_keys(capsys, tmp_path):
    code, out, err = run_cli(
        capsys, "simulate", "--scenario", "crossing", "--robot", "go1", "--duration", "6", "--json"
    )
    assert code == 0
    data = json.loads(out)  # exactly one JSON document on stdout, nothing else
    assert set(data) == {json_key(f.name) for f in fields(Metrics)}
    assert data["min_separation_m"] > 0 and data["tick_time_p99_s"] > 0
    assert data["scenario"] == "crossing" and data["robot"] == "go1"
    assert data["ticks_inside_safety_moving_towards"] == 0
    assert "Traceback" not in err


def test_simulate_writes_log_figure_and_metrics(capsys, tmp_path):
    out_dir = tmp_path / "out"
    code, out, _ = run_cli(
        capsys,
        "simulate",
        "--scenario",
        "approach-standing",
        "--seed",
        "2",
        "--noise",
        "0.02",
        "--out",
        str(out_dir),
    )
    assert code == 0
    stem = "approach-standing-scout_mini"
    for suffix in (".jsonl", ".png", "-metrics.json"):
        assert (out_dir / f"{stem}{suffix}").stat().st_size > 0
    assert "physical-interaction zone" in out
    metrics = json.loads((out_dir / f"{stem}-metrics.json").read_text())
    assert metrics["seed"] == 2 and metrics["stop_zone"] == "physical_interaction"


def test_simulate_reports_progress_on_stderr(capsys):
    code, out, err = run_cli(
        capsys, "simulate", "--scenario", "passing", "--duration", "6", "--json"
    )
    assert code == 0
    assert "t = 5 s of 6 s" in err
    json.loads(out)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--scenario", "moonwalk"], "invalid choice: 'moonwalk'"),
        (["simulate", "--scenario", "crossing", "--robot", "r2d2"], "argument --robot"),
        (
            ["simulate", "--scenario", "crowd-replay", "--people-file", "/nonexistent.txt"],
            "does not exist",
        ),
        (["simulate", "--scenario", "crossing", "--dropout", "1.5"], "dropout"),
        (["plot-field", "--speed", "-1"], "--speed"),
        (["simulate", "--scenario", "crossing", "--people-file", __file__], "scenario only"),
        (["simulate", "--scenario", "crossing", "--duration", "-3"], "duration"),
    ],
)
def test_errors_are_one_line_without_traceback(capsys, argv, needle):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out == ""


def test_malformed_people_file_names_file_and_line(capsys, tmp_path):
    bad = tmp_path / "people.txt"
    bad.write_text("0 1 0.0 0.0\n10 1 0.4\n")
    code, _, err = run_cli(
        capsys, "simulate", "--scenario", "crowd-replay", "--people-file", str(bad)
    )
    assert code == 2
    assert f"{bad}:2:" in err and len(err.strip().splitlines()) == 1


def test_unwritable_output_folder_is_a_one_line_error(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run_cli(capsys, "plot-field", "--out", str(blocker / "field.png"))
    assert code == 2 and len(err.strip().splitlines()) == 1


def test_demo_writes_figure_and_animation(capsys, tmp_path):
    out_dir = tmp_path / "demo"
    code, out, _ = run_cli(capsys, "demo", "--out", str(out_dir))
    assert code == 0
    names = ("approach-walking.png", "approach-walking-progression.png", "approach-walking.gif")
    for name in (*names, "approach-walking.jsonl"):
        assert (out_dir / name).stat().st_size > 10_000
    assert "physical-interaction zone" in out
    assert "closest approach" in out and "filter tick" in out and "set-up" in out
    assert "ticks back to back" in out  # a simulation's ticks, not a control loop's
    assert str(out_dir) in out


def test_plot_field(capsys, tmp_path):
    path = tmp_path / "field.png"
    code, out, _ = run_cli(
        capsys, "plot-field", "--speed", "1.2", "--heading", "30", "--out", str(path)
    )
    assert code == 0 and path.stat().st_size > 20_000 and str(path) in out


def test_summary_separates_people_walking_up_from_the_robot_approaching():
    from dataclasses import replace

    from safety_filter.commands.simulate import crowd_line, summary_lines
    from safety_filter.sim.scenarios import BUNDLED_CROWD

    base = Metrics(**{f.name: None for f in fields(Metrics)})
    m = replace(
        base,
        scenario="crowd-replay",
        robot="scout_mini",
        simulated_time=25.0,
        ticks=500,
        end_reason="duration",
        min_separation=0.44,
        min_safety_margin=-1.10,
        ticks_inside_safety=30,
        ticks_inside_safety_moving_towards=0,
    )
    text = "\n".join(summary_lines(m))
    assert "1.10 m inside their safety distance on 30 ticks" in text
    assert "at rest or moving away" in text and "never inside" not in text
    assert "UNSAFE" in "\n".join(summary_lines(replace(m, ticks_inside_safety_moving_towards=2)))
    assert "bundled synthetic crowd" in crowd_line(f"/x/{BUNDLED_CROWD}")
    assert "students003.txt" in crowd_line("/data/students003.txt")


def test_summary_says_whether_the_ticks_were_paced():
    """The tick times are labelled: back to back (a simulation) or one per control period (a
    real-time run), which costs more (docs/benchmarking.md, "Paced ticks")."""
    from dataclasses import replace
    from types import SimpleNamespace

    import numpy as np

    from safety_filter.commands.simulate import summary_lines

    base = Metrics(**{f.name: None for f in fields(Metrics)})
    m = replace(
        base, scenario="crossing", robot="go1", simulated_time=2.0, ticks=40,
        end_reason="duration", tick_time_p50=4e-4, tick_time_p99=9e-4, tick_time_max=1e-3,
        fallback_count=0,
    )  # fmt: skip
    log = SimpleNamespace(header={}, dt=0.05, t=np.arange(40) * 0.05, tick_time=np.full(40, 4e-4))
    simulated = "\n".join(summary_lines(m, log))
    assert "ticks back to back" in simulated and "Paced ticks" in simulated
    paced = "\n".join(summary_lines(m, log, paced=True))
    assert "one tick every 50 ms" in paced and "back to back" not in paced
