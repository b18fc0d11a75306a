"""A log recorded with ``sat`` 1.0.0 replays with ``sat@1``: the same plans (paths, orders and
stage nodes), though ``sat`` now names version 2."""

from __future__ import annotations

from pathlib import Path

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.planning.registry import get
from sat_replay.replay.engine import replay

# limits no replan reaches, so the recorded plans do not depend on the machine's load
EXACT = {"time_budget_s": "120", "pctsp_time_s": "60", "ocp_time_s": "60", "search_horizon_s": "60"}


def _plans(path: Path) -> list:
    with MissionReader(path) as reader:
        return [m for _, _, m in reader.messages([topics.PLAN])]


def test_a_sat_1_log_replays_with_sat_at_1(tmp_path: Path) -> None:
    recorded = tmp_path / "sat1.mcap"
    mission = prepare("sat", "sat@1", 7, {"area_x": "1000"}, EXACT, 50.0)
    run_prepared(mission, recorded)
    with MissionReader(recorded) as reader:
        assert (reader.config.planner, reader.config.planner_version) == ("sat", "1.0.0")
    assert get("sat")[0].version != "1.0.0"
    out = tmp_path / "again.mcap"
    result = replay(recorded, "sat@1", out, mode="open", planner_params=EXACT)
    assert result.config.planner_version == "1.0.0"
    before, after = _plans(recorded), _plans(out)
    assert len(before) == len(after) >= 2
    for a, b in zip(before, after, strict=True):
        assert a.uavs == b.uavs
        assert [(s.name, s.nodes, s.path) for s in a.stages] == [
            (s.name, s.nodes, s.path) for s in b.stages
        ]
