"""Inspecting, checking and recovering mission logs, complete, cut short or damaged.

- :func:`inspect`: what a log holds (counts, time span, scenario, planner), and whether its
  mission ran its course or was cut short, when and why (:func:`end_status`).
- :func:`doctor`: every structural check (magic, record framing, chunk CRCs and decompression,
  message indexes, data-section and summary CRCs, summary against data) and a decode of every
  message; healthy or damaged, saying what and where.
- :func:`recover`: a new, complete log with every message of every intact chunk, the whole
  messages of the chunk a cut-short file ends in (streaming decompression of its stored prefix;
  they cannot be CRC-checked, so each must decode to be kept) and the metadata records. Chunks
  that fail their CRC are dropped whole: which of their bytes are wrong cannot be known.
"""

from __future__ import annotations

import contextlib
import math
import mmap
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, Metadata, Schema

from sat_replay.log import scan as mscan
from sat_replay.log.config_json import (
    MISSION_METADATA_KEY,
    MISSION_METADATA_NAME,
    config_from_json,
)
from sat_replay.log.decode import MessageDecodeError
from sat_replay.log.encode import NS_PER_S
from sat_replay.log.errors import (
    LogNotFoundError,
    MissionConfigFormatError,
    NotMcapError,
    NotMissionLogError,
    RecoveryError,
)
from sat_replay.log.mcapfile import McapFileWriter
from sat_replay.log.reader import MissionReader, _make_channel, _map_file
from sat_replay.log.scan import (
    CHANNEL_ID,
    DATA,
    LOG_NS,
    ChunkError,
    ChunkRef,
    Problem,
    RawMessage,
)
from sat_replay.log.writer import DEFAULT_CHUNK_SIZE_BYTES, DEFAULT_CHUNK_SPAN_S, LIBRARY
from sat_replay.types import MissionConfig, MissionEnd

_MAX_DECODE_PROBLEMS = 20


@dataclass(frozen=True)
class LogInfo:
    """What :func:`inspect` reports (times in s of mission time).

    ``complete``: the log has its summary and its mission ran its planned duration. Otherwise
    it was cut short at ``cut_short_at_s`` of ``planned_duration_s``, for ``cut_reason``
    (see :func:`end_status`); ``has_summary`` tells a log finished after a stop from one whose
    recorder died first.
    """

    path: str
    messages: int
    duration_s: float
    start_s: float | None
    end_s: float | None
    topics: dict[str, int]
    scenario: str | None
    planner: dict[str, str] | None
    complete: bool
    problems: tuple[str, ...] = ()
    has_summary: bool = True
    planned_duration_s: float | None = None
    cut_short_at_s: float | None = None
    cut_reason: str = ""

    @property
    def status(self) -> str:
        return "complete" if self.complete else "cut short"

    def to_json(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "messages": self.messages,
            "duration_s": self.duration_s,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "topics": dict(self.topics),
            "scenario": self.scenario,
            "planner": None if self.planner is None else dict(self.planner),
            "complete": self.complete,
            "status": self.status,
            "has_summary": self.has_summary,
            "planned_duration_s": _json_seconds(self.planned_duration_s),
            "cut_short_at_s": self.cut_short_at_s,
            "cut_reason": self.cut_reason,
            "problems": list(self.problems),
        }


def _json_seconds(value: float | None) -> float | None:
    """A duration for strict JSON: an endless one (a live recording's) is null."""
    return value if value is None or math.isfinite(value) else None


@dataclass(frozen=True)
class EndStatus:
    """Whether a mission log ran its course, or where and why it was cut short."""

    complete: bool
    cut_short_at_s: float | None
    cut_reason: str


NO_SUMMARY = "no summary: the recording ended before it finished the log"
ENDS_EARLY = "the log ends before its planned duration"


