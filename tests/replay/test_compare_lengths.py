"""``compare`` warns on stderr, one line per log, when the logs it compares cover missions of
unequal length (one cut short, or planned shorter): their metrics are over different spans."""

from __future__ import annotations

from pathlib import Path

import pytest

from sat_replay import stop
from sat_replay.cli.app import main
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.replay.compare import length_warnings
from tests.mission.test_cut_short import StopAt


def _fly(path: Path, duration_s: float, stop_at_s: float | None = None) -> Path:
    sinks = (StopAt(stop_at_s),) if stop_at_s is not None else ()
    try:
        run_prepared(prepare("sat", "random", 1, {}, {}, duration_s), path, extra_sinks=sinks)
    finally:
        stop.reset()
    return path


def test_compare_warns_once_per_shorter_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    whole = _fly(tmp_path / "whole.mcap", 60.0)
    again = _fly(tmp_path / "again.mcap", 60.0)
    cut = _fly(tmp_path / "cut.mcap", 60.0, stop_at_s=25.0)
    short = _fly(tmp_path / "short.mcap", 40.0)
    with pytest.raises(SystemExit) as exit_info:
        main(["compare", str(whole), str(cut), str(again), str(short), "--json"])
    assert exit_info.value.code == 0
    warnings = capsys.readouterr().err.strip().splitlines()
    assert len(warnings) == 2
    assert warnings[0].startswith("sat-replay: warning: cut.mcap covers 25 s of mission, cut")
    assert "cut short (SIGINT)" in warnings[0] and "the longest log 60 s" in warnings[0]
    assert warnings[1].startswith("sat-replay: warning: short.mcap covers 40 s of mission, the")


def test_logs_of_equal_length_compare_without_a_warning(tmp_path: Path) -> None:
    assert length_warnings([_fly(tmp_path / "a.mcap", 30.0), _fly(tmp_path / "b.mcap", 30.0)]) == []
