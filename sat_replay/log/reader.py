"""``MissionReader``: a mission log read back into domain objects, in time order.

A complete log is read through its summary (chunk indexes: only the chunks that hold the asked
topics and times are decompressed). A log cut short (no summary) is read through a front-to-back
scan: every complete chunk is read; the chunk the file ends in is not (``sat-replay recover``
salvages its whole messages into a new, complete log).

Both read chunks with :mod:`sat_replay.log.chunks`. The mcap library's reader
(``mcap.reader.make_reader(...).iter_messages``) would give the same objects in the same order
from a complete log, but at 2.5 times the CPU time (``tools/bench_log.py --library``,
docs/benchmarks.md): it builds a record object per message and merges them through a heap, where
the scanner takes each chunk's records as tuples, in order.
"""

from __future__ import annotations

import heapq
import mmap
import operator
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.records import Channel, Metadata, Schema
from mcap.well_known import MessageEncoding, SchemaEncoding

from sat_replay.log import scan as mscan
from sat_replay.log import topics as mtopics
from sat_replay.log.chunks import ChunkError, ChunkRef, decompress_chunk, parse_chunk_records
from sat_replay.log.config_json import (
    MISSION_METADATA_KEY,
    MISSION_METADATA_NAME,
    config_from_json,
)
from sat_replay.log.decode import MessageDecodeError, decoder_for
from sat_replay.log.encode import NS_PER_S, time_ns
from sat_replay.log.errors import (
    DamagedLogError,
    LogError,
    LogNotFoundError,
    NotMcapError,
    NotMissionLogError,
)
from sat_replay.log.mission_end import MISSION_END_NAME, mission_end_from_metadata
from sat_replay.log.records import CHANNEL_ID, LOG_NS, Problem, RawMessage
from sat_replay.log.summary import SummaryInfo, read_metadata_at, read_summary
from sat_replay.log.topics import TopicKind
from sat_replay.types import MissionConfig, MissionEnd


