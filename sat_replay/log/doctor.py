"""Checking a mission log: healthy, or damaged saying what and where, one line per damage.

:func:`doctor` runs every check: the walk of :mod:`sat_replay.log.scan` (magic, record framing,
chunk CRCs, the data-section CRC, the footer and final magic), each chunk's message indexes
against its records, the summary (its CRC, then against the data), the mission metadata, and a
decode of every message. :func:`structure` is the same without the message decode, with a
quick path when the data-section and summary CRCs vouch for every byte: what ``info`` calls
"complete" is exactly a log these checks find healthy.
"""

from __future__ import annotations

import mmap
from dataclasses import dataclass, field
from pathlib import Path

from mcap.opcode import Opcode
from mcap.records import Channel, Metadata, Schema

from sat_replay.log.chunks import ChunkError, ChunkRef, message_offsets, parse_chunk_records
from sat_replay.log.config_json import (
    MISSION_METADATA_KEY,
    MISSION_METADATA_NAME,
    config_from_json,
)
from sat_replay.log.decode import MessageDecodeError
from sat_replay.log.errors import MissionConfigFormatError, NotMcapError, NotMissionLogError
from sat_replay.log.mcapfile import MAGIC
from sat_replay.log.reader import _Channel, _make_channel, _map_file
from sat_replay.log.records import (
    FOOTER_BYTES,
    RECORD_HEADER,
    Buffer,
    Problem,
    RawMessage,
    crc32,
    message_index_entries,
)
from sat_replay.log.scan import ScanResult, looks_like_mcap, scan
from sat_replay.log.summary import SummaryInfo, read_metadata_at, read_summary
from sat_replay.log.writer import LIBRARY

_MAX_DECODE_PROBLEMS = 20
_DATA_END_BYTES = 9 + 4
_FOOTER_TAIL = FOOTER_BYTES + len(MAGIC)
_OUR_LIBRARY = LIBRARY.split("/")[0]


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


def doctor(path: str | Path) -> DoctorReport:
    """Check a log completely. Raises LogNotFoundError, NotMcapError or NotMissionLogError
    (exit code 2) when the file is not a mission log at all; otherwise reports."""
    path = Path(path)
    buf = _map_file(path)
    try:
        return _Check(path, buf, decode=True).run()
    finally:
        if isinstance(buf, mmap.mmap):
            buf.close()


def structure(path: Path, buf: Buffer) -> DoctorReport:
    """:func:`doctor` without the decode of every message (``messages_checked`` 0): what can
    be wrong with the bytes. Takes a few milliseconds when the data-section and summary CRCs
    hold (they cover every byte); otherwise walks the file."""
    if _crcs_vouch(buf):
        return DoctorReport(str(path), (), 0, True)
    return _Check(path, buf, decode=False).run()


def _crcs_vouch(buf: Buffer) -> bool:
    """Whether the summary passes its CRC, points to whole chunks, and the DataEnd record just
    before it holds a data-section CRC that the bytes pass: then no byte has changed since
    they were written."""
    summary = read_summary(buf)
    if not isinstance(summary, SummaryInfo) or summary.unresolved:
        return False
    data_end = summary.summary_start - _DATA_END_BYTES
    if data_end < 0:
        return False
    opcode, length = RECORD_HEADER.unpack_from(buf, data_end)
    if opcode != Opcode.DATA_END or length != 4:
        return False
    stored = int.from_bytes(buf[data_end + 9 : data_end + 13], "little")
    end = len(buf) - len(MAGIC)
    footer_crc = int.from_bytes(buf[end - 4 : end], "little")
    return stored != 0 and footer_crc != 0 and crc32(buf, 0, data_end) == stored


@dataclass
class _ChunkFacts:
    """What one good chunk holds, for the checks that come after the walk."""

    per_channel: dict[int, int]
    index_digest: dict[int, int]
    """channel -> hash of its sorted (log_ns, offset) entries, as its message index must be."""


