"""The replay engine: same planner reproduces the mission, another changes it, truncated logs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.replay.engine import replay
from tests.support.logs import messages

WORLD_TOPICS = [topics.TRUTH, topics.DETECTIONS, topics.TRACKS]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rec") / "random.mcap"
    run_prepared(prepare("sat", "random", 11, {"area_x": "1400"}, {}, 150.0), out)
    return out


def test_closed_loop_with_the_recording_planner_is_bit_for_bit(
    recorded: Path, tmp_path: Path
) -> None:
    out = tmp_path / "closed.mcap"
    result = replay(recorded, "random", out, mode="closed")
    assert messages(out, [*WORLD_TOPICS, topics.PLAN]) == messages(
        recorded, [*WORLD_TOPICS, topics.PLAN]
    )
    with MissionReader(out) as reader:
        assert reader.config.source == "replay-closed"
        assert reader.config.provenance["input_planner"] == "random"
        assert len(reader.config.provenance["input_sha256"]) == 64
    with MissionReader(recorded) as reader:
        assert result.config.seed == reader.config.seed


def test_open_loop_with_the_recording_planner_gives_the_recorded_plans(
    recorded: Path, tmp_path: Path
) -> None:
    out = tmp_path / "open.mcap"
    result = replay(recorded, "random", out, mode="open")
    assert result.diverged_at_s is None
    replayed = [m[2] for m in messages(out, [topics.PLAN])]
    original = [m[2] for m in messages(recorded, [topics.PLAN])]
    assert replayed == original
    assert [m[2] for m in messages(out, [topics.RECORDED_PLAN])] == original
    assert messages(out, [topics.TRACKS]) == messages(recorded, [topics.TRACKS])


@pytest.mark.slow
def test_another_planner_changes_plans_and_score(recorded: Path, tmp_path: Path) -> None:
    closed = tmp_path / "lawn.mcap"
    a = replay(recorded, "lawnmower", closed, mode="closed")
    assert messages(closed, [topics.TRUTH]) == messages(recorded, [topics.TRUTH])
    assert messages(closed, [topics.PLAN]) != messages(recorded, [topics.PLAN])
    open_ = tmp_path / "lawn-open.mcap"
    b = replay(recorded, "lawnmower", open_, mode="open")
    assert b.diverged_at_s == 0.0
    proc = subprocess.run(
        [sys.executable, "-m", "sat_replay", "compare", str(recorded), str(closed), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = json.loads(proc.stdout)["missions"]
    assert [r["planner"].split("@")[0] for r in rows] == ["random", "lawnmower"]
    assert rows[1]["score_H"] == pytest.approx(a.mission.score_h)
    assert rows[0]["score_H"] != rows[1]["score_H"]


def test_truncated_log_replays_to_its_last_complete_message(recorded: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    data = recorded.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    out = tmp_path / "cut-replay.mcap"
    result = replay(cut, "random", out, mode="open")
    assert any("incomplete" in n for n in result.notes)
    with MissionReader(out) as reader:
        assert reader.summary.complete
        end_s = reader.summary.end_s
        assert end_s is not None and 0 < end_s < 150.0


@pytest.mark.slow
def test_replay_cli_json_and_unknown_version(recorded: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.mcap"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sat_replay",
            "replay",
            str(recorded),
            "--planner",
            "loop",
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    summary = json.loads(proc.stdout)
    assert summary["mode"] == "closed" and summary["replans"] >= 1
    assert set(summary) >= {"mode", "replans", "score_H", "diverged_at_s"}
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "sat_replay",
            "replay",
            str(recorded),
            "--planner",
            "loop@0.0.1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "loop@0.0.1" in bad.stderr and "Traceback" not in bad.stderr


def test_a_log_without_ids_replays_with_association(tmp_path: Path) -> None:
    """Unlabelled detections with clutter: the open-loop replay associates the recorded scans
    again and gives the recorded tracks (confirmed and tentative), none skipped."""
    from sat_replay.types import NO_TARGET

    rec = tmp_path / "unlabelled.mcap"
    sets = {"labelled": "false", "clutter_per_scan": "2", "p_detect": "0.8", "area_x": "1000"}
    run_prepared(prepare("sat", "random", 12, sets, {}, 120.0), rec)
    scans = [m[2] for m in messages(rec, [topics.DETECTIONS])]
    assert any(s.detections for s in scans)
    assert all(d.target_id == NO_TARGET for s in scans for d in s.detections)
    out = tmp_path / "open.mcap"
    result = replay(rec, "random", out, mode="open")
    assert result.diverged_at_s is None
    tracks = messages(rec, [topics.TRACKS])
    assert any(m[2].tracks for m in tracks) and any(m[2].tentative for m in tracks)
    assert messages(out, [topics.TRACKS]) == tracks
