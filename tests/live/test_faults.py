"""Faults during a guided recording, one run: the vehicle refuses the first mission, garbage
datagrams arrive on the link, the link drops for 10 s, the pilot takes over, and an
image-processing program sends good and malformed detections. Each is an event in the log,
the recording goes on to its end, and nothing is sent that should not be. A plan outside the
fence, and bad command lines, are their own short runs."""

from __future__ import annotations

import json
import signal
import socket
import time
from pathlib import Path

import pytest

import sat_replay.cli.record_commands  # noqa: F401  (registers the command)
from sat_replay.cli.app import main
from sat_replay.errors import SatReplayError
from sat_replay.log.reader import MissionReader
from sat_replay.outputs import partial_path
from sat_replay.scenarios.ny_alesund import NyAlesundScenarioParams
from tests.support.live import (
    LOOPBACK,
    events,
    free_udp_port,
    json_report,
    parse_packets,
    raw_packets,
    record,
    sim_vehicle,
    started,
    wait_until_bound,
)

DEFAULTS = NyAlesundScenarioParams()
ORIGIN = f"{DEFAULTS.latitude_deg},{DEFAULTS.longitude_deg}"
SPEEDUP = 10
GUIDANCE_TYPES = {
    "MISSION_COUNT",
    "MISSION_ITEM_INT",
    "MISSION_SET_CURRENT",
    "COMMAND_LONG",
    "COMMAND_INT",
}
GOOD = [
    {"format": "sat_replay.detections", "version": 1, "uav_id": 1,
     "detections": [{"target_id": 7, "x_m": 400.0 + k, "y_m": 50.0}]}
    for k in range(4)
] + [
    {"format": "sat_replay.detections", "version": 1, "uav_id": 1,
     "detections": [{"target_id": 8, "range_m": 30.0, "bearing_deg": 0.0}],
     "covariance_m2": [4.0, 0.0, 4.0]},
] * 3  # fmt: skip
MALFORMED = [
    b"\xff\xfe not json",
    b'{"format": "sat_replay.detections", "version": 2, "uav_id": 1, "detections": []}',
    b'{"format": "sat_replay.detections", "version": 1, "uav_id": 1, "detections": [{"x_m": 1}]}',
    b"[" * 100_000,
    b'{"format": "sat_replay.detections", "version": 1, "uav_id": -3, "detections": []}',
]


def _send_detections(port: int) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for k, good in enumerate(GOOD):
            s.sendto(json.dumps(good).encode(), (LOOPBACK, port))
            if k < len(MALFORMED):
                s.sendto(MALFORMED[k][:60000], (LOOPBACK, port))
            time.sleep(0.05)


