"""The recorder on the second core writes the same file as the in-process sink, reports a
failed write as LogWriteError, and finishes the log when the simulation is killed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from sat_replay.errors import SatReplayError
from sat_replay.log.errors import LogWriteError
from sat_replay.log.fix import GeoFix
from sat_replay.log.reader import MissionReader
from sat_replay.log.recovery import inspect
from sat_replay.mission.recorder_process import (
    PARENT_LOST,
    BackgroundMcapSink,
    can_fork_recorder,
    open_recorder,
)
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.outputs import partial_path
from sat_replay.types import MavlinkRaw, NvpSet, Plan, TrackSet, UavState

pytestmark = pytest.mark.skipif(not can_fork_recorder(), reason="no fork start method here")


def _without_wall_times(obj: object) -> object:
    """Plans carry the planner's wall time, which differs between any two runs."""
    if isinstance(obj, Plan):
        return replace(obj, stats=replace(obj.stats, wall_s=0.0))
    return obj


@pytest.mark.parametrize(
    ("scenario", "planner", "duration_s", "grids"),
    [("ny-alesund", "visitation", 150.0, False), ("sat", "lawnmower", 120.0, True)],
)
def test_background_and_inline_recorders_write_the_same_log(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    scenario: str,
    planner: str,
    duration_s: float,
    grids: bool,
) -> None:
    logs = {}
    for mode in ("inline", "background"):
        monkeypatch.setenv("SAT_REPLAY_RECORDER", mode)
        out = tmp_path / f"{mode}.mcap"
        run_prepared(prepare(scenario, planner, 3, {}, {}, duration_s), out)
        with MissionReader(out) as reader:
            logs[mode] = [
                (topic, t_s, _without_wall_times(obj))
                for topic, t_s, obj in reader.messages(include_views=True)
            ]
            logs[mode + " topics"] = reader.summary.topics
    assert len(logs["inline"]) > 2000
    assert ("/estimate/grid" in logs["inline topics"]) == grids
    assert logs["background"] == logs["inline"]
    assert logs["background topics"] == logs["inline topics"]


def test_a_failed_write_in_the_child_is_raised_in_the_parent(tmp_path: Path) -> None:
    config = prepare("sat", "random", 1, {}, {}, 10.0).config
    path = tmp_path / "bad.mcap"
    sink = BackgroundMcapSink(path, config)
    sink.uav_state(UavState(0, 0.5, 1.0, 2.0, 0.0, 25.0, 0.0))
    sink.uav_state(UavState(0, float("nan"), 1.0, 2.0, 0.0, 25.0, 0.0))
    with pytest.raises(LogWriteError, match="t_s must be finite") as info:
        sink.close()
    assert isinstance(info.value, SatReplayError) and str(path) in str(info.value)
    with MissionReader(path) as reader:  # what was written before the error is kept
        assert reader.summary.complete
        assert reader.summary.topics.get("/uav/0/state") == 1


def test_after_an_error_raised_mid_mission_close_still_finishes_the_log(tmp_path: Path) -> None:
    config = prepare("sat", "random", 1, {}, {}, 10.0).config
    path = tmp_path / "bad.mcap"
    sink = BackgroundMcapSink(path, config)
    sink.uav_state(UavState(0, 0.5, 1.0, 2.0, 0.0, 25.0, 0.0))
    sink.uav_state(UavState(0, -1.0, 1.0, 2.0, 0.0, 25.0, 0.0))
    deadline = time.monotonic() + 30
    with pytest.raises(LogWriteError, match="t_s must be finite and >= 0"):
        k = 0
        while time.monotonic() < deadline:  # batches go out every 10 estimates
            k += 1
            sink.estimates(TrackSet(float(k)), None, NvpSet(float(k)))
            time.sleep(0.001)
    sink.close()  # returns (the error was raised already) once the log is finished
    with MissionReader(path) as reader:
        assert reader.summary.complete
        assert reader.summary.topics.get("/uav/0/state") == 1


