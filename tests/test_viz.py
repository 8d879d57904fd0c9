"""Pictures render (Agg) from synthetic logs; matplotlib missing gives MissingDependencyError."""

from __future__ import annotations

import builtins

import pytest
from sim_logs import approach_log, header, tick

from safety_filter import viz
from safety_filter.exceptions import InvalidInputError, MissingDependencyError
from safety_filter.proxemics import ProxemicParams
from safety_filter.sim import RunLog
from safety_filter.types import Person

pytest.importorskip("matplotlib")


def crossing_log() -> RunLog:
    ticks = []
    for k in range(60):
        t = 0.1 * k
        person = [(7, 4.0, -3.0 + 1.0 * t, 0.0, 1.0, False), (8, 8.0, 1.5, 0.0, 0.0, False)]
        ticks.append(tick(t, 0.8 * t, 0.0, 0.8, people=person))
    return RunLog(header(goal=[6.0, 0.0]), ticks)


def test_zone_outlines_stretch_ahead_of_a_walker():
    params = ProxemicParams.paper("scout_mini")
    walker = Person(1, (0.0, 0.0), (1.0, 0.0))
    outlines = viz.zone_outlines(walker, params)
    ahead = outlines[0, :, 0].max()
    behind = -outlines[0, :, 0].min()
    assert ahead == pytest.approx(1.0 * 1.15 + 0.65)
    assert 0.65 <= behind < 0.67  # f_rear = 0 straight behind, small k just off it
    assert outlines[4, :, 0].max() == pytest.approx(ahead * params.phi**4)
    standing = viz.zone_outlines(Person(1, (0.0, 0.0)), params)
    assert standing[1, :, 1].max() == pytest.approx(0.65 * params.phi)


def test_plot_run_writes_png(tmp_path):
    for name, log in (("approach", approach_log()), ("crossing", crossing_log())):
        path = tmp_path / f"{name}.png"
        fig = viz.plot_run(log, path)
        assert path.stat().st_size > 20_000
        assert len(fig.axes) in (2, 3)  # top-down, profile (+ twin distance axis over time)


def test_progression_png(tmp_path):
    log = approach_log()
    a, b, c = viz.progression_ticks(log)
    assert a < b < c
    speed = [log.ticks[k]["robot"]["vx"] for k in (a, b, c)]
    assert speed[0] == pytest.approx(1.0) and speed[2] == pytest.approx(0.0, abs=1e-9)
    viz.plot_progression(log, tmp_path / "progression.png")
    assert (tmp_path / "progression.png").stat().st_size > 20_000


def test_animation_gif(tmp_path):
    from PIL import Image

    log = crossing_log()
    path = viz.animate_run(log, tmp_path / "run.gif", max_frames=6)
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with Image.open(path) as gif:
        # real time: the frames together last as long as the run
        played = gif.n_frames * gif.info["duration"] / 1000
        assert played == pytest.approx(len(log.ticks) * log.dt, rel=0.2)


def test_animation_rejects_unknown_suffix(tmp_path):
    with pytest.raises(InvalidInputError, match=r"gif or \.mp4"):
        viz.animate_run(crossing_log(), tmp_path / "run.avi")


def test_speed_field_png(tmp_path):
    person = Person(1, (0.0, 0.0), (1.0, 0.4))
    fig = viz.plot_speed_field(
        person, ProxemicParams.paper("go1"), tmp_path / "field.png", resolution=60
    )
    assert (tmp_path / "field.png").stat().st_size > 20_000
    assert fig.axes


def test_empty_log_rejected():
    with pytest.raises(InvalidInputError):
        viz.plot_run(RunLog(header(), []))


def test_missing_matplotlib_names_the_extra(monkeypatch):
    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    with pytest.raises(MissingDependencyError, match=r"safety-filter\[plot\]"):
        viz.plot_speed_field(Person(1, (0.0, 0.0)))


def test_mp4_without_ffmpeg_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(viz.shutil, "which", lambda name: None)
    with pytest.raises(InvalidInputError, match="ffmpeg"):
        viz.animate_run(crossing_log(), tmp_path / "run.mp4")


@pytest.mark.skipif(viz.shutil.which("ffmpeg") is None, reason="ffmpeg not installed")
def test_mp4_with_ffmpeg(tmp_path):
    path = viz.animate_run(crossing_log(), tmp_path / "run.mp4", max_frames=6)
    assert path.stat().st_size > 1000