@dataclass
class _Check:
    path: Path
    buf: Buffer
    decode: bool
    problems: list[Problem] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, _Channel] = field(default_factory=dict)
    facts: dict[int, _ChunkFacts] = field(default_factory=dict)
    pending: list[tuple[int, RawMessage]] = field(default_factory=list)
    """Messages met before their channel was known: decoded after the walk."""
    decode_problems: int = 0

    def run(self) -> DoctorReport:
        buf = self.buf
        if not looks_like_mcap(buf):
            raise NotMcapError(self.path)
        summary = read_summary(buf)
        if isinstance(summary, SummaryInfo):  # passed its CRC: its channels are good
            self.schemas.update(summary.schemas)
            for cid, channel in summary.channels.items():
                self._add_channel(channel, cid)
        self._result = result = scan(buf, on_chunk=self._chunk)
        for schema in result.schemas.values():
            self.schemas.setdefault(schema.id, schema)
        for channel in result.channels.values():
            self._add_channel(channel, channel.id)
        problems = list(result.problems)
        problems += self._metadata(result, summary)
        problems += self.problems
        problems += self._pending_messages()
        problems += self._indexes(result)
        if self.decode_problems > _MAX_DECODE_PROBLEMS:
            problems.append(
                Problem(
                    "undecodable", None, f"{self.decode_problems} messages do not decode in all"
                )
            )
        complete, summary_problems = self._summary(result, summary, not problems)
        problems += summary_problems
        problems += _missing_crcs(result)
        checked = sum(self._counts().values())
        return DoctorReport(str(self.path), tuple(problems), checked, complete)

    # --- the summary ------------------------------------------------------------------------

    def _summary(
        self, result: ScanResult, at_end: SummaryInfo | Problem, data_ok: bool
    ) -> tuple[bool, list[Problem]]:
        """Whether the file has a summary that passes its CRC, and what is wrong with it or
        with the footer (the walk reported a footer that is missing or damaged)."""
        footer, footer_at = result.footer, result.footer_offset
        if footer is None or footer_at is None:
            return False, []
        if result.data_end_offset is not None and footer.summary_start != 0:
            starts = result.data_end_offset + _DATA_END_BYTES  # the summary follows DataEnd
            if footer.summary_start != starts:
                detail = f"the footer points to byte {footer.summary_start} for the summary, "
                return False, [Problem("bad-footer", footer_at, detail + f"which is at {starts}")]
        at_footer = at_end
        if not isinstance(at_end, SummaryInfo) or footer_at != len(self.buf) - _FOOTER_TAIL:
            at_footer = read_summary(self.buf, footer_at)
        if isinstance(at_footer, Problem):
            return False, [at_footer]
        problems = list(result.summary_problems)
        problems += _definitions_differ(result, at_footer)
        if data_ok and not problems:
            problems += _disagreements(result, at_footer, self._counts())
        return True, problems

    # --- chunks ---------------------------------------------------------------------------

    def _chunk(self, chunk: ChunkRef, raw: bytes) -> None:
        try:
            content = parse_chunk_records(raw, chunk.offset)
        except ChunkError as exc:
            self.problems.append(exc.problem)
            return
        for schema in content.schemas:
            self.schemas.setdefault(schema.id, schema)
        for record in content.channels:
            self._add_channel(record, record.id)
        per_channel: dict[int, int] = {}
        for message in content.messages:
            channel_id = message[0]
            per_channel[channel_id] = per_channel.get(channel_id, 0) + 1
            if channel_id in self.channels:
                self._decode(chunk.offset, message)
            else:
                self.pending.append((chunk.offset, message))
        entries: dict[int, list[tuple[int, int]]] = {}
        for channel_id, log_ns, offset in message_offsets(raw):
            entries.setdefault(channel_id, []).append((log_ns, offset))
        digest = {cid: hash(tuple(sorted(e))) for cid, e in entries.items()}
        self.facts[chunk.offset] = _ChunkFacts(per_channel, digest)

    def _add_channel(self, channel: Channel, channel_id: int) -> None:
        if channel_id not in self.channels:
            self.channels[channel_id] = _make_channel(channel, self.schemas.get(channel.schema_id))

    def _decode(self, chunk_offset: int, message: RawMessage) -> None:
        channel = self.channels[message[0]]
        if not self.decode or channel.decode is None:
            return
        try:
            channel.decode(message[4])
        except MessageDecodeError as exc:
            self.decode_problems += 1
            if self.decode_problems <= _MAX_DECODE_PROBLEMS:
                self.problems.append(
                    Problem(
                        "undecodable",
                        chunk_offset,
                        f"message on {channel.topic} at {message[2]} ns ({exc})",
                    )
                )

    def _pending_messages(self) -> list[Problem]:
        unknown: dict[int, int] = {}
        for chunk_offset, message in self.pending:
            if message[0] in self.channels:
                self._decode(chunk_offset, message)
            elif message[0] not in unknown:
                unknown[message[0]] = chunk_offset
        return [
            Problem("malformed", at, f"messages on channel {cid}, which has no Channel record")
            for cid, at in unknown.items()
        ]

    def _indexes(self, result: ScanResult) -> list[Problem]:
        """Each chunk's message indexes against its records: one line per chunk."""
        problems = []
        for chunk in result.chunks:
            facts = self.facts.get(chunk.offset)
            indexes = result.message_indexes.get(chunk.offset)
            if facts is None or not indexes:
                continue
            wrong = []
            for channel_id in sorted(set(indexes) | set(facts.index_digest)):
                where = indexes.get(channel_id)
                if where is None:
                    if chunk.offset not in result.damaged_indexes:  # else reported there
                        wrong.append(channel_id)
                    continue
                entries = message_index_entries(self.buf, where[0])
                if hash(tuple(sorted(entries))) != facts.index_digest.get(channel_id):
                    wrong.append(channel_id)
            if wrong:
                at = min((indexes[c][0] for c in wrong if c in indexes), default=chunk.offset)
                channels = ", ".join(str(c) for c in wrong)
                problems.append(
                    Problem(
                        "bad-index",
                        at,
                        f"the message index of channel(s) {channels} disagrees with the chunk "
                        f"at byte {chunk.offset}",
                    )
                )
        return problems

    def _counts(self) -> dict[int, int]:
        counts: dict[int, int] = {}
        for facts in self.facts.values():
            for cid, n in facts.per_channel.items():
                counts[cid] = counts.get(cid, 0) + n
        return counts

    # --- metadata -------------------------------------------------------------------------

    def _metadata(self, result: ScanResult, summary: SummaryInfo | Problem) -> list[Problem]:
        """The mission configuration's record: NotMissionLogError when the file has none and
        its summary names none; a problem when it is damaged or does not parse."""
        mission = mission_metadata(self.path, self.buf, result, summary)
        if isinstance(mission, Problem):
            return [mission]
        problems = [] if mission.problem is None else [mission.problem]
        try:
            config_from_json(mission.record.metadata.get(MISSION_METADATA_KEY, ""), self.path)
        except MissionConfigFormatError as exc:
            problems.append(Problem("malformed", mission.offset, f"mission metadata: {exc.reason}"))
        return problems


