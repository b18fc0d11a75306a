"""Inspecting and recovering mission logs, complete, cut short or damaged.

- :func:`inspect`: what a log holds (counts, time span, scenario, planner) and its status, the
  one field that says complete, cut short (when and why, :func:`end_status`) or damaged
  (:func:`log_status`).
- :func:`recover`: a new, complete log with every message of every chunk that passes its own
  CRC, wherever the walk of :mod:`sat_replay.log.scan` finds it (after damaged indexes, garbage,
  a lost summary or footer), the whole messages of the chunk a cut-short file ends in
  (streaming decompression of its stored prefix; they cannot be CRC-checked, so each must
  decode to be kept) and the metadata records. Chunks that fail their CRC are dropped whole:
  which of their bytes are wrong cannot be known. A chunk stored twice gives its messages once.

The checks themselves are :mod:`sat_replay.log.doctor`.
"""

from __future__ import annotations

import math
import mmap
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, Metadata, Schema

from sat_replay import outputs
from sat_replay.log.chunks import (
    ChunkContent,
    ChunkError,
    ChunkRef,
    chunk_readings,
    decompress_chunk,
    parse_chunk_records,
    salvage_partial_chunk,
)
from sat_replay.log.config_json import MISSION_METADATA_KEY, MISSION_METADATA_NAME, config_from_json
from sat_replay.log.decode import MessageDecodeError
from sat_replay.log.doctor import DoctorReport, doctor, mission_metadata, structure
from sat_replay.log.encode import NS_PER_S
from sat_replay.log.errors import LogNotFoundError, NotMcapError, RecoveryError
from sat_replay.log.mcapfile import McapFileWriter
from sat_replay.log.reader import MissionReader, _make_channel, _map_file
from sat_replay.log.records import CHANNEL_ID, DATA, LOG_NS, Buffer, Problem, RawMessage
from sat_replay.log.scan import ScanResult, looks_like_mcap, scan
from sat_replay.log.summary import SummaryInfo, read_summary
from sat_replay.log.writer import DEFAULT_CHUNK_SIZE_BYTES, DEFAULT_CHUNK_SPAN_S, LIBRARY
from sat_replay.types import MissionConfig, MissionEnd

__all__ = ["DoctorReport", "LogInfo", "RecoveryReport", "doctor", "inspect", "recover"]

COMPLETE = "complete"
CUT_SHORT = "cut short"
_CUT_SHORT_KINDS = frozenset({"missing-summary", "truncated"})


@dataclass(frozen=True)
class LogInfo:
    """What :func:`inspect` reports (times in s of mission time).

    ``complete``: the log is whole and undamaged and its mission ran its planned duration.
    Otherwise ``status`` says why; a log cut short was cut at ``cut_short_at_s`` of
    ``planned_duration_s``, for ``cut_reason`` (see :func:`end_status`); ``has_summary`` tells
    a log finished after a stop from one whose recorder died first.
    """

    path: str
    messages: int
    duration_s: float
    start_s: float | None
    end_s: float | None
    topics: dict[str, int]
    scenario: str | None
    planner: dict[str, str] | None
    status: str
    """:func:`log_status`: "complete", or what keeps the log from being complete."""
    problems: tuple[str, ...] = ()
    has_summary: bool = True
    planned_duration_s: float | None = None
    cut_short_at_s: float | None = None
    cut_reason: str = ""

    @property
    def healthy(self) -> bool:
        """Whole and undamaged (``sat-replay doctor`` finds it healthy), run to its end or not."""
        return self.status in (COMPLETE, CUT_SHORT)

    @property
    def complete(self) -> bool:
        """Whole, undamaged (``sat-replay doctor`` finds it healthy) and run to its end."""
        return self.status == COMPLETE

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
    """Counts, time span, scenario, planner and status of a mission log (complete or not)."""
    with MissionReader(path) as reader:
        summary = reader.summary
        config = reader.config
        mission_end = reader.mission_end
    end = end_status(summary.complete, summary.end_s, config, mission_end)
    buf = _map_file(Path(path))
    try:
        report = structure(Path(path), buf)
    finally:
        if isinstance(buf, mmap.mmap):
            buf.close()
    return LogInfo(
        path=str(path),
        messages=summary.messages,
        duration_s=summary.duration_s,
        start_s=summary.start_s,
        end_s=summary.end_s,
        topics=summary.topics,
        scenario=config.scenario,
        planner={"name": config.planner, "version": config.planner_version},
        status=log_status(report, end),
        problems=tuple(str(p) for p in report.problems),
        has_summary=summary.complete,
        planned_duration_s=config.duration_s,
        cut_short_at_s=end.cut_short_at_s,
        cut_reason=end.cut_reason,
    )


