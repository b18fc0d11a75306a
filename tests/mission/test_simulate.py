"""End-to-end simulation: same seed, same log; different seeds, different worlds; the summary."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sat_replay.log import topics
from sat_replay.mission.run import prepare, run_prepared
from tests.support.logs import messages


def simulate(
    tmp_path: Path, name: str, seed: int, planner: str = "random", **overrides: str
) -> Path:
    out = tmp_path / name
    mission = prepare("sat", planner, seed, overrides, {}, 120.0)
    run_prepared(mission, out)
    return out


def test_same_seed_same_messages(tmp_path: Path) -> None:
    a = messages(simulate(tmp_path, "a.mcap", 7))
    b = messages(simulate(tmp_path, "b.mcap", 7))
    assert len(a) > 1000
    assert a == b


def test_different_seeds_different_worlds(tmp_path: Path) -> None:
    a = messages(simulate(tmp_path, "a.mcap", 1), [topics.TRUTH])
    b = messages(simulate(tmp_path, "b.mcap", 2), [topics.TRUTH])
    assert a[0][2] != b[0][2]


def test_the_world_does_not_depend_on_the_planner(tmp_path: Path) -> None:
    a = messages(simulate(tmp_path, "a.mcap", 4, "random"), [topics.TRUTH])
    b = messages(simulate(tmp_path, "b.mcap", 4, "lawnmower"), [topics.TRUTH])
    assert a == b


def test_simulate_cli_json_summary(tmp_path: Path) -> None:
    out = tmp_path / "m.mcap"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sat_replay",
            "simulate",
            "sat",
            "--planner",
            "lawnmower",
            "--duration",
            "60",
            "--seed",
            "1",
            "--set",
            "area_x=1200",
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    summary = json.loads(proc.stdout)
    for key in ("score_H", "mean_position_uncertainty_m2", "duration_s", "replans"):
        assert key in summary
    assert summary["duration_s"] == pytest.approx(60.0)
    assert 0.0 <= summary["score_H"] <= 1.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "mars", "--out", "x.mcap"], "unknown scenario 'mars'"),
        (
            ["simulate", "sat", "--planner", "nope", "--out", "x.mcap"],
            "planner 'nope' is not installed",
        ),
        (
            ["simulate", "sat", "--set", "objects=many", "--out", "x.mcap"],
            "'objects' must be an integer",
        ),
        (
            ["simulate", "sat", "--set", "area_x=99999", "--out", "x.mcap"],
            "scenario 'sat': parameter 'area_x' must be in [1000, 2200] m, got '99999'",
        ),
        (
            ["simulate", "sat", "--set", "duration_s=-1", "--out", "x.mcap"],
            "scenario 'sat': parameter 'duration_s' must be in (0, 86400] s, got '-1'",
        ),
        (
            ["simulate", "sat", "--duration", "-5", "--out", "x.mcap"],
            "--duration: must be in (0, 86400] s, got -5.0",
        ),
        (
            ["simulate", "boat", "--set", "uavs=2", "--out", "x.mcap"],
            "scenario 'boat': parameter 'uavs' must be one of 1, 3, got '2'",
        ),
        (
            [
                "simulate",
                "sat",
                "--planner",
                "sat",
                "--planner-param",
                "time_budget_s=-1",
                "--out",
                "x.mcap",
            ],
            "planner 'sat': parameter 'time_budget_s' must be in (0, 600] s, got '-1'",
        ),
        (
            [
                "simulate",
                "sat",
                "--planner",
                "random",
                "--planner-param",
                "renew_s=30",
                "--out",
                "x.mcap",
            ],
            "planner 'random' has no parameter 'renew_s' (known: give_up_s)",
        ),
        (["simulate", "sat", "--planner", "lawnmower@9.9", "--out", "x.mcap"], "lawnmower@9.9"),
        (
            ["simulate", "sat", "--set", "p_detect=0", "--out", "x.mcap"],
            "scenario 'sat': parameter 'p_detect' must be in (0, 1], got '0'",
        ),
        (
            ["simulate", "boat", "--set", "p_detect=1.5", "--out", "x.mcap"],
            "scenario 'boat': parameter 'p_detect' must be in (0, 1], got '1.5'",
        ),
        (
            ["simulate", "sat", "--set", "clutter_per_scan=-1", "--out", "x.mcap"],
            "scenario 'sat': parameter 'clutter_per_scan' must be in [0, 1000] 1/scan, got '-1'",
        ),
        (
            [
                "simulate",
                "sat",
                "--set",
                "confirm_hits=5",
                "--set",
                "confirm_window=3",
                "--out",
                "x.mcap",
            ],
            "parameter 'confirm_hits' must be at most confirm_window (3), got 5",
        ),
        (
            [
                "simulate",
                "sat",
                "--set",
                "q_source=params",
                "--set",
                "q_xx=1",
                "--set",
                "q_xy=5",
                "--set",
                "q_yy=1",
                "--out",
                "x.mcap",
            ],
            "parameter 'q_xx' and the other q_* must make a positive semi-definite Q",
        ),
    ],
)
def test_simulate_cli_errors_are_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
