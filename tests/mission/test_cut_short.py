"""A stop request ends the mission loop where it is: the log is finished, says it was cut short
and when (event and ``sat_replay.mission_end`` record), is renamed into place, and ``info``
reports it; a run that fails leaves no partial file and an existing log untouched."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from sat_replay import stop
from sat_replay.cli.log_commands import end_text
from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.log.recovery import inspect
from sat_replay.mission.recorder_process import can_fork_recorder
from sat_replay.mission.run import PreparedMission, prepare, run_prepared
from sat_replay.outputs import partial_path
from sat_replay.types import (
    DetectionSet,
    Event,
    MissionEnd,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
    WorldSnapshot,
)

RECORDERS = [
    "inline",
    pytest.param(
        "background",
        marks=pytest.mark.skipif(not can_fork_recorder(), reason="no fork start method here"),
    ),
]


@pytest.fixture(autouse=True)
def no_stop_request() -> Iterator[None]:
    stop.reset()
    yield
    stop.reset()


class StopAt:
    """A sink that requests a stop (as SIGINT would) at the first UAV state at or after
    ``t_s``, or raises there with ``fail``."""

    def __init__(self, t_s: float, fail: bool = False) -> None:
        self.t_s = t_s
        self.fail = fail

    def uav_state(self, state: UavState) -> None:
        if state.t_s >= self.t_s:
            if self.fail:
                raise RuntimeError("a sink failed")
            stop.request(signal.SIGINT)

    def scan(self, scan: DetectionSet) -> None: ...
    def truth(self, truth: TruthSet) -> None: ...
    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None: ...
    def plan(self, plan: Plan) -> None: ...
    def event(self, event: Event) -> None: ...


def _mission(duration_s: float = 200.0) -> PreparedMission:
    return prepare("sat", "random", 1, {}, {}, duration_s)


@pytest.mark.parametrize("recorder", RECORDERS)
def test_a_stopped_mission_says_in_its_log_it_was_cut_short_and_when(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, recorder: str
) -> None:
    monkeypatch.setenv("SAT_REPLAY_RECORDER", recorder)
    out = tmp_path / "cut.mcap"
    result = run_prepared(_mission(), out, extra_sinks=(StopAt(50.0),))
    t_s = result.duration_s
    assert 50.0 <= t_s < 50.2
    assert result.end == MissionEnd(True, t_s, 200.0, "SIGINT")
    assert result.summary()["cut_short"] is True
    assert out.exists() and not partial_path(out).exists()
    with MissionReader(out) as reader:
        assert reader.mission_end == result.end
        assert reader.summary.complete and reader.summary.end_s == pytest.approx(t_s)
        events = [e for _, _, e in reader.messages([topics.EVENTS])]
    assert events[-1].name == "mission_cut_short" and events[-1].t_s == t_s
    assert "stopped by SIGINT" in events[-1].message
    info = inspect(out)
    assert (info.complete, info.status, info.has_summary) == (False, "cut short", True)
    assert (info.cut_short_at_s, info.planned_duration_s, info.cut_reason) == (t_s, 200.0, "SIGINT")
    assert (
        end_text(info)
        == f"[bold red]cut short at {round(t_s, 1):g} s of 200 s[/] (stopped by SIGINT)"
    )


@pytest.mark.parametrize("recorder", RECORDERS)
def test_a_mission_that_runs_its_course_reads_complete(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, recorder: str
) -> None:
    monkeypatch.setenv("SAT_REPLAY_RECORDER", recorder)
    out = tmp_path / "whole.mcap"
    result = run_prepared(_mission(60.0), out)
    assert result.end == MissionEnd(False, pytest.approx(60.0), 60.0, "")  # type: ignore[arg-type]
    with MissionReader(out) as reader:
        assert reader.mission_end == result.end
    info = inspect(out)
    assert info.complete and info.status == "complete" and info.cut_short_at_s is None
    assert end_text(info) == "complete"


class StopWhilePlanning:
    """A planner that gets a stop request in the middle of its second plan."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.replan_period_s = inner.replan_period_s
        self.replan_on = getattr(inner, "replan_on", frozenset())
        self.calls = 0

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        self.calls += 1
        if self.calls == 2:
            stop.request(signal.SIGTERM)
        return self.inner.plan(snapshot)


def test_the_plan_being_made_at_a_stop_is_the_fallback_and_says_so(tmp_path: Path) -> None:
    mission = _mission()
    planner = StopWhilePlanning(mission.planner)
    result = run_prepared(replace(mission, planner=planner), tmp_path / "m.mcap")
    last = result.plans[-1]
    assert len(result.plans) == 2 and last.stats.status == "fallback"
    assert last.stats.message == "previous plan kept: stopped by SIGTERM while planning"
    assert last.uavs == result.plans[0].uavs
    assert result.end is not None and result.end.cut_short and result.end.reason == "SIGTERM"


@pytest.mark.parametrize("recorder", RECORDERS)
def test_a_failed_run_leaves_no_partial_and_an_existing_log_untouched(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, recorder: str
) -> None:
    monkeypatch.setenv("SAT_REPLAY_RECORDER", recorder)
    out = tmp_path / "kept.mcap"
    out.write_bytes(b"the previous log")
    with pytest.raises(RuntimeError, match="a sink failed"):
        run_prepared(_mission(), out, extra_sinks=(StopAt(30.0, fail=True),))
    assert out.read_bytes() == b"the previous log"
    assert not partial_path(out).exists()