def log_status(report: DoctorReport, end: EndStatus) -> str:
    """A log's status in a few words: "complete" exactly when its structure is healthy and its
    mission ran its course, "cut short" when healthy but stopped early."""
    if report.healthy and report.complete:
        return COMPLETE if end.complete else CUT_SHORT
    if all(p.kind in _CUT_SHORT_KINDS for p in report.problems):
        return "incomplete (no summary: cut short?)"
    count = len(report.problems)
    return f"damaged ({count} problem{'s' * (count != 1)}; `sat-replay recover` saves the rest)"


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
    then renamed; see :mod:`sat_replay.outputs`). Raises NotMcapError / NotMissionLogError /
    RecoveryError when there is no mission to save.
    """
    in_path, out_path = Path(in_path), Path(out_path)
    _check_paths(in_path, out_path, overwrite)
    buf = _map_file(in_path)
    try:
        if not looks_like_mcap(buf):
            raise NotMcapError(in_path)
        plan = _salvage(in_path, buf)
    finally:
        if isinstance(buf, mmap.mmap):
            buf.close()
    with outputs.atomic_output(out_path, [in_path], "recovered log") as partial:
        _write_recovered(partial, plan, chunk_size_bytes)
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
    metadata: list[Metadata] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[RawMessage] = field(default_factory=list)
    salvaged: int = 0
    dropped: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    rejected: dict[int, str] = field(default_factory=dict)
    """Chunks that passed their CRC but whose records do not parse: offset -> why."""


def _check_paths(in_path: Path, out_path: Path, overwrite: bool) -> None:
    if not in_path.exists():
        raise LogNotFoundError(in_path)
    same = out_path.resolve() == in_path.resolve()
    if not same and out_path.exists():
        try:
            same = os.path.samefile(in_path, out_path)
        except OSError:
            same = False
    if same:
        raise RecoveryError(
            out_path, "is the input log; recover writes a new file, never the input"
        )
    if out_path.exists() and not overwrite:
        raise RecoveryError(out_path, "exists; choose another output (or --force to replace it)")
    if not out_path.parent.is_dir():
        raise RecoveryError(out_path, "its directory does not exist")
    outputs.check_output(out_path, [in_path], "recovered log")


def _salvage(path: Path, buf: Buffer) -> _Salvage:
    plan = _Salvage()

    def take(chunk: ChunkRef, raw: bytes) -> None:
        try:
            content = parse_chunk_records(raw, chunk.offset)
        except ChunkError as exc:
            plan.rejected[chunk.offset] = exc.problem.detail
            return
        _add_content(plan, content)
        plan.messages.extend(content.messages)

    summary = read_summary(buf)
    result = scan(buf, on_chunk=take)
    if not isinstance(summary, SummaryInfo) and result.footer_offset is not None:
        summary = read_summary(buf, result.footer_offset)
    mission = mission_metadata(path, buf, result, summary)
    if isinstance(mission, Problem):
        raise RecoveryError(path, f"{mission}: without the mission's configuration, no log")
    config_from_json(mission.record.metadata.get(MISSION_METADATA_KEY, ""), path)
    plan.metadata = [m for at, m in result.metadata if at != mission.offset]
    if not any(m.name == MISSION_METADATA_NAME for m in plan.metadata):
        plan.metadata.insert(0, mission.record)
    for schema_id, schema in result.schemas.items():
        plan.schemas.setdefault(schema_id, schema)
    for channel_id, channel in result.channels.items():
        plan.channels.setdefault(channel_id, channel)
    if isinstance(summary, SummaryInfo):
        # the summary passed its CRC; data-section records are only covered by the DataEnd CRC
        plan.schemas.update(summary.schemas)
        plan.channels.update(summary.channels)
        _take_indexed_chunks(buf, summary, result, take)
    elif result.footer_offset is not None:
        plan.dropped.append(f"the summary ({summary}): rebuilt from the data")
    if result.partial_chunk is not None:
        _take_partial_chunk(buf, result.partial_chunk, plan)
    _take_loose_messages(result, plan)
    _report(result, plan)
    plan.messages = list(dict.fromkeys(plan.messages))  # a chunk stored twice counts once
    _drop_orphans(plan)
    return plan


def _take_indexed_chunks(buf: Buffer, summary: SummaryInfo, result: ScanResult, take: Any) -> None:
    """Chunks the summary's indexes point to that the walk did not reach as whole chunks."""
    seen = {c.offset for c in result.chunks} | {c.offset for c in result.bad_chunks}
    for index in summary.chunk_indexes:
        offset = index.chunk_start_offset
        if offset in seen:
            continue
        seen.add(offset)
        for ref in chunk_readings(buf, offset, any_opcode=True):
            try:
                raw = decompress_chunk(buf, ref)
            except ChunkError:
                continue
            take(ref, raw)
            result.chunks.append(ref)
            break