def kill_mid_mission(
    path: Path, planner: str, duration_s: float, at_s: float, group: bool = False
) -> None:
    """Fly a background-recorded mission to ``path`` in a child Python process, SIGKILL it
    (``group``: its whole process group) once it reaches ``at_s``, and wait until the
    orphaned recorder has published the log."""
    script = (
        "import sys\n"
        "from pathlib import Path\n"
        "from sat_replay.mission.run import prepare, run_prepared\n"
        "def progress(t):\n"
        f"    if t >= {at_s!r}:\n"
        "        print('running', flush=True)\n"
        "        sys.stdin.read()  # wait to be killed\n"
        f"run_prepared(prepare('sat', {planner!r}, 1, {{}}, {{}}, {duration_s!r}),"
        f" Path({str(path)!r}), progress)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        env={**os.environ, "SAT_REPLAY_RECORDER": "background"},
        start_new_session=group,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == b"running"
        if group:
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        proc.kill()
    deadline = time.monotonic() + 30
    while not path.exists():  # the orphaned child publishes the log once it sees the pipe end
        assert time.monotonic() < deadline, "the recorder child did not finish the log"
        time.sleep(0.05)


def test_a_killed_simulation_leaves_a_finished_log(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    kill_mid_mission(path, "lawnmower", 1800.0, 300.0)
    with MissionReader(path) as reader:
        assert reader.summary.complete
        end_s = reader.summary.end_s
    # Sent every 10 s of mission: at most the last 10 s are lost.
    assert end_s is not None and 289.0 <= end_s <= 301.0


def test_a_recorder_whose_mission_process_died_ends_the_log_as_cut_short(tmp_path: Path) -> None:
    """SIGKILL to the whole process group: the recorder, in a session of its own, is spared; it
    writes the end record itself where the records it received stop, and publishes the log."""
    out = tmp_path / "orphan.mcap"
    kill_mid_mission(out, "random", 600.0, 150.0, group=True)
    info = inspect(out)
    assert not partial_path(out).exists()
    assert info.has_summary and not info.complete and info.cut_reason == PARENT_LOST
    assert info.cut_short_at_s is not None and 140.0 <= info.cut_short_at_s <= 150.0
    assert info.planned_duration_s == 600.0


def test_geo_fixes_and_raw_packets_cross_to_the_child_unchanged(tmp_path: Path) -> None:
    """A live link's records: the autopilot's own fixes (no fix derived from the states) and
    raw packets, bytes that could be anything, written as they are."""
    config = prepare("sat", "random", 1, {}, {}, 10.0).config
    records = []
    for k in range(50):
        t_s = 0.1 * k
        records.append(UavState(1, t_s, 1.0 * k, 2.0, 0.5, 22.0, 0.01))
        records.append(GeoFix(1, t_s, 78.9 + 1e-6 * k, 11.9, 50.0, 1.0, 3.0, -4.0))
        records.append(MavlinkRaw(t_s, 1, 1, 33, bytes(range(k)) + b"\x80\x04cos\nsystem\n"))
    records.append(MavlinkRaw(5.0, 0, 0, 0, b"\xfe\xff garbage", bad=True))
    logs = {}
    for background in (False, True):
        path = tmp_path / f"{background}.mcap"
        sink = open_recorder(path, config, background=background, write_fix=False)
        assert isinstance(sink, BackgroundMcapSink) == background
        for obj in records:
            if isinstance(obj, UavState):
                sink.uav_state(obj)
            elif isinstance(obj, GeoFix):
                sink.geo_fix(obj)
            else:
                sink.mavlink_raw(obj)
        sink.close()
        with MissionReader(path) as reader:
            logs[background] = list(reader.messages(["/uav/1/state", "/uav/1/fix", "/mavlink/raw"]))
    assert logs[True] == logs[False]
    assert [obj for _, _, obj in logs[True]] == records
