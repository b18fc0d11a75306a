"""Every reader accepts what ``recover`` writes: the reader, ``info``, ``doctor``, ``view``,
``compare``, the mcap library, open-loop ``replay``; also a recovered log whose first chunk was
lost (its configuration is outside chunks and survives; its first UAV states do not)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sat_replay.log import MissionReader, doctor, inspect, recover, topics
from sat_replay.replay.compare import compare_missions
from sat_replay.replay.engine import replay
from sat_replay.views.recording import write_recording
from tests.support import log_mutations as lm
from tests.support.fuzz import run_cli
from tests.support.paths import LOGS

GOLDEN = LOGS / "golden-sat-random.mcap"


@pytest.fixture(scope="module")
def recovered(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The golden log's first 30 s recovered ("cut"), and the same with its first chunk
    damaged ("headless": it starts at 10 s)."""
    root = tmp_path_factory.mktemp("recovered")
    golden = lm.intact_log(GOLDEN)
    cut = len(golden.data) // 6
    (start, end), _ = golden.chunks[0]
    headless = lm.flip_bit(golden, (start + end) // 2, 1).data[:cut]
    out = {}
    for name, data in (("cut", golden.data[:cut]), ("headless", headless)):
        (root / f"{name}.in.mcap").write_bytes(data)
        recover(root / f"{name}.in.mcap", root / f"{name}.mcap")
        out[name] = root / f"{name}.mcap"
    with MissionReader(out["headless"]) as reader:
        assert reader.summary.start_s == pytest.approx(10.0)
    return out


@pytest.mark.parametrize("name", ["cut", "headless"])
def test_every_reader_accepts_what_recover_writes(
    recovered: dict[str, Path], tmp_path: Path, name: str
) -> None:
    log = recovered[name]
    with MissionReader(log) as reader:
        count = sum(1 for _ in reader.messages(include_views=True))
        assert reader.summary.complete and count == reader.summary.messages
    assert len(lm.library_messages(log)) == count
    assert doctor(log).healthy and inspect(log).healthy  # cut short: the recording was
    result = write_recording([log], tmp_path / "view.rrd")
    assert result.missions[0].uav_states[0] > 0
    (row,) = compare_missions([log]).to_dicts()
    assert row["log"] == log.name


def test_open_loop_replay_of_a_log_that_lost_its_start_runs(
    recovered: dict[str, Path], tmp_path: Path
) -> None:
    """It once crashed (``uav_positions_m must have shape (k, 2), got (0,)``), leaving a
    6-message log that doctor called healthy. The UAV now flies from its start in the world
    until its first recorded state (sat_replay/replay/log_source.py)."""
    out = tmp_path / "replayed.mcap"
    argv = ["replay", str(recovered["headless"]), "--planner", "random", "--mode", "open"]
    assert run_cli([*argv, "--out", str(out)]).code == 0
    assert doctor(out).healthy
    with MissionReader(out) as reader:
        first = next(obj for topic, _, obj in reader.messages([topics.uav_state_topic(0)]))
        assert first.t_s == 0.0 and reader.summary.end_s == pytest.approx(30.0, abs=10.0)


def test_open_loop_replay_of_a_recovered_log_runs(
    recovered: dict[str, Path], tmp_path: Path
) -> None:
    result = replay(recovered["cut"], "random", tmp_path / "replayed.mcap", mode="open")
    assert result.config.duration_s == pytest.approx(30.0, abs=10.0)
    assert doctor(tmp_path / "replayed.mcap").healthy
