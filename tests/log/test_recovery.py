"""inspect / doctor / recover on complete, cut-short and damaged logs.

The oracle for "every message of every chunk that lay wholly before the cut" is the mcap
library: its summary gives each chunk's byte range, and its own chunk parser gives the chunk's
messages.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk

from sat_replay.errors import SatReplayError
from sat_replay.log import MissionReader, doctor, inspect, recover
from sat_replay.log.errors import NotMcapError, NotMissionLogError, RecoveryError
from sat_replay.log.mcapfile import MAGIC
from sat_replay.types import DetectionSet, Event, UavState
from tests.support.synthetic_mission import SMALL, write_mission

MessageKey = tuple[str, int, bytes]  # topic, log time, payload


@dataclass(frozen=True)
class Oracle:
    """A log's chunks as the mcap library sees them."""

    data: bytes
    chunk_starts: tuple[int, ...]
    chunk_ends: tuple[int, ...]
    chunk_messages: tuple[frozenset[MessageKey], ...]
    chunk_order: tuple[tuple[MessageKey, ...], ...]
    metadata_end: int

    @property
    def universe(self) -> frozenset[MessageKey]:
        return frozenset().union(*self.chunk_messages)

    def before(self, cut: int) -> frozenset[MessageKey]:
        kept = [
            m for end, m in zip(self.chunk_ends, self.chunk_messages, strict=True) if end <= cut
        ]
        return frozenset().union(*kept)