@dataclass(frozen=True)
class LogSummary:
    """What a log holds: message counts per topic, the time span (s of mission time), whether
    it is complete (has its summary) and, for an incomplete log, what is missing."""

    messages: int
    topics: dict[str, int]
    start_s: float | None
    end_s: float | None
    complete: bool
    chunks: int
    problems: tuple[str, ...] = field(default=())

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message, s (0 for an empty log)."""
        if self.start_s is None or self.end_s is None:
            return 0.0
        return self.end_s - self.start_s


@dataclass(frozen=True)
class _Channel:
    id: int
    topic: str
    kind: TopicKind | None
    decode: Callable[[bytes], Any] | None
    problem: str | None


class MissionReader:
    """Opens a mission log. Raises LogNotFoundError, NotMcapError, NotMissionLogError or
    DamagedLogError (all SatReplayError) with a one-line message naming the file."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._buf = _map_file(self.path)
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    def _open(self) -> None:
        buf = self._buf
        if not mscan.looks_like_mcap(buf):
            raise NotMcapError(self.path)
        info = read_summary(buf)
        self._scanned: tuple[dict[int, int], int | None, int | None] | None = None
        self._unknown_channel_messages = 0
        self._problems: list[Problem] = []
        if isinstance(info, SummaryInfo) and not info.unresolved:
            self.complete = True
            schemas, channels = info.schemas, info.channels
            self._chunks = sorted(info.chunks, key=lambda c: (c.start_ns, c.offset))
            self._statistics = info.statistics
            metadata = self._indexed_metadata(info)
            if not metadata:  # a writer that does not index metadata: look in the data
                metadata = [m for _, m in mscan.scan(buf, verify_chunks=False).metadata]
        else:
            self.complete = False
            self._statistics = None
            schemas, channels, metadata = self._scan(buf)
        self.config: MissionConfig = self._config_from(metadata)
        self.mission_end: MissionEnd | None = self._mission_end_from(metadata)
        """How the mission ended, from its ``sat_replay.mission_end`` record (None: no record,
        or one that does not read, which is then listed in the summary's problems)."""
        self._channels = {
            cid: _make_channel(ch, schemas.get(ch.schema_id)) for cid, ch in channels.items()
        }
        self._summary: LogSummary | None = None

    # --- context manager ------------------------------------------------------------------

    def __enter__(self) -> MissionReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        buf = self._buf
        if isinstance(buf, mmap.mmap) and not buf.closed:
            buf.close()

    # --- what the log holds ---------------------------------------------------------------

    @property
    def topics(self) -> dict[str, str]:
        """{topic: schema name} of every channel in the log."""
        return {c.topic: (c.kind.schema_name if c.kind else "?") for c in self._channels.values()}

    @property
    def summary(self) -> LogSummary:
        """Counts and time span: from the statistics of a complete log, from the chunks read at
        opening for a log cut short."""
        if self._summary is None:
            self._summary = self._make_summary()
        return self._summary

    def _scan(
        self, buf: bytes | mmap.mmap
    ) -> tuple[dict[int, Schema], dict[int, Channel], list[Metadata]]:
        """For a log without a (usable) summary: walk it once, reading every chunk that passes
        its CRC for the schemas and channels other writers keep inside chunks, and for message
        counts and time span. Chunks that fail are left out and listed in the problems."""
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        counts: dict[int, int] = {}
        span: list[int] = []

        def take(chunk: ChunkRef, raw: bytes) -> None:
            try:
                content = parse_chunk_records(raw, chunk.offset)
            except ChunkError as exc:
                self._problems.append(exc.problem)
                rejected.add(chunk.offset)
                return
            for schema in content.schemas:
                schemas.setdefault(schema.id, schema)
            for channel in content.channels:
                channels.setdefault(channel.id, channel)
            times = [m[LOG_NS] for m in content.messages]
            for channel_id, *_ in content.messages:
                counts[channel_id] = counts.get(channel_id, 0) + 1
            if times:
                span.extend((min(times), max(times)))

        rejected: set[int] = set()
        result = mscan.scan(buf, on_chunk=take)
        for schema_id, schema in result.schemas.items():
            schemas.setdefault(schema_id, schema)
        for channel_id, channel in result.channels.items():
            channels.setdefault(channel_id, channel)
        good = [c for c in result.chunks if c.offset not in rejected]
        self._chunks = sorted(good, key=lambda c: (c.start_ns, c.offset))
        self._problems[:0] = result.problems
        if result.loose_messages:
            self._problems.append(
                Problem("malformed", None, "messages outside chunks are not read")
            )
        self._scanned = (counts, min(span, default=None), max(span, default=None))
        return schemas, channels, [m for _, m in result.metadata]

    def _make_summary(self) -> LogSummary:
        counts: dict[int, int] = dict.fromkeys(self._channels, 0)
        stats = self._statistics
        span: tuple[int, int] | None = None
        if stats is not None:
            counts.update(stats.channel_message_counts)
            messages = stats.message_count
            span = (stats.message_start_time, stats.message_end_time) if messages else None
        elif self._scanned is not None:
            scanned, lo, hi = self._scanned
            counts.update(scanned)
            messages = sum(counts.values())
            span = None if lo is None or hi is None else (lo, hi)
        else:
            messages = 0
        by_topic: dict[str, int] = {}
        for cid, n in counts.items():
            ch = self._channels.get(cid)
            topic = ch.topic if ch is not None else f"<channel {cid}>"
            by_topic[topic] = by_topic.get(topic, 0) + n
        return LogSummary(
            messages=messages,
            topics=by_topic,
            start_s=None if span is None else span[0] / NS_PER_S,
            end_s=None if span is None else span[1] / NS_PER_S,
            complete=self.complete,
            chunks=len(self._chunks),
            problems=tuple(str(p) for p in self._problems),
        )

    # --- messages -------------------------------------------------------------------------

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start_s: float | None = None,
        end_s: float | None = None,
        *,
        include_views: bool = False,
    ) -> Iterator[tuple[str, float, Any]]:
        """Yield ``(topic, t_s, obj)`` in log-time order, decoded into domain types.

        ``topics``: the topics to read (None: every topic of the format in the log except the
        views ``/uav/<id>/fix`` and ``/estimate/grid/foxglove``, unless ``include_views``, and
        the raw ``/mavlink/raw``, read only when named).
        Messages logged at or after ``start_s`` and before ``end_s`` (s of mission time). ``t_s``
        is the MCAP log time in seconds (ns resolution); ``obj.t_s`` holds the exact time.
        Topics of other formats are skipped. Raises DamagedLogError on a chunk or message that
        cannot be read.
        """
        wanted = self._wanted_channels(topics, include_views)
        lo = None if start_s is None else time_ns(start_s)
        hi = None if end_s is None else time_ns(end_s)
        chunks = [
            c
            for c in self._chunks
            if (lo is None or c.end_ns >= lo)
            and (hi is None or c.start_ns < hi)
            and (c.channel_ids is None or not c.channel_ids.isdisjoint(wanted))
        ]
        decoders = {cid: (ch.topic, ch.decode) for cid, ch in wanted.items()}
        for chunk, batch in self._batches(chunks, wanted, lo, hi):
            for channel_id, _, log_ns, _, data in batch:
                topic, decode = decoders[channel_id]
                try:
                    obj = decode(data)  # type: ignore[misc]
                except MessageDecodeError as exc:
                    raise DamagedLogError(
                        self.path,
                        f"message on {topic} at log time {log_ns} ns (chunk at byte "
                        f"{chunk.offset}) does not decode ({exc})",
                    ) from None
                yield topic, log_ns / NS_PER_S, obj

    @property
    def unknown_channel_messages(self) -> int:
        """Messages skipped so far by :meth:`messages` because their channel has no Channel
        record (it was lost to damage): counted, never an error."""
        return self._unknown_channel_messages

    def _wanted_channels(
        self, topics: Iterable[str] | None, include_views: bool
    ) -> dict[int, _Channel]:
        if topics is None:
            return {
                cid: ch
                for cid, ch in self._channels.items()
                if ch.decode is not None
                and ch.kind is not None
                and not ch.kind.is_raw
                and (include_views or not ch.kind.is_view)
            }
        names = {topics} if isinstance(topics, str) else set(topics)
        wanted = {}
        for cid, ch in self._channels.items():
            if ch.topic in names:
                if ch.decode is None:
                    raise LogError(self.path, f"topic {ch.topic}: {ch.problem}")
                wanted[cid] = ch
        return wanted

    def _batches(
        self, chunks: list[ChunkRef], wanted: dict[int, _Channel], lo: int | None, hi: int | None
    ) -> Iterator[tuple[ChunkRef, list[RawMessage]]]:
        """The wanted messages of the chunks (sorted by start time) in log-time order, in
        batches: a whole chunk when it is in order and ends before the next one starts (the
        usual case), else one message at a time from a merge. Ties keep file order."""
        heap: list[tuple[int, int, ChunkRef, RawMessage]] = []
        serial = 0
        index = 0
        while index < len(chunks) or heap:
            if index < len(chunks) and (not heap or chunks[index].start_ns <= heap[0][0]):
                chunk = chunks[index]
                index += 1
                selected = self._chunk_messages(chunk)
                if lo is not None or hi is not None or len(wanted) < len(self._channels):
                    lo_ns = -1 if lo is None else lo
                    hi_ns = 2**64 if hi is None else hi
                    selected = [
                        m
                        for m in selected
                        if m[CHANNEL_ID] in wanted and lo_ns <= m[LOG_NS] < hi_ns
                    ]
                next_start = chunks[index].start_ns if index < len(chunks) else None
                if (
                    not heap
                    and _sorted(selected)
                    and (next_start is None or not selected or selected[-1][LOG_NS] <= next_start)
                ):
                    yield chunk, selected
                    continue
                for m in selected:
                    heap.append((m[LOG_NS], serial, chunk, m))
                    serial += 1
                heapq.heapify(heap)
                continue
            _, _, chunk, m = heapq.heappop(heap)
            yield chunk, [m]

    def _load_chunk(self, chunk: ChunkRef) -> list[RawMessage]:
        raw = decompress_chunk(self._buf, chunk)
        return parse_chunk_records(raw, chunk.offset).messages

    def _chunk_messages(self, chunk: ChunkRef) -> list[RawMessage]:
        """A chunk's messages, less those of channels with no Channel record (lost to damage:
        counted in :attr:`unknown_channel_messages`)."""
        try:
            messages = self._load_chunk(chunk)
        except ChunkError as exc:
            raise DamagedLogError(self.path, str(exc.problem)) from None
        known = self._channels
        if chunk.channel_ids is None or not chunk.channel_ids <= known.keys():
            kept = [m for m in messages if m[CHANNEL_ID] in known]
            self._unknown_channel_messages += len(messages) - len(kept)
            return kept
        return messages

    # --- configuration --------------------------------------------------------------------

    def _indexed_metadata(self, info: SummaryInfo) -> list[Metadata]:
        records = []
        for index in info.metadata_indexes:
            if index.name not in (MISSION_METADATA_NAME, MISSION_END_NAME):
                continue
            record = read_metadata_at(self._buf, index)
            if isinstance(record, Problem):
                raise DamagedLogError(self.path, str(record))
            records.append(record)
        return records

    def _mission_end_from(self, metadata: list[Metadata]) -> MissionEnd | None:
        records = [m for m in metadata if m.name == MISSION_END_NAME]
        if not records:
            return None
        try:
            return mission_end_from_metadata(records[-1].metadata)
        except ValueError as exc:
            self._problems.append(Problem("malformed", None, str(exc)))
            return None

    def _config_from(self, metadata: list[Metadata]) -> MissionConfig:
        mission = [m for m in metadata if m.name == MISSION_METADATA_NAME]
        if not mission:
            raise NotMissionLogError(self.path, f"no {MISSION_METADATA_NAME!r} metadata record")
        text = mission[0].metadata.get(MISSION_METADATA_KEY)
        if text is None:
            raise NotMissionLogError(
                self.path, f"the {MISSION_METADATA_NAME!r} record has no {MISSION_METADATA_KEY!r}"
            )
        return config_from_json(text, self.path)


