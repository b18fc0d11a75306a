"""MissionWriter and MissionReader: checked against the mcap library's own readers, brute-force
filtering, and a recorder killed mid-mission."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections import Counter
from dataclasses import replace
from itertools import pairwise
from pathlib import Path
from typing import Any

import pytest
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.writer import Writer as ProtobufWriter

from sat_replay.geodesy import LocalProjection
from sat_replay.log import MissionReader, MissionWriter
from sat_replay.log.config_json import MISSION_METADATA_KEY, MISSION_METADATA_NAME, config_to_json
from sat_replay.log.errors import (
    LogError,
    LogNotFoundError,
    NotMcapError,
    NotMissionLogError,
)
from sat_replay.log.fix import fix_from_state
from sat_replay.log.pb import uav_pb2
from sat_replay.types import GeoOrigin, ProbabilityGrid, UavState
from tests.support.paths import REPO
from tests.support.sample_logs import assert_identical
from tests.support.synthetic_mission import SMALL, write_mission

PRIMARY_TOPIC = {
    "UavState": "/uav/{}/state",
    "DetectionSet": "/detections",
    "TruthSet": "/truth/targets",
    "TrackSet": "/estimate/tracks",
    "ProbabilityGrid": "/estimate/grid",
    "NvpSet": "/estimate/nvp",
    "Plan": "/plan",
    "Event": "/events",
}


def topic_of(obj: Any) -> str:
    return PRIMARY_TOPIC[type(obj).__name__].format(getattr(obj, "uav_id", ""))


def expected_counts(objects: list[Any]) -> Counter[str]:
    counts = Counter(topic_of(o) for o in objects)
    for o in objects:
        if isinstance(o, UavState):
            counts[f"/uav/{o.uav_id}/fix"] += 1
        if isinstance(o, ProbabilityGrid):
            counts["/estimate/grid/foxglove"] += 1
    return counts


MISSION = replace(SMALL, duration_s=30.0, uavs=2)


@pytest.fixture(scope="module")
def sample_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Any]]:
    path = tmp_path_factory.mktemp("log") / "mission.mcap"
    objects = write_mission(path, MISSION, chunk_size_bytes=16384)
    return path, objects


def test_reads_back_config_counts_and_objects(sample_log: tuple[Path, list[Any]]) -> None:
    path, objects = sample_log
    with MissionReader(path) as reader:
        assert reader.config == MISSION.config()
        summary = reader.summary
        back = [obj for _, _, obj in reader.messages()]
    assert summary.complete and summary.chunks > 3
    assert summary.topics == expected_counts(objects)
    assert summary.messages == sum(expected_counts(objects).values())
    assert (summary.start_s, summary.end_s) == (0.0, pytest.approx(29.9))
    assert summary.duration_s == pytest.approx(29.9)
    # written in time order, so read back in the same order (stable for equal times)
    assert len(back) == len(objects)
    for got, want in zip(back, objects, strict=True):
        assert_identical(got, want)


def test_mcap_library_reads_the_same_messages(sample_log: tuple[Path, list[Any]]) -> None:
    """The peer implementation: mcap's seeking reader (chunk CRCs checked) decodes every message
    with the schema stored in the log, and its stream reader checks the data-section CRC."""
    path, _ = sample_log
    with MissionReader(path) as reader:
        ours = list(reader.messages(include_views=True))
    with open(path, "rb") as f:
        mcap = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        theirs = list(mcap.iter_decoded_messages())
        metadata = list(mcap.iter_metadata())
    assert [(t, s) for t, s, _ in ours] == [(c.topic, m.log_time / 1e9) for _, c, m, _ in theirs]
    for (_, _, obj), (_, channel, message, decoded) in zip(ours, theirs, strict=True):
        assert message.publish_time == message.log_time
        if channel.topic.endswith("/state"):
            assert (decoded.x_m, decoded.heading_rad) == (obj.x_m, obj.heading_rad)
        if channel.topic.endswith("/fix"):
            assert (decoded.latitude, decoded.heading) == (obj.latitude_deg, obj.bearing_rad)
    assert [m.name for m in metadata] == [MISSION_METADATA_NAME]
    assert metadata[0].metadata[MISSION_METADATA_KEY] == config_to_json(MISSION.config())
    with open(path, "rb") as f:
        streamed = sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages())
    assert streamed == len(ours)


def test_chunks_respect_size_and_span(tmp_path: Path) -> None:
    path = tmp_path / "m.mcap"
    write_mission(path, replace(SMALL, duration_s=60.0), chunk_size_bytes=64 * 1024)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    chunks = summary.chunk_indexes
    assert len(chunks) >= 6
    for c in chunks:
        assert c.compression == "zstd" and c.compressed_size < c.uncompressed_size
        assert c.message_end_time - c.message_start_time < 10_000_000_000  # 10 s span
        assert c.uncompressed_size < 64 * 1024 + 4096  # one message past the size at most
    starts = [c.message_start_time for c in chunks]
    assert starts == sorted(starts)
    assert all(a.message_end_time <= b.message_start_time for a, b in pairwise(chunks))


def test_messages_filter_like_brute_force(sample_log: tuple[Path, list[Any]]) -> None:
    path, _ = sample_log
    with MissionReader(path) as reader:
        everything = list(reader.messages(include_views=True))
        cases = [
            (None, None, None, False),
            (["/uav/1/state", "/estimate/grid/foxglove"], None, None, False),
            ("/plan", None, None, False),
            (None, 3.05, 11.0, False),
            (None, 3.05, 11.0, True),
            (["/detections"], 29.85, None, False),
            (["/no/such/topic"], None, None, False),
        ]
        for topics, start, end, views in cases:
            got = list(reader.messages(topics, start, end, include_views=views))
            names = None if topics is None else {topics} if isinstance(topics, str) else set(topics)
            want = [
                m
                for m in everything
                if (names is not None and m[0] in names)
                or (names is None and (views or not m[0].endswith(("/fix", "/foxglove"))))
            ]
            want = [
                m for m in want if (start is None or m[1] >= start) and (end is None or m[1] < end)
            ]
            assert [(t, s) for t, s, _ in got] == [(t, s) for t, s, _ in want], (topics, start, end)


def test_out_of_order_writes_come_back_in_time_order(tmp_path: Path) -> None:
    """Within a chunk the writer sorts; across chunks the reader merges."""
    path = tmp_path / "ooo.mcap"
    times = [0.5, 0.1, 0.3, 0.2, 2.0, 1.0, 1.5, 0.05, 3.0, 2.5]
    with MissionWriter(path, SMALL.config(), chunk_size_bytes=200) as writer:
        for k, t in enumerate(times):
            writer.write_uav_state(UavState(0, t, float(k), 0.0, 0.0, 1.0))
    with MissionReader(path) as reader:
        got = [(obj.t_s, obj.x_m) for _, _, obj in reader.messages()]
    assert [t for t, _ in got] == sorted(times)
    assert sorted(got) == sorted((t, float(k)) for k, t in enumerate(times))


def test_fix_topic_carries_the_geodetic_position(sample_log: tuple[Path, list[Any]]) -> None:
    path, objects = sample_log
    projection = LocalProjection(MISSION.origin)
    states = [o for o in objects if isinstance(o, UavState) and o.uav_id == 1]
    with MissionReader(path) as reader:
        fixes = [obj for _, _, obj in reader.messages(["/uav/1/fix"])]
    assert fixes == [fix_from_state(s, projection) for s in states]


def test_finished_chunks_are_on_disk_before_close(tmp_path: Path) -> None:
    """Each finished chunk is handed to the OS at once: a second reader of the file sees it
    while the writer is still open."""
    path = tmp_path / "open.mcap"
    writer = MissionWriter(path, SMALL.config(), chunk_size_bytes=1024)
    k = 0
    while k < 200 or writer.pending_messages == 0:
        writer.write_uav_state(UavState(0, k * 0.1, float(k), 0.0, 0.0, 22.0))
        k += 1
    try:
        with MissionReader(path) as reader:
            assert not reader.summary.complete
            seen = [obj.x_m for _, _, obj in reader.messages(["/uav/0/state"])]
            fixes = list(reader.messages(["/uav/0/fix"]))
        assert seen == [float(i) for i in range(len(seen))]
        assert len(seen) + len(fixes) == writer.message_count - writer.pending_messages
    finally:
        writer.close()
    with MissionReader(path) as reader:
        assert reader.summary.complete and reader.summary.topics["/uav/0/state"] == k


_RECORDER = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {repo!r})
    from tests.support.synthetic_mission import SMALL
    from sat_replay.log import MissionWriter
    from sat_replay.types import UavState
    writer = MissionWriter({path!r}, SMALL.config(), chunk_size_bytes=2048)
    k = 0
    while True:
        writer.write_uav_state(UavState(0, k * 0.1, float(k), 0.0, 0.0, 22.0))
        k += 1
        if k == 3000:
            print(writer._file._chunk_indexes[-1].message_end_time, flush=True)
            sys.stdin.read()  # wait to be killed
    """
)


