"""A real flight's MAVLink bytes, streamed over loopback UDP at 20x by pymavlink, recorded by
``sat-replay record`` and compared with ``sat-replay import`` of the same tlog.

Time bases differ by design: ``record`` times a fix when it arrives, ``import`` by the
autopilot's boot clock. So the recorded fixes are matched to the imported ones by the boot time
their raw packets carry, and must agree exactly (the same integers of 1e-7 degree and mm); the
recorded times must agree with the tlog's own receive times (what the link delivered) to within
0.5 s of mission time in the median and 2.5 s at the 95th percentile (25 and 125 ms of wall
time at 20x: the test shares a loaded machine; the recorder takes UDP arrival times from the
kernel); and recorded time minus imported time is the
tlog's own receive-minus-boot lag (it spans -1.0 to +3.8 s in this QuadPlane log: its link
delivered some fixes late), to 0.5 s.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from sat_replay.importers import read_flight, write_mission
from sat_replay.log.reader import MissionReader
from sat_replay.replay.engine import replay
from sat_replay.views.recording import write_recording
from tests.support.live import (
    LOOPBACK,
    events,
    free_udp_port,
    json_report,
    parse_packets,
    raw_packets,
    record,
    started,
    wait_until_bound,
)

SPEEDUP = 20.0
TLOG = "flights/uavlogviewer_vtol.tlog"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    from tests.support.paths import SHARED_DATA

    tlog = SHARED_DATA / TLOG
    if not tlog.is_file():
        pytest.skip(f"shared flight log not found at {tlog}")
    tmp = tmp_path_factory.mktemp("tlog")
    port = free_udp_port()
    live, imported = tmp / "live.mcap", tmp / "imported.mcap"
    with started(
        record(port, live, "--time-scale", str(SPEEDUP), "--heartbeat-timeout", "30"), "record"
    ) as recorder:
        wait_until_bound(port)
        with started(
            [
                sys.executable,
                "-m",
                "tests.support.tlog_stream",
                str(tlog),
                f"udpout:{LOOPBACK}:{port}",
                "--speedup",
                str(SPEEDUP),
            ],
            "tlog stream",
        ) as stream:
            code, out, err = stream.finish(timeout_s=60)
            assert code == 0, err
        recorder.signal(signal.SIGINT)  # Ctrl-C: the log is finished cleanly
        code, out, err = recorder.finish(timeout_s=60)
        assert code == 0, err
        assert json_report(out)["stopped_by"] == "stop"
    write_mission(read_flight("ardupilot", tlog, position_source="nav"), imported)
    return {"live": live, "imported": imported, "tlog": tlog, "fixes": _recorded_fixes(live)}


def _recorded_fixes(path: Path) -> np.ndarray:
    """(t_s, boot_s, lat, lon, alt) of each recorded fix (its boot time from its raw packet)."""
    by_time = {}
    for raw, message in parse_packets(raw_packets(path)):
        if message.get_type() == "GLOBAL_POSITION_INT":
            by_time[raw.t_s] = message.time_boot_ms * 1e-3
    with MissionReader(path) as reader:
        fixes = [obj for _, _, obj in reader.messages(["/uav/1/fix"])]
    rows = [(f.t_s, by_time[f.t_s], f.latitude_deg, f.longitude_deg, f.altitude_m) for f in fixes]
    return np.array(rows)


def _imported_fixes(path: Path) -> np.ndarray:
    with MissionReader(path) as reader:
        boot0 = float(reader.config.provenance["boot_s_at_t0"])
        fixes = [obj for _, _, obj in reader.messages(["/uav/0/fix"])]
    return np.array(
        [(f.t_s, f.t_s + boot0, f.latitude_deg, f.longitude_deg, f.altitude_m) for f in fixes]
    )


def _tlog_times(tlog: Path) -> np.ndarray:
    """(tlog receive time, boot time) of every GLOBAL_POSITION_INT of the tlog."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    rows = []
    while True:
        message = log.recv_match(type="GLOBAL_POSITION_INT")
        if message is None:
            return np.array(rows)
        rows.append((message._timestamp, message.time_boot_ms * 1e-3))


def test_recorded_fixes_are_the_imported_ones(recorded: dict) -> None:
    live = recorded["fixes"]
    imported = _imported_fixes(recorded["imported"])
    by_boot = {round(b, 3): row for row, b in zip(imported, imported[:, 1], strict=True)}
    matched = [by_boot.get(round(b, 3)) for b in live[:, 1]]
    assert all(m is not None for m in matched), "a recorded fix the import does not have"
    matched_rows = np.array(matched)
    np.testing.assert_allclose(live[:, 2:4], matched_rows[:, 2:4], rtol=0, atol=1e-9)
    np.testing.assert_allclose(live[:, 4], matched_rows[:, 4], rtol=0, atol=1e-6)
    # online, a fix that arrives after a newer one is dropped (time_backwards); the import sorts
    assert len(live) >= 0.99 * len(imported)


def test_recorded_times_are_the_links(recorded: dict) -> None:
    live = recorded["fixes"]
    tlog = _tlog_times(recorded["tlog"])
    arrival_of_boot = {round(b, 3): t for t, b in tlog}
    arrival = np.array([arrival_of_boot[round(b, 3)] for b in live[:, 1]])
    t_rec = live[:, 0] - live[0, 0]
    t_link = arrival - arrival[0]  # the tlog's receive times, s (the stream keeps their pace)
    error = np.abs(t_rec - t_link)
    assert np.median(error) <= 0.5
    assert np.percentile(error, 95) <= 2.5
    # against the import: the difference is the link's own receive-minus-boot lag (its spread
    # is -1.0 to +3.8 s in this log), to the same tolerance
    lag = arrival - live[:, 1]
    difference = t_rec - (live[:, 1] - live[0, 1])
    assert np.ptp(lag) > 3.0
    assert np.median(np.abs(difference - (lag - lag[0]))) <= 0.5


def test_modes_texts_and_raw_packets_are_all_there(recorded: dict) -> None:
    live_events = events(recorded["live"])
    imported_events = events(recorded["imported"])
    modes = [
        e.message.split(": ", 1)[1].split(" (")[0] for e in live_events if e.name == "flight_mode"
    ]
    imported_modes = [e.message.split(" (")[0] for e in imported_events if e.name == "flight_mode"]
    assert modes == imported_modes[1:]  # the first mode is the vehicle event's
    texts = [e.message.split(": ", 1)[1] for e in live_events if e.name == "autopilot_text"]
    imported_texts = [e.message for e in imported_events if e.name == "autopilot_text"]
    assert texts == imported_texts
    raws = raw_packets(recorded["live"])
    assert not any(r.sent for r in raws), "nothing is sent without --guide"
    assert len([r for r in raws if not r.bad]) == 23894  # every packet of the tlog
    assert not any(r.bad for r in raws)


def test_the_live_log_replays_open_loop_and_views(recorded: dict, tmp_path: Path) -> None:
    replayed, rrd = tmp_path / "replayed.mcap", tmp_path / "live.rrd"
    result = replay(recorded["live"], "lawnmower", replayed, mode="open")
    assert result.mode == "open" and result.mission.replans >= 1
    with MissionReader(replayed) as reader:
        assert reader.summary.topics["/plan"] >= 1
        assert reader.config.source == "replay-open"
    written = write_recording([recorded["live"]], rrd)
    assert written.missions[0].uav_states == {1: len(recorded["fixes"])}
    assert rrd.stat().st_size > 10_000