def _take_partial_chunk(buf: Buffer, chunk: ChunkRef, plan: _Salvage) -> None:
    raw = salvage_partial_chunk(buf, chunk)
    content = parse_chunk_records(raw, chunk.offset, partial=True)
    _add_content(plan, content)
    kept = _decoding_prefix(plan, content.messages)
    plan.messages.extend(kept)
    plan.salvaged += len(kept)
    stored = chunk.available
    plan.dropped.append(
        f"chunk cut short at byte {chunk.offset} ({stored} of {chunk.data_length} bytes "
        f"stored): kept its first {len(kept)} whole messages, not CRC-checked; dropped the rest"
    )


def _take_loose_messages(result: ScanResult, plan: _Salvage) -> None:
    """Messages outside chunks (this project's writers write none): kept only when the data
    section passes its CRC, the one check that covers them."""
    loose = result.loose_messages
    if not loose:
        return
    if result.data_section_crc_ok:
        plan.messages.extend(loose)
    else:
        plan.dropped.append(f"{len(loose)} messages outside chunks: no CRC vouches for them")


def _decoding_prefix(plan: _Salvage, messages: list[RawMessage]) -> list[RawMessage]:
    """The messages up to the first that does not decode on its channel (bytes past it are
    not to be trusted); messages of channels with no decoder are passed over."""
    decoders = {
        cid: _make_channel(ch, plan.schemas.get(ch.schema_id)) for cid, ch in plan.channels.items()
    }
    kept = []
    for m in messages:
        channel = decoders.get(m[CHANNEL_ID])
        if channel is None or channel.decode is None:
            continue
        try:
            channel.decode(m[DATA])
        except MessageDecodeError:
            break
        kept.append(m)
    return kept


def _report(result: ScanResult, plan: _Salvage) -> None:
    """One line per part of the input dropped, one warning per damage that remains."""
    bad = {c.offset: c for c in result.bad_chunks}
    partial_at = None if result.partial_chunk is None else result.partial_chunk.offset
    for problem in result.problems:
        if problem.offset is None or problem.offset == partial_at:
            continue
        if problem.offset in bad and problem.kind == "bad-crc":
            count = result.indexed_count(bad[problem.offset])
            lost = "" if count is None else f", {count} messages by its index"
            plan.dropped.append(f"chunk at byte {problem.offset}: {problem.detail}{lost}")
        elif problem.kind == "truncated":
            tail = result.size - problem.offset
            plan.dropped.append(
                f"the last {tail} bytes (from byte {problem.offset}): {problem.detail}"
            )
        elif problem.kind == "bad-crc" and problem.offset == result.data_end_offset:
            plan.warnings.append(
                f"{problem}: records outside chunks (mission metadata, schemas, channels) may "
                "be damaged; messages were kept only from chunks that pass their own CRC"
            )
        elif problem.kind != "missing-summary":
            plan.dropped.append(str(problem))
    for offset, why in plan.rejected.items():
        plan.dropped.append(f"chunk at byte {offset}: {why}")


def _add_content(plan: _Salvage, content: ChunkContent) -> None:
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


def _write_recovered(path: Path, plan: _Salvage, chunk_size_bytes: int) -> None:
    writer = McapFileWriter(
        path,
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
