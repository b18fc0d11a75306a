"""``compare`` reads back from a log the figures ``simulate`` printed for it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader


def cli(*args: str) -> Any:
    command = [sys.executable, "-m", "sat_replay", *args, "--json"]
    return json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)


def test_simulate_and_compare_report_the_same_planner_times(tmp_path: Path) -> None:
    log = tmp_path / "m.mcap"
    simulated = cli(
        "simulate", "sat", "--planner", "random", "--duration", "60", "--seed", "1",
        "--set", "area_x=1200", "--out", str(log),
    )  # fmt: skip
    (compared,) = cli("compare", str(log))["missions"]
    with MissionReader(log) as reader:
        walls = sorted(plan.stats.wall_s for _, _, plan in reader.messages([topics.PLAN]))
    # an even count of distinct times, so that a nearest-rank median (the lower middle one)
    # would differ from the interpolated one
    assert len(walls) % 2 == 0 and len(set(walls)) == len(walls) >= 2
    for key in ("replans", "planner_wall_s_median", "planner_wall_s_p95"):
        assert simulated[key] == compared[key], key
    middle = len(walls) // 2
    assert simulated["planner_wall_s_median"] == (walls[middle - 1] + walls[middle]) / 2