@pytest.fixture(scope="module")
def faulty(tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("faults")
    port, feed_port = free_udp_port(), free_udp_port()
    live = tmp / "live.mcap"
    args = ["--planner", "visitation", "--targets", "ny-alesund", "--guide"]
    args += ["--fence-radius", "5000", "--origin", ORIGIN, "--duration", "60"]
    args += ["--time-scale", str(SPEEDUP), "--detections", f"udp://{LOOPBACK}:{feed_port}"]
    faults = ["--refuse-missions", "1", "--garbage", "15:30", "--drop-link", "25:10"]
    faults += ["--pilot-mode", "50:FBWA"]
    with started(record(port, live, *args), "record") as recorder:
        wait_until_bound(port)
        with started(
            sim_vehicle(port, "--origin", ORIGIN, "--speedup", str(SPEEDUP), "--wait-for-gcs")
            + faults,
            "sim-vehicle",
        ) as vehicle:
            wait_until_bound(feed_port)
            time.sleep(1.0)
            _send_detections(feed_port)
            code, out, err = recorder.finish(timeout_s=90)
            assert code == 0, err
            vehicle.signal(signal.SIGTERM)
            _, sim_out, _ = vehicle.finish(timeout_s=30)
    return {"live": live, "summary": json_report(out), "vehicle": json_report(sim_out)}


pytestmark = pytest.mark.slow


def _first(log_events: list, name: str, text: str = "") -> float:
    times = [e.t_s for e in log_events if e.name == name and text in e.message]
    assert times, f"no {name} event with {text!r}"
    return times[0]


def _guidance_sent_between(path: Path, start_s: float, end_s: float) -> list[str]:
    return [
        m.get_type()
        for raw, m in parse_packets(raw_packets(path))
        if raw.sent and start_s < raw.t_s < end_s and m.get_type() in GUIDANCE_TYPES
    ]


def test_a_refused_mission_is_an_event_and_sent_again(faulty: dict) -> None:
    log = events(faulty["live"])
    refused = _first(log, "guidance_error", "MAV_MISSION_DENIED")
    retried = _first(log, "guidance_retry")
    accepted = _first(log, "guidance_ack", "MAV_MISSION_ACCEPTED")
    assert refused < retried < accepted
    assert faulty["vehicle"]["missions_refused"] == 1
    assert faulty["vehicle"]["missions_accepted"] >= 1


def test_garbage_is_counted_and_kept_raw(faulty: dict) -> None:
    log = events(faulty["live"])
    garbage = _first(log, "link_garbage")
    assert 14.0 <= garbage <= 25.0
    bad = [r for r in raw_packets(faulty["live"]) if r.bad]
    assert bad and sum(len(r.data) for r in bad) == faulty["summary"]["bad_bytes"]


def test_link_loss_pauses_guidance_until_it_is_back(faulty: dict) -> None:
    log = events(faulty["live"])
    lost = _first(log, "link_lost")
    back = _first(log, "link_returned")
    assert 27.0 <= lost <= 31.0 and 34.0 <= back <= 38.0
    assert lost <= _first(log, "guidance_paused") < back <= _first(log, "guidance_resumed")
    assert _guidance_sent_between(faulty["live"], lost, back) == []


def test_the_pilots_mode_change_stops_guidance_at_once(faulty: dict) -> None:
    log = events(faulty["live"])
    stopped = _first(log, "guidance_stopped", "FBWA")
    assert 49.0 <= stopped <= 53.0  # the vehicle's clock and the recorder's agree to ~0.1 s
    assert _guidance_sent_between(faulty["live"], stopped, 1e9) == []
    assert _first(log, "recording_stopped") >= 59.0


def test_detections_good_and_malformed(faulty: dict) -> None:
    summary = faulty["summary"]
    assert summary["detections_malformed"] == len(MALFORMED)
    assert summary["detections_received"] == len(GOOD)
    log = events(faulty["live"])
    assert len([e for e in log if e.name == "detection_malformed"]) == len(MALFORMED)
    with MissionReader(faulty["live"]) as reader:
        seen = [
            d
            for _, _, scan in reader.messages(["/detections"])
            for d in scan.detections
            if d.target_id in (7, 8)
        ]
    assert sorted(d.x_m for d in seen if d.target_id == 7) == [400.0, 401.0, 402.0, 403.0]
    # From the UAV's position at arrival: placed while its last fix is under 2 s of mission
    # old (0.2 s of wall time here, which a loaded machine can miss once).
    ranged = [d for d in seen if d.target_id == 8]
    assert ranged and all(d.y_m > 0 for d in ranged)  # 30 m north of a UAV at y ~ 0


def test_nothing_but_guidance_reaches_the_vehicle(faulty: dict) -> None:
    received = set(faulty["vehicle"]["received"])
    assert received <= GUIDANCE_TYPES | {"HEARTBEAT"}


# --- short runs -----------------------------------------------------------------------------


def test_a_plan_outside_the_fence_is_refused_and_a_killed_recorder_leaves_a_log(
    tmp_path: Path,
) -> None:
    """Every target inside the fence, but loiter circles cross its south edge: refused, nothing
    sent. Then the recorder is killed (SIGKILL): its recorder child finishes the log with what
    it was sent (all but the last batch, 10 s of mission at most), left as LOG.partial."""
    lat, lon = DEFAULTS.latitude_deg, DEFAULTS.longitude_deg
    fence = tmp_path / "fence.txt"
    south, north = lat - 100 / 111_000, lat + 400 / 111_000
    west, east = lon - 0.02, lon + 3300 / (111_000 * 0.1925)
    fence.write_text(f"{south},{west}\n{south},{east}\n{north},{east}\n{north},{west}\n")
    port = free_udp_port()
    out = tmp_path / "live.mcap"
    live = partial_path(out)  # where it is written until the recording ends
    args = ["--planner", "visitation", "--targets", "ny-alesund", "--guide", "--fence"]
    args += [str(fence), "--origin", ORIGIN, "--time-scale", str(SPEEDUP)]
    with started(record(port, out, *args), "record") as recorder:
        wait_until_bound(port)
        with started(
            sim_vehicle(port, "--origin", ORIGIN, "--speedup", str(SPEEDUP), "--wait-for-gcs"),
            "sim-vehicle",
        ) as vehicle:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and _log_end_s(live) < 15.0:
                time.sleep(0.2)
            recorder.signal(signal.SIGKILL)
            recorder.finish(timeout_s=30)
            vehicle.signal(signal.SIGTERM)
            _, sim_out, _ = vehicle.finish(timeout_s=30)
    deadline = time.monotonic() + 30
    while not _complete(live):  # the orphaned child closes the log once it sees the pipe end
        assert time.monotonic() < deadline, "the recorder child did not finish the log"
        time.sleep(0.1)
    with MissionReader(live) as reader:
        assert reader.summary.end_s is not None and reader.summary.end_s >= 15.0
    refused = [e for e in events(live) if e.name == "guidance_refused"]
    assert refused and "outside the fence" in refused[0].message
    assert _guidance_sent_between(live, -1.0, 1e9) == []
    assert set(json_report(sim_out)["received"]) == {"HEARTBEAT"}
    assert not out.exists()  # not renamed: the recording did not end


def _log_end_s(path: Path) -> float:
    """How far the log being written reaches (its complete chunks), -1 before it has one."""
    try:
        with MissionReader(path) as reader:
            return reader.summary.end_s if reader.summary.end_s is not None else -1.0
    except SatReplayError:
        return -1.0


def _complete(path: Path) -> bool:
    try:
        with MissionReader(path) as reader:
            return reader.summary.complete
    except SatReplayError:
        return False


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--mavlink", "udpin:127.0.0.1:{port}", "--heartbeat-timeout", "1"], "no heartbeat"),
        (["--mavlink", "udpin:300.1.2.3:14550"], "cannot open the link"),
        (["--mavlink", "/dev/ttyNOSUCH0"], "cannot open the link"),
        (["--mavlink", "{file}"], "a file, not a link"),
        (["--mavlink", "udpin:127.0.0.1:{port}", "--guide"], "--guide needs an operating area"),
        (["--mavlink", "udpin:127.0.0.1:{port}", "--planner", "nosuch"], "nosuch"),
        (["--mavlink", "udpin:127.0.0.1:{port}", "--detections", "tcp://x:1"], "udp://HOST:PORT"),
        (["--mavlink", "udpin:127.0.0.1:{port}", "--set", "speed_mps=-1"], "speed_mps"),
    ],
    ids=[
        "no-heartbeat",
        "bad-host",
        "no-serial",
        "a-file",
        "guide-without-fence",
        "unknown-planner",
        "bad-feed",
        "bad-param",
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    out = tmp_path / "out.mcap"
    out.write_bytes(b"an existing log")
    port = str(free_udp_port())
    argv = [a.format(port=port, file=str(out)) for a in args]
    with pytest.raises(SystemExit) as exit_info:
        main(["record", *argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in err
    assert out.read_bytes() == b"an existing log"  # nothing written before a vehicle is heard
