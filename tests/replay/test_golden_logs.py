"""Golden logs: the sample missions in logs/ replay to what they recorded.

Open-loop with the planner that recorded them (same name, same version, same inputs) gives the
recorded plans exactly (wall times aside); closed-loop gives the same truth, detections and H.
If a planner's behaviour changes on purpose, bump its version and regenerate the logs with
``tools/make_sample_logs.py``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.planning.registry import get
from sat_replay.replay.engine import replay
from tests.support.logs import messages
from tests.support.paths import LOGS

GOLDEN = sorted(LOGS.glob("golden-*.mcap"))


@pytest.mark.parametrize("log", GOLDEN, ids=[p.stem for p in GOLDEN])
def test_open_loop_replay_reproduces_the_recorded_plans(log: Path, tmp_path: Path) -> None:
    with MissionReader(log) as reader:
        planner, version = reader.config.planner, reader.config.planner_version
    if get(planner)[0].version != version:
        pytest.fail(f"{log.name} was recorded with {planner}@{version}: regenerate it")
    out = tmp_path / log.name
    result = replay(log, f"{planner}@{version}", out, mode="open")
    assert result.diverged_at_s is None
    assert messages(out, [topics.PLAN]) == messages(log, [topics.PLAN])


@pytest.mark.parametrize("log", GOLDEN, ids=[p.stem for p in GOLDEN])
def test_closed_loop_replay_reproduces_the_world_and_score(log: Path, tmp_path: Path) -> None:
    with MissionReader(log) as reader:
        planner = reader.config.planner
    out = tmp_path / log.name
    replay(log, planner, out, mode="closed")
    world = [topics.TRUTH, topics.DETECTIONS, topics.TRACKS, topics.PLAN]
    assert messages(out, world) == messages(log, world)


def test_there_are_golden_logs() -> None:
    assert len(GOLDEN) >= 2
