"""Campaign machinery of safety_filter.verify: results file, resume, CLI, report, pool and Dask.

These runs use the analytic check only (``closed_loop=0``) so they stay fast; the closed loop is
exercised in test_verify_closed_loop.py.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import time

import pytest

from safety_filter.cli import main
from safety_filter.exceptions import ConfigError
from safety_filter.verify import SweepSettings, load_targets, run_campaign
from safety_filter.verify import campaign as campaign_module
from safety_filter.verify.store import ResultsStore

ANALYTIC = SweepSettings.quick(closed_loop=0)
REAL_EVALUATE = campaign_module.evaluate_cases
PASSING_TOML = """
robot = "scout_mini"

[verify]
approach = "orthogonal"
detection_capability = 0.03   # C = 8 (30 - 14) mm = 0.128 m
"""


def _targets(tmp_path, text=PASSING_TOML):
    path = tmp_path / "config.toml"
    path.write_text(text, encoding="utf-8")
    return load_targets(path, None, None), path


class Killed(Exception):
    """Stands for the campaign being killed (pytest reserves KeyboardInterrupt for itself)."""


def _record_evaluations(monkeypatch, fail_after: int | None = None):
    seen: list[str] = []
    real = REAL_EVALUATE

    def recording(cases, context):
        if fail_after is not None and len(seen) >= fail_after:
            raise Killed
        seen.extend(case.id for case in cases)
        return real(cases, context)

    monkeypatch.setattr(campaign_module, "evaluate_cases", recording)
    return seen


def test_results_are_written_as_they_complete_and_resume_skips_them(tmp_path, monkeypatch):
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    seen = _record_evaluations(monkeypatch, fail_after=1)
    sweep = SweepSettings(**{**ANALYTIC.__dict__, "robot_speeds": 9})  # 9*4*3 = 108 cases, 2 tasks
    with pytest.raises(Killed):
        run_campaign(targets, iso, out, sweep=sweep, report=False)
    written = ResultsStore(out).read()
    assert [row["case_id"] for row in written] == seen  # the finished task is on disk
    assert 0 < len(written) < 108

    # A kill during a write leaves a cut-off line: it is dropped and that case redone.
    with open(out / "results.csv", "a", encoding="utf-8") as handle:
        handle.write("a-scout_mini-deadbeef00,analytic,scout_mi")
    first = {row["case_id"] for row in written}
    seen = _record_evaluations(monkeypatch)
    result = run_campaign(targets, iso, out, sweep=sweep, resume=True, report=False)
    assert result.computed == 108 - len(first)
    assert first.isdisjoint(seen)
    ids = [row["case_id"] for row in result.rows]
    assert len(ids) == len(set(ids)) == 108
    assert result.passed


def test_resume_refuses_other_settings(tmp_path):
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    run_campaign(targets, iso, out, sweep=ANALYTIC, report=False)
    with pytest.raises(ConfigError, match="other settings"):
        run_campaign(
            targets, iso.with_(intrusion=0.2), out, sweep=ANALYTIC, resume=True, report=False
        )


def test_resume_names_each_setting_that_differs(tmp_path):
    """The refusal names the differing keys, down to a field of a filter configuration (its TOML
    text compared key by key), not just the top-level entry."""
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    run_campaign(targets, iso, out, sweep=ANALYTIC, report=False)
    settings = out / "settings.json"
    stored = json.loads(settings.read_text(encoding="utf-8"))
    (name,) = stored["configs"]
    stored["configs"][name] = stored["configs"][name].replace("blas_threads = 1", "")
    settings.write_text(json.dumps(stored), encoding="utf-8")
    pattern = (
        rf"other settings \(configs\.{name}\.blas_threads, iso\.intrusion, iso\.intrusion_in_use\)"
    )
    with pytest.raises(ConfigError, match=pattern):
        run_campaign(
            targets, iso.with_(intrusion=0.2), out, sweep=ANALYTIC, resume=True, report=False
        )


def test_differences_of_settings():
    from safety_filter.verify.store import differences

    assert differences({"a": 1, "b": {"c": 2}}, {"a": 1, "b": {"c": 2}}) == []
    assert differences({"a": 1, "b": {"c": 2}}, {"b": {"c": 3}, "d": 0}) == ["a", "b.c", "d"]
    assert differences({"t": "x = 1\ny = 2\n"}, {"t": "y = 2\nx = 1\n"}) == []  # same TOML
    assert differences({"t": "x = 1\n"}, {"t": "x = 2\n"}) == ["t.x"]
    assert differences({"s": "scout_mini"}, {"s": "go1"}) == ["s"]  # not TOML: the whole value


def test_resume_refuses_a_campaign_of_another_method(tmp_path):
    """A campaign written before the evaluation method changed (its settings without this
    revision) is not extended with rows judged the new way."""
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    run_campaign(targets, iso, out, sweep=ANALYTIC, report=False)
    settings = out / "settings.json"
    stored = json.loads(settings.read_text(encoding="utf-8"))
    assert stored.pop("method") == campaign_module.METHOD
    settings.write_text(json.dumps(stored), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"other settings \(method\)"):
        run_campaign(targets, iso, out, sweep=ANALYTIC, resume=True, report=False)


def test_more_cases_extend_a_campaign(tmp_path, monkeypatch):
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    run_campaign(targets, iso, out, sweep=ANALYTIC, report=False)
    seen = _record_evaluations(monkeypatch)
    bigger = SweepSettings(**{**ANALYTIC.__dict__, "approach_angles": 5})  # adds 45, 135 deg
    result = run_campaign(targets, iso, out, sweep=bigger, resume=False, report=False)
    assert result.computed == len(result.rows)  # without --resume everything is redone
    assert len(seen) == len(result.rows)


def test_process_pool_gives_the_serial_results(tmp_path):
    (targets, iso), _ = _targets(tmp_path)
    serial = run_campaign(targets, iso, tmp_path / "a", sweep=ANALYTIC, report=False)
    pooled = run_campaign(targets, iso, tmp_path / "b", sweep=ANALYTIC, workers=2, report=False)
    by_id = {row["case_id"]: row["margin"] for row in serial.rows}
    assert {row["case_id"]: row["margin"] for row in pooled.rows} == by_id


def test_dask_local_cluster_on_loopback(tmp_path):
    distributed = pytest.importorskip("distributed")
    (targets, iso), _ = _targets(tmp_path)
    serial = run_campaign(targets, iso, tmp_path / "a", sweep=ANALYTIC, report=False)
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        result = run_campaign(
            targets, iso, tmp_path / "b", sweep=ANALYTIC, scheduler=address, report=False
        )
    assert {r["case_id"]: r["margin"] for r in result.rows} == {
        r["case_id"]: r["margin"] for r in serial.rows
    }


def test_cli_exit_codes_json_and_report(tmp_path, capsys):
    _, config = _targets(tmp_path)
    out = tmp_path / "pass"
    code = main(
        [
            "verify",
            "--config",
            str(config),
            "--quick",
            "--cases",
            "0",
            "--workers",
            "1",
            "--out",
            str(out),
            "--json",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0
    summary = json.loads(captured.out)  # nothing but the JSON on stdout
    assert summary["passed"] and summary["verdict"] == "PASS"
    assert summary["counts"]["violations"] == summary["counts"]["errors"] == 0
    assert "cases" in captured.err  # the progress bar
    assert summary == json.loads((out / "summary.json").read_text(encoding="utf-8"))
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "Verdict: PASS" in report and "| numpy |" in report and "detection_capability" in report
    for name in ("margin_vs_speed.png", "heatmap.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"

    # A leg-height area scanner (ISO 13855 parallel approach, C = 0.85 m) fails r_p = 0.45 m.
    scanner = tmp_path / "scanner.toml"
    scanner.write_text('robot = "go1"\n[verify]\napproach = "parallel"\n', encoding="utf-8")
    code = main(
        [
            "verify",
            "--config",
            str(scanner),
            "--quick",
            "--cases",
            "0",
            "--workers",
            "1",
            "--out",
            str(tmp_path / "fail"),
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == 1
    assert summary["verdict"] == "FAIL"
    assert summary["violating_cases"] and summary["violating_cases"][0].startswith("a-go1-")
    worst = summary["worst_cases"][0]
    assert worst["margin"] < 0 and "robot_speed" in worst["parameters"]


@pytest.mark.parametrize(
    "argv",
    [
        ["verify", "--robot", "r2d2"],
        ["verify", "--workers", "0"],
        ["verify", "--standard", "iso1"],
    ],
)
def test_cli_usage_errors_exit_2(argv, capsys):
    assert main(argv) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_cli_input_errors_exit_2(tmp_path, capsys):
    assert main(["verify", "--config", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 2
    bad = tmp_path / "bad.toml"
    bad.write_text('robot = "go1"\n[verify]\nintrusoin = 0.1\n', encoding="utf-8")
    assert main(["verify", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "intrusoin" in capsys.readouterr().err
    assert (
        main(["verify", "--config", str(bad), "--robot", "scout_mini", "--out", str(tmp_path)]) == 2
    )


def test_killed_cli_campaign_resumes_without_redoing_cases(tmp_path, monkeypatch):
    """SIGKILL a real ``safety-filter verify`` while it runs, once some closed-loop rows are on
    disk (each finished case is flushed as it finishes), then resume: the finished cases are not
    computed again and the campaign completes."""
    (targets, iso), config = _targets(tmp_path)
    out = tmp_path / "out"
    process = _verify_process(config, out, cases=3, workers=1)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and process.poll() is None:
            if sum(row["kind"] == "closed_loop" for row in _rows_on_disk(out)) >= 1:
                break
            time.sleep(0.05)
        assert process.poll() is None, "the campaign ended before the kill"
        process.send_signal(signal.SIGKILL)
        assert process.wait(timeout=30) == -signal.SIGKILL  # the kill landed mid-campaign
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
    assert not (out / "summary.json").exists()
    finished = {row["case_id"] for row in ResultsStore(out).read()}
    assert any(c.startswith("c-") for c in finished)
    seen = _record_evaluations(monkeypatch)
    sweep = SweepSettings.quick(closed_loop=3)
    result = run_campaign(targets, iso, out, sweep=sweep, resume=True, report=False)
    assert finished.isdisjoint(seen)
    assert 0 < result.computed == len(seen) == len(result.rows) - len(finished)
    assert len({row["case_id"] for row in result.rows}) == len(result.rows)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('solver = "gurobi"\n', "solver"),  # unknown solver
        ('solver = "qpsolvers:gurobi"\n', "solver"),  # solver whose package is missing
        ('solvr = "daqp"\n', "solvr"),  # unknown key
        ("dt = -0.05\n", "dt"),  # impossible value
        ('personalization = "no-such-rows.toml"\n', "personalization"),
        ("verify = 3\n", "verify"),
        ("[verify]\nhuman_speed_max = -1.6\n", "human_speed_max"),
        ("[verify.plant]\ndecel = 0.0\n", "decel"),
        ("[verify.plant]\nbrakes = 2.0\n", "brakes"),
    ],
)
def test_configuration_is_checked_before_the_first_case(tmp_path, monkeypatch, capsys, text, key):
    """A configuration that cannot run stops verify before any case: exit 2, one line naming
    the key, nothing evaluated, no results file."""
    seen = _record_evaluations(monkeypatch)
    config = tmp_path / "bad.toml"
    config.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    argv = ["verify", "--config", str(config), "--quick", "--workers", "1", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert key in err
    assert seen == [] and not (out / "results.csv").exists()


def _erring_analytic(monkeypatch, fails):
    """Make the analytic evaluation raise for the cases where ``fails(params)``."""
    from safety_filter.verify import analytic

    real = analytic.evaluate_analytic

    def evaluate(case, config, plant, iso):
        if fails(case.params):
            raise ZeroDivisionError("deliberate")
        return real(case, config, plant, iso)

    monkeypatch.setattr(analytic, "evaluate_analytic", evaluate)


def _cli(config, out, capsys):
    argv = ["verify", "--config", str(config), "--quick", "--cases", "0", "--workers", "1"]
    code = main([*argv, "--out", str(out)])
    return code, capsys.readouterr()


def test_a_case_that_errors_is_an_error_never_a_pass_or_violation(tmp_path, monkeypatch, capsys):
    _, config = _targets(tmp_path)
    _erring_analytic(monkeypatch, lambda p: p["robot_speed"] == 0.0)
    out = tmp_path / "out"
    code, captured = _cli(config, out, capsys)
    assert code == 2  # ERROR: no violation, some cases not evaluated
    assert captured.out.startswith("ERROR: ")
    assert "error in 12 cases: ZeroDivisionError: deliberate" in captured.out
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["verdict"] == "ERROR" and not summary["passed"]
    counts = summary["counts"]
    assert (counts["cases"], counts["errors"], counts["violations"]) == (60, 12, 0)
    assert counts["passed"] + counts["not_applicable"] == 48
    assert summary["errors"] == {"ZeroDivisionError: deliberate": 12}
    assert len(summary["error_cases"]) == 12 and not summary["violating_cases"]
    assert all(case["outcome"] != "error" for case in summary["worst_cases"])
    rows = ResultsStore(out).read()
    erred = [row for row in rows if row["outcome"] == "error"]
    assert len(erred) == 12
    assert all(r["passed"] is None and r["margin"] is None and r["error"] for r in erred)
    assert {r["outcome"] for r in rows} == {"pass", "not_applicable", "error"}
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "Verdict: ERROR" in report and "| 12 | ZeroDivisionError: deliberate |" in report
    for text in (captured.out, report, (out / "results.csv").read_text(encoding="utf-8")):
        assert "nan" not in text.lower()


def test_a_violation_beside_errors_fails(tmp_path, monkeypatch, capsys):
    scanner = tmp_path / "scanner.toml"  # fails (see test_cli_exit_codes_json_and_report)
    scanner.write_text('robot = "go1"\n[verify]\napproach = "parallel"\n', encoding="utf-8")
    _erring_analytic(monkeypatch, lambda p: p["approach_angle_deg"] == 90.0)
    code, captured = _cli(scanner, tmp_path / "out", capsys)
    assert code == 1 and captured.out.startswith("FAIL: ")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert summary["verdict"] == "FAIL"
    assert summary["counts"]["violations"] > 0 and summary["counts"]["errors"] == 20
    assert set(summary["violating_cases"]).isdisjoint(summary["error_cases"])


def test_a_non_finite_margin_is_an_error(tmp_path, monkeypatch):
    from safety_filter.verify import analytic

    real = analytic.evaluate_analytic

    def evaluate(case, config, plant, iso):
        return {**real(case, config, plant, iso), "margin": float("nan")}

    monkeypatch.setattr(analytic, "evaluate_analytic", evaluate)
    (targets, iso), _ = _targets(tmp_path)
    result = run_campaign(targets, iso, tmp_path / "out", sweep=ANALYTIC, report=False)
    assert result.summary["verdict"] == "ERROR"
    assert result.summary["errors"] == {"non-finite margin nan": 60}
    assert all(row["margin"] is None and row["outcome"] == "error" for row in result.rows)


def test_resume_refuses_a_results_file_with_other_columns(tmp_path):
    (targets, iso), _ = _targets(tmp_path)
    out = tmp_path / "out"
    run_campaign(targets, iso, out, sweep=ANALYTIC, report=False)
    lines = (out / "results.csv").read_text(encoding="utf-8").splitlines()
    old = [lines[0].replace(",outcome", ""), *lines[1:]]  # as written before the column existed
    (out / "results.csv").write_text("\n".join(old) + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="other columns"):
        run_campaign(targets, iso, out, sweep=ANALYTIC, resume=True, report=False)


def _verify_process(config, out, cases, workers):
    """``safety-filter verify`` in a new session (its own process group)."""
    import subprocess
    import sys

    argv = [sys.executable, "-m", "safety_filter.cli", "verify", "--config", str(config)]
    argv += ["--quick", "--cases", str(cases), "--workers", str(workers), "--out", str(out)]
    return subprocess.Popen(
        argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )


def _descendants(pid: int) -> set[int]:
    """Live (not zombie) descendants of ``pid``, from /proc."""
    parents: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="utf-8") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry)] = int(fields[1])
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _rows_on_disk(out) -> list[dict]:
    return ResultsStore(out).read() if (out / "results.csv").exists() else []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_end_when_the_campaign_process_is_killed(tmp_path, sig):
    """Kill a real ``safety-filter verify`` with two workers mid-campaign: its worker processes
    and the resource tracker are gone within a few seconds. SIGKILL ends it at once; SIGTERM
    unwinds it as Ctrl-C does (exit 143, the command line's ``Terminated``), unfinished."""
    _, config = _targets(tmp_path)
    out = tmp_path / "out"
    process = _verify_process(config, out, cases=8, workers=2)
    try:
        deadline = time.monotonic() + 120.0
        children: set[int] = set()
        while time.monotonic() < deadline and process.poll() is None:
            children = _descendants(process.pid)
            if len(children) >= 3 and _rows_on_disk(out):  # 2 workers, the resource tracker
                break
            time.sleep(0.05)
        assert process.poll() is None, "the campaign ended before the kill"
        assert len(children) >= 3, children
        process.send_signal(sig)
        ended = -sig if sig == signal.SIGKILL else 128 + sig
        assert process.wait(timeout=30) == ended  # stopped mid-campaign, not finished
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and any(_alive(pid) for pid in children):
            time.sleep(0.05)
        assert not [pid for pid in children if _alive(pid)]
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)  # whatever of this test is left
        process.wait(timeout=30)
    assert len(_rows_on_disk(out)) < 60 + 8


@pytest.mark.parametrize(
    ("module", "extra", "option"),
    [
        ("matplotlib", "plot", []),  # the report's plots
        ("distributed", "distributed", ["--scheduler", "tcp://127.0.0.1:9"]),
    ],
)
def test_a_missing_extra_stops_verify_before_the_first_case(
    tmp_path, monkeypatch, capsys, module, extra, option
):
    seen = _record_evaluations(monkeypatch)
    monkeypatch.setitem(sys.modules, module, None)  # its import fails
    _, config = _targets(tmp_path)
    out = tmp_path / "out"
    argv = ["verify", "--config", str(config), "--quick", "--workers", "1", "--out", str(out)]
    assert main([*argv, *option]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"safety-filter[{extra}]" in err
    assert seen == [] and not (out / "results.csv").exists()
