"""Every reader accepts what ``recover`` writes: the reader, ``info``, ``doctor``, ``view``,
``compare``, the mcap library, open-loop ``replay``; also a recovered log whose first chunk was
lost (its configuration is outside chunks and survives; its first UAV states do not), which
open-loop replay refuses in one line, writing nothing: it feeds the recorded flight from 0 s,
and plans made from a later start could not be compared with the recorded ones."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sat_replay.cli.app import main
from sat_replay.log import MissionReader, doctor, inspect, recover
from sat_replay.replay.compare import compare_missions
from sat_replay.replay.engine import replay
from sat_replay.views.recording import write_recording
from tests.log.test_fuzz_logs import library_messages
from tests.support import log_mutations as lm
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
    assert len(library_messages(log)) == count
    assert doctor(log).healthy and inspect(log).complete
    result = write_recording([log], tmp_path / "view.rrd")
    assert result.missions[0].uav_states[0] > 0
    (row,) = compare_missions([log]).to_dicts()
    assert row["log"] == log.name


def test_open_loop_replay_refuses_a_log_that_lost_its_start(
    recovered: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It once crashed (``uav_positions_m must have shape (k, 2), got (0,)``), leaving a
    6-message log that doctor called healthy."""
    out = tmp_path / "replayed.mcap"
    argv = ["replay", str(recovered["headless"]), "--planner", "random", "--mode", "open"]
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--out", str(out)])
    _, err = capsys.readouterr()
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert "UAV 0 has no state before 10.000 s (the log lost its start)" in err
    assert not out.exists() and os.listdir(tmp_path) == []


def test_open_loop_replay_of_a_recovered_log_runs(
    recovered: dict[str, Path], tmp_path: Path
) -> None:
    result = replay(recovered["cut"], "random", tmp_path / "replayed.mcap", mode="open")
    assert result.config.duration_s == pytest.approx(30.0, abs=10.0)
    assert doctor(tmp_path / "replayed.mcap").healthy