def oracle_of(path: Path) -> Oracle:
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        topics = {cid: c.topic for cid, c in summary.channels.items()}
        starts, ends, sets, orders = [], [], [], []
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            f.seek(index.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            records = [r for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]
            keys = tuple((topics[r.channel_id], r.log_time, r.data) for r in records)
            starts.append(index.chunk_start_offset)
            ends.append(index.chunk_start_offset + index.chunk_length)
            sets.append(frozenset(keys))
            orders.append(keys)
        metadata_end = max(i.offset + i.length for i in summary.metadata_indexes)
    return Oracle(
        path.read_bytes(), tuple(starts), tuple(ends), tuple(sets), tuple(orders), metadata_end
    )


def messages_of(path: Path) -> list[MessageKey]:
    """The recovered log's messages, read by the mcap library (CRCs checked)."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_summary() is not None, "recovered log has no summary"
        return [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]


def check_recovered(out: Path, oracle: Oracle, cut: int) -> list[MessageKey]:
    got = messages_of(out)
    assert len(set(got)) == len(got)
    assert oracle.before(cut) <= set(got), f"cut at {cut}: lost messages of whole chunks"
    assert set(got) <= oracle.universe, f"cut at {cut}: recovered messages that were not written"
    with MissionReader(out) as reader:
        assert reader.summary.complete and reader.config == SMALL.config()
        assert reader.summary.messages == len(got)
        assert sum(1 for _ in reader.messages(include_views=True)) == len(got)
    return got


@pytest.fixture
def no_fsync(monkeypatch: pytest.MonkeyPatch) -> None:
    """Thousands of recoveries in a test: skip the disk flush, not the logic."""
    monkeypatch.setattr(os, "fsync", lambda fd: None)


@pytest.fixture(scope="module")
def tiny_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Oracle]:
    """~3 KB, uncompressed, 4+ chunks: small enough to cut at every byte."""
    objects: list[Any] = [UavState(0, k * 0.25, float(k), -float(k), 0.5, 22.0) for k in range(16)]
    objects.insert(6, Event(1.5, "replan", "x"))
    objects.insert(9, DetectionSet(1.75, 0, ()))
    path = tmp_path_factory.mktemp("tiny") / "tiny.mcap"
    write_mission(path, SMALL, objects, compression="none", chunk_size_bytes=400, write_fix=False)
    oracle = oracle_of(path)
    assert len(oracle.chunk_ends) >= 4
    return path, oracle


@pytest.fixture(scope="module")
def zstd_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Oracle]:
    path = tmp_path_factory.mktemp("zstd") / "mission.mcap"
    write_mission(path, chunk_size_bytes=8192)
    return path, oracle_of(path)


def cut_copy(src: bytes, cut: int, path: Path) -> Path:
    path.write_bytes(src[:cut])
    return path


@pytest.mark.slow
def test_every_cut_of_a_small_log_recovers(
    tiny_log: tuple[Path, Oracle], tmp_path: Path, no_fsync: None
) -> None:
    _, oracle = tiny_log
    data = oracle.data
    cut_path, out = tmp_path / "cut.mcap", tmp_path / "out.mcap"
    salvaged_any = False
    for cut in range(len(data) + 1):
        cut_copy(data, cut, cut_path)
        if cut < oracle.metadata_end:
            with pytest.raises((NotMcapError, NotMissionLogError)):
                recover(cut_path, out, overwrite=True)
            continue
        report = recover(cut_path, out, overwrite=True)
        got = check_recovered(out, oracle, cut)
        assert report.messages_kept == len(got)
        salvaged_any |= report.messages_salvaged > 0
    assert salvaged_any  # uncompressed chunks cut short give up their whole messages


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(fraction=st.floats(0.0, 1.0))
def test_any_cut_of_a_zstd_log_recovers(
    zstd_log: tuple[Path, Oracle], tmp_path: Path, no_fsync: None, fraction: float
) -> None:
    _, oracle = zstd_log
    cut = round(fraction * len(oracle.data))
    cut_path = cut_copy(oracle.data, cut, tmp_path / "cut.mcap")
    out = tmp_path / "out.mcap"
    if cut < oracle.metadata_end:
        with pytest.raises((NotMcapError, NotMissionLogError)):
            recover(cut_path, out, overwrite=True)
        return
    report = recover(cut_path, out, overwrite=True)
    check_recovered(out, oracle, cut)
    if cut == len(oracle.data):
        assert report.dropped == () and report.messages_salvaged == 0


def test_zstd_chunk_cut_mid_way_gives_its_first_messages(tmp_path: Path) -> None:
    """One 200 KB chunk cut in half: streaming decompression of the stored prefix gives whole
    zstd blocks, hence the chunk's first messages, exactly."""
    path = tmp_path / "one.mcap"
    write_mission(path, chunk_size_bytes=1 << 22, chunk_span_s=1e4)
    oracle = oracle_of(path)
    assert len(oracle.chunk_ends) == 1
    cut = oracle.chunk_ends[0] - (oracle.chunk_ends[0] - oracle.metadata_end) // 2
    report = recover(cut_copy(oracle.data, cut, tmp_path / "cut.mcap"), tmp_path / "out.mcap")
    got = messages_of(tmp_path / "out.mcap")
    order = oracle.chunk_order[0]
    assert 0 < report.messages_salvaged == len(got) < len(order)
    assert sorted(got, key=lambda m: m[1]) == sorted(order[: len(got)], key=lambda m: m[1])
    assert report.last_good_t_s == max(m[1] for m in got) / 1e9
    assert any("cut short" in d for d in report.dropped)


def test_uncompressed_chunk_cut_keeps_every_whole_message(tmp_path: Path) -> None:
    path = tmp_path / "raw.mcap"
    write_mission(
        path,
        SMALL,
        replace(SMALL, duration_s=5.0).objects(),
        compression="none",
        chunk_size_bytes=1 << 22,
        chunk_span_s=1e4,
    )
    oracle = oracle_of(path)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    (index,) = summary.chunk_indexes
    records_at = index.chunk_length - index.uncompressed_size + index.chunk_start_offset
    # message record offsets from the message indexes, in file order
    with open(path, "rb") as f:
        f.seek(index.chunk_start_offset + 9)
        chunk = Chunk.read(ReadDataStream(f))
    ends, pos = [], 0
    while pos < len(chunk.data):
        length = int.from_bytes(chunk.data[pos + 1 : pos + 9], "little")
        pos += 9 + length
        ends.append(records_at + pos)
    for cut in (ends[10] - 1, ends[10], ends[10] + 1, ends[-2] + 5):
        report = recover(
            cut_copy(oracle.data, cut, tmp_path / "c.mcap"), tmp_path / "o.mcap", overwrite=True
        )
        whole = sum(1 for e in ends if e <= cut)
        assert report.messages_salvaged == report.messages_kept == whole


def test_malformed_record_in_a_chunk_cut_short_ends_the_salvage(tmp_path: Path) -> None:
    """A message record too short to be one, inside the chunk the file ends in: the messages
    before it are kept, the rest dropped and reported (no exception from the chunk parser)."""
    path = tmp_path / "raw.mcap"
    short = replace(SMALL, duration_s=5.0)
    write_mission(path, short, compression="none", chunk_size_bytes=1 << 22, chunk_span_s=1e4)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    (index,) = summary.chunk_indexes
    data = bytearray(path.read_bytes())
    records_at = index.chunk_length - index.uncompressed_size + index.chunk_start_offset
    pos = records_at
    for _ in range(3):  # the fourth record claims 10 bytes, less than a message's fixed fields
        pos += 9 + int.from_bytes(data[pos + 1 : pos + 9], "little")
    data[pos] = 0x05
    data[pos + 1 : pos + 9] = (10).to_bytes(8, "little")
    cut = records_at + index.uncompressed_size // 2
    report = recover(cut_copy(bytes(data), cut, tmp_path / "c.mcap"), tmp_path / "o.mcap")
    assert report.messages_salvaged == report.messages_kept == 3
    assert any("cut short" in d for d in report.dropped)


# --- damaged logs --------------------------------------------------------------------------


def test_doctor_says_what_is_wrong(zstd_log: tuple[Path, Oracle], tmp_path: Path) -> None:
    path, oracle = zstd_log
    report = doctor(path)
    assert report.healthy and report.complete and report.messages_checked == len(oracle.universe)

    at_chunk_end = cut_copy(oracle.data, oracle.chunk_ends[2], tmp_path / "a.mcap")
    report = doctor(at_chunk_end)
    assert not report.healthy and [p.kind for p in report.problems] == ["missing-summary"]

    mid_chunk = oracle.chunk_starts[3] + 100
    report = doctor(cut_copy(oracle.data, mid_chunk, tmp_path / "b.mcap"))
    kinds = {p.kind: p for p in report.problems}
    assert set(kinds) == {"truncated", "missing-summary"}
    assert kinds["truncated"].offset == oracle.chunk_starts[3]
    assert "inside Chunk record" in kinds["truncated"].detail

    flipped = bytearray(oracle.data)
    flipped[oracle.chunk_ends[3] - 200] ^= 0x40  # inside the 4th chunk's compressed records
    (tmp_path / "c.mcap").write_bytes(bytes(flipped))
    report = doctor(tmp_path / "c.mcap")
    bad = [p for p in report.problems if p.kind == "bad-crc"]
    assert oracle.chunk_starts[3] in {p.offset for p in bad}  # names the chunk
    assert any("data section" in p.detail for p in bad)  # and the DataEnd CRC


def test_doctor_refuses_what_is_not_a_mission_log(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"GIF89a" + bytes(100))
    with pytest.raises(NotMcapError):
        doctor(tmp_path / "x.mcap")
    from mcap_protobuf.writer import Writer

    from sat_replay.log.pb import uav_pb2

    with open(tmp_path / "y.mcap", "wb") as f, Writer(f) as writer:
        writer.write_message("/uav/0/state", uav_pb2.UavState(), log_time=0, publish_time=0)
    with pytest.raises(NotMissionLogError):
        doctor(tmp_path / "y.mcap")


def test_bad_chunk_is_dropped_whole_and_reported(
    zstd_log: tuple[Path, Oracle], tmp_path: Path
) -> None:
    _, oracle = zstd_log
    flipped = bytearray(oracle.data)
    flipped[oracle.chunk_ends[3] - 200] ^= 0x01
    (tmp_path / "bad.mcap").write_bytes(bytes(flipped))
    report = recover(tmp_path / "bad.mcap", tmp_path / "out.mcap")
    got = set(messages_of(tmp_path / "out.mcap"))
    lost = oracle.universe - got
    assert lost  # the damaged chunk's messages, only those
    assert any(lost == chunk for chunk in oracle.chunk_messages)
    assert any("chunk at byte" in d for d in report.dropped)
    assert report.warnings  # its data section no longer passes its CRC


@pytest.mark.slow
@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(position=st.floats(0.0, 1.0, exclude_max=True), mask=st.integers(1, 255))
def test_flipped_byte_is_never_healthy_and_never_a_traceback(
    zstd_log: tuple[Path, Oracle], tmp_path: Path, no_fsync: None, position: float, mask: int
) -> None:
    _, oracle = zstd_log
    data = bytearray(oracle.data)
    data[int(position * len(data))] ^= mask
    path = tmp_path / "flip.mcap"
    path.write_bytes(bytes(data))
    with contextlib.suppress(SatReplayError):
        assert not doctor(path).healthy
    for action in (lambda: inspect(path), lambda: list(MissionReader(path).messages())):
        with contextlib.suppress(SatReplayError):
            action()
    try:
        recover(path, tmp_path / "out.mcap", overwrite=True)
    except SatReplayError:
        return
    with MissionReader(tmp_path / "out.mcap") as reader:
        assert reader.summary.complete
        list(reader.messages(include_views=True))


def test_a_chunk_claiming_an_impossible_size_is_reported_not_raised(
    zstd_log: tuple[Path, Oracle], tmp_path: Path, no_fsync: None
) -> None:
    """A flipped high bit of a chunk's uncompressed size (found by the test above) once made
    zstandard raise OverflowError."""
    _, oracle = zstd_log
    data = bytearray(oracle.data)
    # chunk record: opcode, record length, start and end times, then uncompressed_size (u64 LE)
    data[oracle.chunk_starts[0] + 1 + 8 + 16 + 7] ^= 0x80
    path = tmp_path / "huge.mcap"
    path.write_bytes(bytes(data))
    report = doctor(path)
    assert not report.healthy
    result = recover(path, tmp_path / "out.mcap", overwrite=True)
    assert 0 < result.messages_kept < len(oracle.universe)
    assert any("claims" in line for line in result.dropped), result.dropped
    with MissionReader(tmp_path / "out.mcap") as reader:
        assert reader.summary.complete


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(body=st.binary(max_size=400), magic=st.booleans())
def test_random_bytes_give_clear_errors(
    tmp_path: Path, no_fsync: None, body: bytes, magic: bool
) -> None:
    path = tmp_path / "random.mcap"
    path.write_bytes((MAGIC if magic else b"") + body)
    for action in (
        lambda: doctor(path),
        lambda: inspect(path),
        lambda: MissionReader(path),
        lambda: recover(path, tmp_path / "out.mcap", overwrite=True),
    ):
        with pytest.raises(SatReplayError):
            action()


# --- what recover refuses ------------------------------------------------------------------


def test_recover_never_writes_its_input(zstd_log: tuple[Path, Oracle], tmp_path: Path) -> None:
    _, oracle = zstd_log
    cut = cut_copy(oracle.data, len(oracle.data) // 2, tmp_path / "cut.mcap")
    digest = hashlib.sha256(cut.read_bytes()).hexdigest()
    (tmp_path / "link.mcap").symlink_to(cut)
    os.link(cut, tmp_path / "hard.mcap")
    for out in (cut, tmp_path / "link.mcap", tmp_path / "hard.mcap", tmp_path / "." / "cut.mcap"):
        for overwrite in (False, True):
            with pytest.raises(RecoveryError, match="input"):
                recover(cut, out, overwrite=overwrite)
    (tmp_path / "taken.mcap").write_bytes(b"keep me")
    with pytest.raises(RecoveryError, match="exists"):
        recover(cut, tmp_path / "taken.mcap")
    assert (tmp_path / "taken.mcap").read_bytes() == b"keep me"
    with pytest.raises(RecoveryError, match="directory"):
        recover(cut, tmp_path / "nowhere" / "out.mcap")
    recover(cut, tmp_path / "out.mcap")
    assert hashlib.sha256(cut.read_bytes()).hexdigest() == digest
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left


def test_inspect_reports_counts_and_completeness(
    zstd_log: tuple[Path, Oracle], tmp_path: Path
) -> None:
    path, oracle = zstd_log
    info = inspect(path)
    assert info.complete and info.problems == ()
    assert info.messages == len(oracle.universe) == sum(info.topics.values())
    assert (info.scenario, info.planner) == ("sat", {"name": "sat", "version": "1.2.0"})
    assert info.duration_s == pytest.approx(19.9)
    cut = oracle.chunk_ends[1] + 10
    info = inspect(cut_copy(oracle.data, cut, tmp_path / "cut.mcap"))
    assert not info.complete
    assert info.messages == len(oracle.before(cut))
    assert any("truncated" in p for p in info.problems)


@pytest.mark.slow
def test_every_single_byte_flip_of_a_small_log_is_detected(
    tiny_log: tuple[Path, Oracle], tmp_path: Path
) -> None:
    """Every byte is covered by a check (chunk CRC, data-section CRC, summary CRC, magic,
    record framing): flipping any one of them never leaves the log healthy."""
    _, oracle = tiny_log
    path = tmp_path / "flip.mcap"
    undetected = []
    for i in range(len(oracle.data)):
        data = bytearray(oracle.data)
        data[i] ^= 0xFF
        path.write_bytes(bytes(data))
        try:
            if doctor(path).healthy:
                undetected.append(i)
        except SatReplayError:
            pass
    assert undetected == []