def end_status(
    has_summary: bool,
    end_s: float | None,
    config: MissionConfig,
    mission_end: MissionEnd | None,
) -> EndStatus:
    """Judge a log's end: a log without its summary is cut short at its last message; else its
    ``sat_replay.mission_end`` record says; a log without one (written by an importer, or
    recovered from a recording that was killed) is cut short when its last message comes more
    than one time step (``dt_s``, at most 1 s) before the planned duration."""
    last = 0.0 if end_s is None else end_s
    if not has_summary:
        return EndStatus(False, last, NO_SUMMARY)
    if mission_end is not None:
        if mission_end.cut_short:
            return EndStatus(False, mission_end.t_s, mission_end.reason or "cut short")
        return EndStatus(True, None, "")
    planned = config.duration_s
    if math.isfinite(planned) and last < planned - _step_s(config) - 1e-9 * max(1.0, planned):
        return EndStatus(False, last, ENDS_EARLY)
    return EndStatus(True, None, "")


def _step_s(config: MissionConfig) -> float:
    dt = config.params.get("dt_s")
    if isinstance(dt, int | float) and not isinstance(dt, bool) and 0 < dt <= 1.0:
        return float(dt)
    return 1.0


@dataclass(frozen=True)
class DoctorReport:
    """What :func:`doctor` found: ``healthy`` when ``problems`` is empty."""

    path: str
    problems: tuple[Problem, ...]
    messages_checked: int
    complete: bool

    @property
    def healthy(self) -> bool:
        return not self.problems

    @property
    def status(self) -> str:
        return "healthy" if self.healthy else "damaged"


@dataclass(frozen=True)
class RecoveryReport:
    """What :func:`recover` wrote: messages kept (``salvaged`` of them from a chunk cut short,
    not CRC-checked), the last good log time, and one line per part dropped."""

    input: str
    output: str
    messages_kept: int
    messages_salvaged: int
    last_good_t_s: float | None
    topics: dict[str, int]
    dropped: tuple[str, ...] = field(default=())
    warnings: tuple[str, ...] = field(default=())
    """Damage that could not be undone, e.g. a data section failing its CRC: records outside
    chunks (metadata, schemas, channels) may then hold wrong bytes."""


def inspect(path: str | Path) -> LogInfo:
    """Counts, time span, scenario and planner of a mission log (complete or not)."""
    with MissionReader(path) as reader:
        summary = reader.summary
        config = reader.config
        mission_end = reader.mission_end
    end = end_status(summary.complete, summary.end_s, config, mission_end)
    return LogInfo(
        path=str(path),
        messages=summary.messages,
        duration_s=summary.duration_s,
        start_s=summary.start_s,
        end_s=summary.end_s,
        topics=summary.topics,
        scenario=config.scenario,
        planner={"name": config.planner, "version": config.planner_version},
        complete=end.complete,
        problems=summary.problems,
        has_summary=summary.complete,
        planned_duration_s=config.duration_s,
        cut_short_at_s=end.cut_short_at_s,
        cut_reason=end.cut_reason,
    )


# --- doctor ------------------------------------------------------------------------------


def doctor(path: str | Path) -> DoctorReport:
    """Check a log completely. Raises LogNotFoundError, NotMcapError or NotMissionLogError
    (exit code 2) when the file is not a mission log at all; otherwise reports."""
    path = Path(path)
    buf = _map_file(path)
    try:
        return _doctor(path, buf)
    finally:
        if isinstance(buf, mmap.mmap):
            buf.close()


