"""``safety-filter zones``: the table, the JSON and the exit codes."""

from __future__ import annotations

import json

import pytest

from safety_filter.cli import main


def test_zones_json_at_rest(capsys):
    assert main(["zones", "--json"]) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["d_safety"] == pytest.approx(0.45)
    assert body["boundaries"] == pytest.approx([0.45, 0.728, 1.178, 1.906, 3.084], abs=5e-4)
    names = [zone["zone"] for zone in body["zones"]]
    assert names == [
        "safety",
        "physical_interaction",
        "near_social",
        "middle_social",
        "distant_social",
        "public",
    ]
    assert body["zones"][-1]["to_m"] is None
    assert body["zones"][1]["from_m"] == pytest.approx(0.45)


def test_zones_with_speed_and_robot_size(capsys):
    # 0.5 m/s closing, Scout Mini 0.2 m: 0.5 * 1.15 + 0.45 + 0.2 = 1.225 m.
    assert main(["zones", "--v-rel", "0.5", "--robot-size", "0.2", "--json"]) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["d_safety"] == pytest.approx(1.225)
    assert body["boundaries"][1] == pytest.approx(1.225 * 1.6180339887)


def test_zones_table(capsys):
    assert main(["zones", "--v-rel", "1.0"]) == 0
    out = capsys.readouterr().out
    assert "safety distance 1.600 m" in out
    assert "public" in out and "inf" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["zones", "--v-rel", "nan"],
        ["zones", "--robot-size", "-0.1"],
        ["zones", "--f-v", "2"],
    ],
)
def test_bad_values_exit_2_with_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("safety-filter zones: error:") and "\n" not in err
