"""The ``sat_replay.mission_end`` record and how ``info`` judges a log's end: cut short (with
when and why) or complete, also for a log whose recorder was killed before it could say."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sat_replay.cli.app import main
from sat_replay.log.mission_end import (
    MISSION_END_NAME,
    mission_end_from_metadata,
    mission_end_to_metadata,
)
from sat_replay.log.reader import MissionReader
from sat_replay.log.recovery import ENDS_EARLY, NO_SUMMARY, inspect, recover
from sat_replay.log.writer import MissionWriter
from sat_replay.types import MissionEnd
from tests.support.fuzz import fuzz_settings
from tests.support.synthetic_mission import SMALL, SyntheticMission, write_mission

CUT_439 = SyntheticMission(duration_s=439.0)
"""The messages of a mission flown to 439 s, written under a configuration of 600 s."""


def _write(path: Path, end: MissionEnd | None, finish: bool = True) -> Path:
    writer = MissionWriter(path, CUT_439.config(duration_s=600.0))
    writer.write_all(CUT_439.objects())
    if end is not None:
        writer.write_mission_end(end)
    if finish:
        writer.close()
    else:
        writer.abandon()  # as a recorder killed outright leaves it: no summary
    return path


def _info_line(path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main(["info", str(path)])
    assert exit_info.value.code == 0
    return capsys.readouterr().out.splitlines()[0]


@pytest.mark.parametrize(
    "end",
    [
        MissionEnd(True, 439.0, 600.0, "SIGINT"),
        MissionEnd(False, 600.0, 600.0, ""),
        MissionEnd(True, 0.0, float("inf"), "the mission process ended without closing the log"),
    ],
)
def test_the_end_record_round_trips(end: MissionEnd) -> None:
    values = mission_end_to_metadata(end)
    assert all(isinstance(v, str) for v in values.values())
    assert mission_end_from_metadata(values) == end


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("cut_short", "yes", "cut_short must be true or false"),
        ("t_s", "nan", "t_s must be a time >= 0"),
        ("t_s", "inf", "t_s must be a time >= 0"),
        ("t_s", "-1", "t_s must be a time >= 0"),
        ("duration_s", "ten", "duration_s is not a number"),
        ("reason", "x\n" * 5, "reason is not a short line"),
        ("reason", "x" * 201, "reason is not a short line"),
    ],
)
def test_a_malformed_end_record_names_its_field(key: str, value: str, fragment: str) -> None:
    values = mission_end_to_metadata(MissionEnd(True, 439.0, 600.0, "SIGINT"))
    values[key] = value
    with pytest.raises(ValueError, match=fragment):
        mission_end_from_metadata(values)
    del values[key]
    with pytest.raises(ValueError, match=f"lacks {key}"):
        mission_end_from_metadata(values)


def test_info_shows_cut_short_at_439_s_of_600_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path / "cut.mcap", MissionEnd(True, 439.0, 600.0, "SIGINT"))
    line = _info_line(path, capsys)
    assert line.endswith(": cut short at 439 s of 600 s (stopped by SIGINT)")
    with pytest.raises(SystemExit):
        main(["info", str(path), "--json"])
    info = json.loads(capsys.readouterr().out)
    assert info["complete"] is False and info["status"] == "cut short"
    assert (info["cut_short_at_s"], info["planned_duration_s"]) == (439.0, 600.0)
    assert (info["cut_reason"], info["has_summary"]) == ("SIGINT", True)


def test_a_600_s_mission_killed_at_439_s_does_not_read_complete(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """SIGKILL of every process: no summary, no end record; the chunk in progress is lost."""
    path = _write(tmp_path / "killed.mcap", None, finish=False)
    info = inspect(path)
    assert not info.complete and not info.has_summary and info.cut_reason == NO_SUMMARY
    assert info.cut_short_at_s == info.end_s and 428.0 < info.cut_short_at_s < 439.0  # type: ignore[operator]
    line = _info_line(path, capsys)
    assert f"incomplete: cut short at {round(info.end_s, 1):g} s of 600 s" in line  # type: ignore[arg-type]


def test_a_log_with_a_summary_ending_before_its_duration_reads_cut_short(tmp_path: Path) -> None:
    """No end record (a recovered recording, another tool's log): the last message time
    against the planned duration decides."""
    recovered = tmp_path / "recovered.mcap"
    recover(_write(tmp_path / "killed.mcap", None, finish=False), recovered)
    for path in (_write(tmp_path / "closed.mcap", None), recovered):
        info = inspect(path)
        assert info.has_summary and not info.complete and info.cut_reason == ENDS_EARLY
        assert info.cut_short_at_s == info.end_s and info.end_s < 439.0  # type: ignore[operator]


def test_recover_keeps_the_end_record(tmp_path: Path) -> None:
    killed = _write(tmp_path / "k.mcap", MissionEnd(True, 439.0, 600.0, "SIGTERM"), finish=False)
    recover(killed, tmp_path / "r.mcap")
    info = inspect(tmp_path / "r.mcap")
    assert (info.complete, info.cut_short_at_s, info.cut_reason) == (False, 439.0, "SIGTERM")


def test_a_log_reaching_its_duration_without_an_end_record_reads_complete(tmp_path: Path) -> None:
    write_mission(tmp_path / "small.mcap", SMALL)  # last message one step before 20 s
    info = inspect(tmp_path / "small.mcap")
    assert info.complete and info.cut_short_at_s is None and info.cut_reason == ""


@pytest.mark.parametrize("path", sorted(Path("logs").glob("*.mcap")), ids=lambda p: p.name)
def test_the_shipped_logs_read_complete(path: Path) -> None:
    assert inspect(path).complete


def test_a_malformed_end_record_is_reported_and_the_duration_decides(tmp_path: Path) -> None:
    path = tmp_path / "bad-end.mcap"
    writer = MissionWriter(path, CUT_439.config(duration_s=600.0))
    writer.write_all(CUT_439.objects())
    values = mission_end_to_metadata(MissionEnd(False, 600.0, 600.0, ""))
    values["t_s"] = "nan"
    writer._file.add_metadata(MISSION_END_NAME, values)  # no recorder of ours writes this
    writer.close()
    with MissionReader(path) as reader:
        assert reader.mission_end is None
        assert any("t_s must be a time >= 0" in p for p in reader.summary.problems)
    info = inspect(path)
    assert not info.complete and info.cut_reason == ENDS_EARLY


_TEXT = st.text(max_size=40) | st.sampled_from(
    ["true", "false", "nan", "inf", "-inf", "1e308", "1e400", "-0.0", "439.0", "1_0", " 5 "]
)


@pytest.mark.fuzz
@fuzz_settings(200)
@given(st.dictionaries(st.sampled_from(["cut_short", "t_s", "duration_s", "reason", "x"]), _TEXT))
def test_any_end_record_reads_or_is_refused_with_a_value_error(values: dict[str, str]) -> None:
    """Hostile record values (a log may come from anywhere): a MissionEnd with finite, non
    negative times, or ValueError; never another exception."""
    try:
        end = mission_end_from_metadata(values)
    except ValueError:
        return
    assert math.isfinite(end.t_s) and end.t_s >= 0 and end.duration_s >= 0
    assert mission_end_from_metadata(mission_end_to_metadata(end)) == end