def _doctor(path: Path, buf: bytes | mmap.mmap) -> DoctorReport:
    if not mscan.has_magic(buf):
        raise NotMcapError(path)
    result = mscan.scan(buf)
    problems = list(result.problems)
    mission = _mission_metadata(path, result)
    try:
        config_from_json(mission.metadata.get(MISSION_METADATA_KEY, ""), path)
    except MissionConfigFormatError as exc:
        problems.append(Problem("malformed", None, f"mission metadata: {exc.reason}"))
    schemas = dict(result.schemas)
    channels = {
        cid: _make_channel(ch, schemas.get(ch.schema_id)) for cid, ch in result.channels.items()
    }
    counts: dict[int, int] = {}
    decode_problems = 0
    for chunk in result.chunks:
        try:
            content = mscan.parse_chunk_records(mscan.decompress_chunk(buf, chunk), chunk.offset)
        except ChunkError as exc:
            problems.append(exc.problem)
            continue
        for schema in content.schemas:
            schemas.setdefault(schema.id, schema)
        for record in content.channels:
            if record.id not in channels:
                channels[record.id] = _make_channel(record, schemas.get(record.schema_id))
        per_channel: dict[int, int] = {}
        for channel_id, _, log_ns, _, data in content.messages:
            per_channel[channel_id] = per_channel.get(channel_id, 0) + 1
            channel = channels.get(channel_id)
            if channel is None:
                problems.append(
                    Problem("malformed", chunk.offset, f"message on unknown channel {channel_id}")
                )
                continue
            if channel.decode is None:
                continue
            try:
                channel.decode(data)
            except MessageDecodeError as exc:
                decode_problems += 1
                if decode_problems <= _MAX_DECODE_PROBLEMS:
                    problems.append(
                        Problem(
                            "undecodable",
                            chunk.offset,
                            f"message on {channel.topic} at {log_ns} ns ({exc})",
                        )
                    )
        indexed = result.message_indexes.get(chunk.offset, {})
        if any(per_channel.get(cid, 0) != n for cid, n in indexed.items()):
            problems.append(
                Problem("malformed", chunk.offset, "message index disagrees with the chunk")
            )
        for cid, n in per_channel.items():
            counts[cid] = counts.get(cid, 0) + n
    if decode_problems > _MAX_DECODE_PROBLEMS:
        problems.append(
            Problem("undecodable", None, f"{decode_problems} messages do not decode in all")
        )
    complete = False
    if result.footer is not None:
        summary = mscan.read_summary(buf)
        if isinstance(summary, Problem):
            problems.append(summary)
        else:
            complete = True
            problems.extend(_summary_disagreements(result, summary, counts))
    return DoctorReport(str(path), tuple(problems), sum(counts.values()), complete)


def _mission_metadata(path: Path, result: mscan.ScanResult) -> Metadata:
    for _, record in result.metadata:
        if record.name == MISSION_METADATA_NAME:
            return record
    where = ""
    if result.stopped_at < result.size or result.problems:
        first = result.problems[0] if result.problems else None
        where = f" ({first})" if first else ""
    raise NotMissionLogError(path, f"no {MISSION_METADATA_NAME!r} metadata record{where}")


def _summary_disagreements(
    result: mscan.ScanResult, summary: mscan.SummaryInfo, counts: dict[int, int]
) -> list[Problem]:
    problems = []
    at = summary.summary_start
    if sorted(c.offset for c in summary.chunks) != sorted(c.offset for c in result.chunks):
        problems.append(Problem("bad-summary", at, "chunk indexes disagree with the chunks"))
    stats = summary.statistics
    if stats is not None:
        if stats.message_count != sum(counts.values()):
            problems.append(
                Problem(
                    "bad-summary",
                    at,
                    f"statistics count {stats.message_count} messages, the chunks hold "
                    f"{sum(counts.values())}",
                )
            )
        elif {k: v for k, v in stats.channel_message_counts.items() if v} != counts:
            problems.append(Problem("bad-summary", at, "per-channel counts disagree"))
    for cid, channel in summary.channels.items():
        if result.channels.get(cid, channel) != channel:
            problems.append(Problem("bad-summary", at, f"channel {cid} differs from the data's"))
    return problems


# --- recover -----------------------------------------------------------------------------