def test_killed_recorder_loses_at_most_the_chunk_in_progress(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    code = _RECORDER.format(repo=str(REPO), path=str(path))
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        last_flushed_ns = int(proc.stdout.readline())
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    with MissionReader(path) as reader:
        assert not reader.summary.complete
        times = [obj.t_s for _, _, obj in reader.messages(["/uav/0/state"])]
    assert times == [k * 0.1 for k in range(len(times))]
    assert round(times[-1] * 1e9) >= last_flushed_ns  # every finished chunk is there
    assert len(times) <= 3000


def test_reads_a_log_written_by_the_mcap_library(tmp_path: Path) -> None:
    """Other writers keep schemas and channels inside chunks; complete and cut-short both."""
    path = tmp_path / "lib.mcap"
    with open(path, "wb") as f, ProtobufWriter(f, chunk_size=2048) as writer:
        writer.add_metadata(
            MISSION_METADATA_NAME, {MISSION_METADATA_KEY: config_to_json(SMALL.config())}
        )
        for k in range(300):
            msg = uav_pb2.UavState(t_s=k * 0.5, uav_id=2, x_m=float(k))
            writer.write_message("/uav/2/state", msg, log_time=k * 500_000_000, publish_time=0)
            writer.write_message(
                "/camera/info", LocationFix(latitude=1.0), log_time=k * 500_000_000
            )
    with MissionReader(path) as reader:
        assert reader.summary.topics == {"/uav/2/state": 300, "/camera/info": 300}
        xs = [obj.x_m for _, _, obj in reader.messages()]
        with pytest.raises(LogError, match="/camera/info"):
            list(reader.messages(["/camera/info"]))
    assert xs == [float(k) for k in range(300)]
    cut = tmp_path / "lib_cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with MissionReader(cut) as reader:
        assert not reader.summary.complete
        xs = [obj.x_m for _, _, obj in reader.messages()]
    assert 50 < len(xs) < 250 and xs == [float(k) for k in range(len(xs))]


def test_metadata_is_found_without_a_metadata_index(tmp_path: Path) -> None:
    from mcap.writer import IndexType, Writer

    path = tmp_path / "noindex.mcap"
    with open(path, "wb") as f:
        writer = Writer(f, index_types=IndexType.CHUNK | IndexType.MESSAGE)
        writer.start()
        writer.add_metadata(
            MISSION_METADATA_NAME, {MISSION_METADATA_KEY: config_to_json(SMALL.config())}
        )
        writer.finish()
    with MissionReader(path) as reader:
        assert reader.summary.complete and reader.config == SMALL.config()


def test_opening_what_is_not_a_mission_log(tmp_path: Path) -> None:
    with pytest.raises(LogNotFoundError, match="no such file"):
        MissionReader(tmp_path / "missing.mcap")
    with pytest.raises(LogError, match="directory"):
        MissionReader(tmp_path)
    (tmp_path / "text.mcap").write_text("hello")
    with pytest.raises(NotMcapError, match="not an MCAP file"):
        MissionReader(tmp_path / "text.mcap")
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(NotMcapError):
        MissionReader(tmp_path / "empty.mcap")
    plain = tmp_path / "plain.mcap"
    with open(plain, "wb") as f, ProtobufWriter(f) as writer:
        writer.write_message("/uav/0/state", uav_pb2.UavState(), log_time=0, publish_time=0)
    with pytest.raises(NotMissionLogError, match=r"sat_replay\.mission"):
        MissionReader(plain)


def test_writer_reports_a_log_it_cannot_create(tmp_path: Path) -> None:
    from sat_replay.log.errors import LogWriteError

    with pytest.raises(LogWriteError, match="cannot create"):
        MissionWriter(tmp_path / "no" / "such" / "dir.mcap", SMALL.config())
    with pytest.raises(LogWriteError, match="latitude"):
        MissionWriter(tmp_path / "pole.mcap", SMALL.config(origin=GeoOrigin(90.0, 0.0)))