@dataclass(frozen=True)
class MissionRecord:
    """The mission metadata record of a log: where it is, and what was wrong with it."""

    record: Metadata
    offset: int | None
    problem: Problem | None = None


def mission_metadata(
    path: Path, buf: Buffer, result: ScanResult, summary: SummaryInfo | Problem
) -> MissionRecord | Problem:
    """The mission metadata record the walk found, else the one the summary's index points
    to (its name restored when only that is damaged: the index, under the summary's CRC, names
    it); a Problem when that record is damaged. Raises NotMissionLogError when neither has one
    (the file is not a mission log, or was cut before its first record)."""
    for offset, record in result.metadata:
        if record.name == MISSION_METADATA_NAME:
            return MissionRecord(record, offset)
    if isinstance(summary, SummaryInfo):
        for index in summary.metadata_indexes:
            if index.name != MISSION_METADATA_NAME:
                continue
            found = read_metadata_at(buf, index)
            if isinstance(found, Problem) or MISSION_METADATA_KEY not in found.metadata:
                return Problem("malformed", index.offset, "the mission metadata record is damaged")
            if found.name == MISSION_METADATA_NAME:
                return MissionRecord(found, index.offset)
            renamed = Metadata(name=MISSION_METADATA_NAME, metadata=found.metadata)
            damage = Problem(
                "malformed", index.offset, "the mission metadata record's name is damaged"
            )
            return MissionRecord(renamed, index.offset, damage)
    where = ""
    if result.stopped_at < result.size or result.problems:
        first = result.problems[0] if result.problems else None
        where = f" ({first})" if first else ""
    raise NotMissionLogError(path, f"no {MISSION_METADATA_NAME!r} metadata record{where}")


def _disagreements(
    result: ScanResult, summary: SummaryInfo, counts: dict[int, int]
) -> list[Problem]:
    """The summary against the data (asked only when nothing else is wrong: damage elsewhere
    would make them disagree too)."""
    problems = []
    at = summary.summary_start
    indexed = sorted(c.chunk_start_offset for c in summary.chunk_indexes)
    if indexed != sorted(c.offset for c in result.chunks):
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
    return problems


def _definitions_differ(result: ScanResult, summary: SummaryInfo) -> list[Problem]:
    """The data section's Schema and Channel records against the summary's (which passed its
    CRC): one that differs is damaged."""
    problems = []
    for opcode, theirs, ours in (
        (Opcode.SCHEMA, summary.schemas, result.schemas),
        (Opcode.CHANNEL, summary.channels, result.channels),
    ):
        for record_id, record in theirs.items():
            offset = result.definition_offsets.get((opcode, record_id))
            if offset is not None and ours.get(record_id, record) != record:
                name = "Schema" if opcode == Opcode.SCHEMA else "Channel"
                detail = f"{name} {record_id} is damaged (it differs from the summary's)"
                problems.append(Problem("malformed", offset, detail))
    return problems


def _missing_crcs(result: ScanResult) -> list[Problem]:
    """A log of this project's writers always holds its data-section and summary CRCs: a zero
    one (which MCAP reads as "not computed") is a damaged field that disables a check."""
    header = result.header
    if header is None or not header.library.startswith(_OUR_LIBRARY):
        return []
    problems = []
    if result.data_end_offset is not None and result.data_section_crc_ok is None:
        problems.append(Problem("bad-crc", result.data_end_offset, "the data-section CRC is 0"))
    footer = result.footer
    if footer is not None and footer.summary_start != 0 and footer.summary_crc == 0:
        problems.append(Problem("bad-crc", result.footer_offset, "the summary CRC is 0"))
    return problems