def recover(
    in_path: str | Path,
    out_path: str | Path,
    *,
    overwrite: bool = False,
    chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
) -> RecoveryReport:
    """Write a complete, valid log at ``out_path`` from what ``in_path`` still holds.

    Never writes to ``in_path``: raises RecoveryError when ``out_path`` is the input (or, unless
    ``overwrite``, when it exists). The output appears only once complete (written beside it,
    then renamed). Raises NotMcapError / NotMissionLogError when there is no mission to save.
    """
    in_path, out_path = Path(in_path), Path(out_path)
    _check_paths(in_path, out_path, overwrite)
    buf = _map_file(in_path)
    try:
        if not mscan.has_magic(buf):
            raise NotMcapError(in_path)
        plan = _salvage(in_path, buf)
    finally:
        if isinstance(buf, mmap.mmap):
            buf.close()
    _write_recovered(out_path, plan, chunk_size_bytes)
    kept = plan.messages
    last_ns = max((m[LOG_NS] for m in kept), default=None)
    topics: dict[str, int] = {}
    for m in kept:
        topic = plan.channels[m[CHANNEL_ID]].topic
        topics[topic] = topics.get(topic, 0) + 1
    return RecoveryReport(
        input=str(in_path),
        output=str(out_path),
        messages_kept=len(kept),
        messages_salvaged=plan.salvaged,
        last_good_t_s=None if last_ns is None else last_ns / NS_PER_S,
        topics=topics,
        dropped=tuple(plan.dropped),
        warnings=tuple(plan.warnings),
    )


@dataclass
class _Salvage:
    metadata: list[Metadata]
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    messages: list[RawMessage]
    salvaged: int = 0
    dropped: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _check_paths(in_path: Path, out_path: Path, overwrite: bool) -> None:
    if not in_path.exists():
        raise LogNotFoundError(in_path)
    same = out_path.resolve() == in_path.resolve()
    if not same and out_path.exists():
        with contextlib.suppress(OSError):
            same = os.path.samefile(in_path, out_path)
    if same:
        raise RecoveryError(
            out_path, "is the input log; recover writes a new file, never the input"
        )
    if out_path.exists() and not overwrite:
        raise RecoveryError(out_path, "exists; choose another output (or --force to replace it)")
    if not out_path.parent.is_dir():
        raise RecoveryError(out_path, "its directory does not exist")


def _salvage(path: Path, buf: bytes | mmap.mmap) -> _Salvage:
    result = mscan.scan(buf)
    mission = _mission_metadata(path, result)
    config_from_json(mission.metadata.get(MISSION_METADATA_KEY, ""), path)
    plan = _Salvage(
        metadata=[m for _, m in result.metadata],
        schemas=dict(result.schemas),
        channels=dict(result.channels),
        messages=list(result.loose_messages),
    )
    summary = mscan.read_summary(buf) if result.footer is not None else None
    if isinstance(summary, mscan.SummaryInfo):
        # the summary passed its CRC; data-section records are only covered by the DataEnd CRC
        plan.schemas.update(summary.schemas)
        plan.channels.update(summary.channels)
    for chunk in result.chunks:
        _take_chunk(buf, chunk, result, plan)
    if result.partial_chunk is not None:
        _take_partial_chunk(buf, result.partial_chunk, plan)
    partial_at = None if result.partial_chunk is None else result.partial_chunk.offset
    for problem in result.problems:
        if problem.offset is None or problem.offset == partial_at:
            continue
        if problem.kind == "truncated":
            tail = result.size - problem.offset
            plan.dropped.append(
                f"the last {tail} bytes (from byte {problem.offset}): {problem.detail}"
            )
        elif problem.kind == "bad-crc" and problem.offset == result.data_end_offset:
            plan.warnings.append(
                f"{problem}: records outside chunks (mission metadata, schemas, channels) may "
                "be damaged; messages were kept only from chunks that pass their own CRC"
            )
        elif problem.kind in ("malformed", "bad-crc"):
            plan.dropped.append(str(problem))
    _drop_orphans(plan)
    return plan