def _sorted(messages: list[RawMessage]) -> bool:
    times = [m[LOG_NS] for m in messages]
    return all(map(operator.le, times, times[1:]))


def _make_channel(channel: Channel, schema: Schema | None) -> _Channel:
    kind = mtopics.kind_of(channel.topic)
    problem = None
    if kind is None:
        problem = "not a topic of the mission log format"
    elif channel.message_encoding != MessageEncoding.Protobuf:
        problem = f"message encoding {channel.message_encoding!r}, not protobuf"
    elif schema is None or schema.encoding != SchemaEncoding.Protobuf:
        problem = "no protobuf schema"
    elif schema.name != kind.schema_name:
        problem = f"schema {schema.name}, expected {kind.schema_name}"
    decode = None
    if problem is None and kind is not None:
        decode = decoder_for(kind, mtopics.uav_id_of(channel.topic))
    return _Channel(channel.id, channel.topic, kind, decode, problem)


def _map_file(path: Path) -> bytes | mmap.mmap:
    """The file's bytes, memory-mapped (empty files read as b"")."""
    try:
        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            if size == 0:
                return b""
            return mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    except FileNotFoundError:
        raise LogNotFoundError(path) from None
    except IsADirectoryError:
        raise LogError(path, "is a directory, not a log file") from None
    except PermissionError:
        raise LogError(path, "permission denied") from None
    except OSError as exc:
        raise LogError(path, f"cannot read ({exc.strerror})") from None
