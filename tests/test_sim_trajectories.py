"""Trajectory files: ETH/UCY and CSV readers, interpolation, finite-difference velocity, errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from safety_filter.exceptions import TrajectoryFormatError
from safety_filter.sim import (
    read_csv_tracks,
    read_eth_ucy,
    read_tracks,
    synthesise_crowd,
    write_csv_tracks,
)
from safety_filter.sim.scenarios import BUNDLED_CROWD, shared_pedestrian_dir

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "pedestrians"


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_eth_ucy_interpolates_to_control_rate(tmp_path):
    # Person 1 walks +x at 1 m/s: 0.4 m per 10 frames (0.4 s).
    rows = "".join(f"{10 * k}\t1.0\t{0.4 * k:.2f}\t2.0\n" for k in range(5))
    tracks = read_eth_ucy(write(tmp_path, "walk.txt", rows))
    assert len(tracks) == 1
    assert tracks.start == 0.0 and tracks.end == pytest.approx(1.6)
    (person,) = tracks.people(0.5)  # between samples: linear interpolation
    assert person.position == pytest.approx((0.5, 2.0))
    assert person.velocity == pytest.approx((1.0, 0.0))
    assert person.id == 1
    assert tracks.people(1.7) == []  # after the last sample the person is gone


def test_eth_ucy_gap_splits_track(tmp_path):
    text = "0 7 0 0\n10 7 0.4 0\n50 7 2.0 0\n60 7 2.4 0\n"
    tracks = read_eth_ucy(write(tmp_path, "gap.txt", text))
    assert len(tracks) == 2
    assert tracks.people(1.0) == []  # inside the gap (0.4 s .. 2.0 s)


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("0 1 0 0\n10 1 0.4\n", 2, "expected 4 fields"),
        ("0 1 0 0\n10 1 x 0\n", 2, "x is not a number"),
        ("0 1 0 0\n\n10 1 0 nan\n", 3, "not finite"),
    ],
)
def test_eth_ucy_malformed_row_names_file_and_line(tmp_path, text, line, what):
    path = write(tmp_path, "bad.txt", text)
    with pytest.raises(TrajectoryFormatError, match=rf"bad\.txt:{line}: .*{what}"):
        read_eth_ucy(path)


def test_csv_with_and_without_velocity(tmp_path):
    text = "# a comment\nt,id,x,y\n0.0,a,0,0\n1.0,a,2,0\n2.0,a,4,1\n"
    tracks = read_csv_tracks(write(tmp_path, "t.csv", text))
    (person,) = tracks.people(1.0)
    assert person.id == "a"
    # Central difference at t=1: ((4,1) - (0,0)) / 2 s.
    assert person.velocity == pytest.approx((2.0, 0.5))
    given = "t,id,x,y,vx,vy,heading\n0,3,0,0,0.5,0,0.1\n1,3,0.5,0,0.5,0,\n"
    tracks = read_csv_tracks(write(tmp_path, "v.csv", given))
    (person,) = tracks.people(0.0)
    assert person.velocity == (0.5, 0.0) and person.heading == pytest.approx(0.1)
    assert person.id == 3


def test_an_unknown_heading_is_interpolated_from_the_known_ones(tmp_path):
    rows = ["0,p,0,0,1,0,3.0", "1,p,1,0,1,0,", "2,p,2,0,1,0,-3.0", "3,p,3,0,1,0,-2.9"]
    tracks = read_csv_tracks(write(tmp_path, "h.csv", "t,id,x,y,vx,vy,heading\n" + "\n".join(rows)))
    heading = {t: tracks.people(t)[0].heading for t in (0.0, 1.0, 1.5, 2.5, 3.0)}
    # The empty cell at t = 1 does not spread: every later heading is known.
    assert None not in heading.values()
    # 3.0 -> -3.0 rad turns the short way, through pi (not through 0).
    assert abs(heading[1.0]) == pytest.approx(math.pi, abs=0.01)
    assert heading[1.5] == pytest.approx(math.remainder(3.0 + 0.75 * (2 * math.pi - 6.0), math.tau))
    assert heading[2.5] == pytest.approx(-2.95) and heading[3.0] == pytest.approx(-2.9)
    unknown = "t,id,x,y,vx,vy,heading\n0,q,0,0,1,0,\n1,q,1,0,1,0,\n"
    assert read_csv_tracks(write(tmp_path, "u.csv", unknown)).people(0.5)[0].heading is None


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("", "empty file"),
        ("t,id,x\n0,1,0\n", ":1: header must name"),
        ("t,id,x,y,speed\n", ":1: header must name"),
        ("t,id,x,y\n0,1,0\n", ":2: expected 4 fields"),
        ("t,id,x,y\n0,1,0,0\n1,1,zz,0\n", ":3: x is not a number"),
        ("t,id,x,y,vx\n0,1,0,0,1\n", "both vx and vy"),
        ("t,id,x,y\n0,1,0,0\n0,1,1,0\n", "two samples at t=0"),
    ],
)
def test_csv_errors(tmp_path, text, pattern):
    with pytest.raises(TrajectoryFormatError, match=pattern):
        read_csv_tracks(write(tmp_path, "bad.csv", text))


def test_read_tracks_missing_file_and_directory(tmp_path):
    with pytest.raises(TrajectoryFormatError, match="no such file"):
        read_tracks(tmp_path / "absent.txt")
    with pytest.raises(TrajectoryFormatError, match="not a file"):
        read_tracks(tmp_path)


def test_csv_round_trip(tmp_path):
    tracks = synthesise_crowd(seed=3, count=4, duration=8.0)
    path = tmp_path / "crowd.csv"
    write_csv_tracks(path, tracks, comment="test")
    back = read_tracks(path)
    assert [t.id for t in back.tracks] == [t.id for t in tracks.tracks]
    for a, b in zip(back.tracks, tracks.tracks, strict=True):
        np.testing.assert_allclose(a.position, b.position, atol=1e-4)
        np.testing.assert_allclose(a.velocity, b.velocity, atol=1e-4)


def test_bundled_crowd_is_what_the_generator_makes():
    from importlib import resources

    bundled = read_tracks(Path(str(resources.files("safety_filter.data") / BUNDLED_CROWD)))
    fresh = synthesise_crowd(seed=0)
    assert len(bundled) == len(fresh) >= 10
    for a, b in zip(bundled.tracks, fresh.tracks, strict=True):
        np.testing.assert_allclose(a.position, b.position, atol=1e-3)


def test_shared_dir_points_at_the_shared_data():
    assert shared_pedestrian_dir() == SHARED


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data/pedestrians not present")
@pytest.mark.parametrize("name", ["biwi_hotel.txt", "crowds_zara01.txt", "students003.txt"])
def test_shared_files_read_with_plausible_speeds(name):
    tracks = read_tracks(SHARED / name)
    speeds = np.concatenate([np.hypot(*t.velocity.T) for t in tracks.tracks if len(t.t) > 2])
    assert len(tracks) > 100
    assert 0.3 < float(np.median(speeds)) < 1.6  # README: median walking speed 0.5 to 1.3 m/s
    people = tracks.people(tracks.start + 30.0)
    assert all(math.isfinite(p.position[0]) for p in people)


def test_replay_window_finds_the_busiest_stretch():
    from safety_filter.sim.scenarios import replay_window
    from safety_filter.sim.trajectories import build_tracks

    rows = [(0, t, 0.0, 0.0, 0, 0, math.nan) for t in (0.0, 100.0)]  # one person throughout
    for pid in range(1, 6):  # five more between 40 s and 60 s
        rows += [(pid, t, float(pid), 0.0, 0, 0, math.nan) for t in (40.0, 60.0)]
    start = replay_window(build_tracks(rows), 20.0)
    assert start == 40.0