def _take_chunk(
    buf: bytes | mmap.mmap, chunk: ChunkRef, result: mscan.ScanResult, plan: _Salvage
) -> None:
    try:
        content = mscan.parse_chunk_records(mscan.decompress_chunk(buf, chunk), chunk.offset)
    except ChunkError as exc:
        indexed = result.message_indexes.get(chunk.offset)
        lost = f", {sum(indexed.values())} messages by its index" if indexed else ""
        plan.dropped.append(f"chunk at byte {chunk.offset}: {exc.problem.detail}{lost}")
        return
    _add_content(plan, content)
    plan.messages.extend(content.messages)


def _take_partial_chunk(buf: bytes | mmap.mmap, chunk: ChunkRef, plan: _Salvage) -> None:
    raw = mscan.salvage_partial_chunk(buf, chunk)
    content = mscan.parse_chunk_records(raw, chunk.offset, partial=True)
    _add_content(plan, content)
    decoders = {
        cid: _make_channel(ch, plan.schemas.get(ch.schema_id)) for cid, ch in plan.channels.items()
    }
    kept = 0
    for m in content.messages:
        channel = decoders.get(m[CHANNEL_ID])
        if channel is None or channel.decode is None:
            continue
        try:
            channel.decode(m[DATA])
        except MessageDecodeError:
            break  # bytes past this point are not to be trusted
        plan.messages.append(m)
        kept += 1
    plan.salvaged += kept
    stored = chunk.available
    plan.dropped.append(
        f"chunk cut short at byte {chunk.offset} ({stored} of {chunk.data_length} bytes "
        f"stored): kept its first {kept} whole messages, not CRC-checked; dropped the rest"
    )


def _add_content(plan: _Salvage, content: mscan.ChunkContent) -> None:
    for schema in content.schemas:
        plan.schemas.setdefault(schema.id, schema)
    for channel in content.channels:
        plan.channels.setdefault(channel.id, channel)


def _drop_orphans(plan: _Salvage) -> None:
    known = [m for m in plan.messages if m[CHANNEL_ID] in plan.channels]
    if len(known) != len(plan.messages):
        plan.dropped.append(
            f"{len(plan.messages) - len(known)} messages on channels with no Channel record"
        )
        plan.messages = known
    for cid, channel in list(plan.channels.items()):
        if channel.schema_id != 0 and channel.schema_id not in plan.schemas:
            plan.dropped.append(f"channel {channel.topic}: its schema record is lost")
            del plan.channels[cid]
            plan.messages = [m for m in plan.messages if m[CHANNEL_ID] != cid]


def _write_recovered(out_path: Path, plan: _Salvage, chunk_size_bytes: int) -> None:
    fd, tmp_name = tempfile.mkstemp(prefix=f".{out_path.name}.", dir=out_path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        writer = McapFileWriter(
            tmp,
            chunk_size_bytes=chunk_size_bytes,
            chunk_span_ns=round(DEFAULT_CHUNK_SPAN_S * NS_PER_S),
            library=f"{LIBRARY} (recovered)",
        )
        try:
            for record in plan.metadata:
                writer.add_metadata(record.name, dict(record.metadata))
            schema_ids = {
                sid: writer.add_schema(s.name, s.encoding, s.data)
                for sid, s in sorted(plan.schemas.items())
            }
            channel_ids = {
                cid: writer.add_channel(
                    c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), dict(c.metadata)
                )
                for cid, c in sorted(plan.channels.items())
            }
            # sorted by log time (stable: ties keep file order), so chunks come out in order
            for channel_id, sequence, log_ns, publish_ns, data in sorted(
                plan.messages, key=lambda m: m[LOG_NS]
            ):
                writer.add_message(channel_ids[channel_id], log_ns, data, publish_ns, sequence)
        finally:
            writer.close()
        os.replace(tmp, out_path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
