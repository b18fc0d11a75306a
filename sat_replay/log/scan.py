"""A front-to-back walk over any MCAP file (complete, cut short or damaged), record by record.

The walk reads each record where the previous one ends, and trusts nothing it has not checked:
a record must be whole and parse (:func:`sat_replay.log.records.record_at`); a chunk must pass
its own CRC (when ``verify_chunks``). Where the bytes are no record (a damaged length or opcode,
a range removed or repeated, garbage), the walk resynchronises: it searches forward for the next
offset where a record starts and checks out, and reports the bytes skipped. A chunk whose CRC
fails is dropped; when its framing does not lead to a record either, its own bytes are searched
too, so a damaged chunk never hides the chunks after it. Every whole chunk that passes its CRC is
found, whatever happened to the indexes, the summary, the footer or the records between chunks.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field

from mcap.opcode import Opcode
from mcap.records import Channel, DataEnd, Footer, Header, Metadata, Schema

from sat_replay.log.chunks import (
    ChunkError,
    ChunkRef,
    chunk_readings,
    chunk_ref_at,
    decompress_chunk,
)
from sat_replay.log.mcapfile import MAGIC
from sat_replay.log.records import (
    FOOTER_BYTES,
    RECORD_HEADER,
    Buffer,
    MessageIndexHead,
    Problem,
    RawMessage,
    Record,
    crc32,
    has_magic,
    known_opcode,
    opcode_name,
    record_at,
)

ChunkSink = Callable[[ChunkRef, bytes], None]
"""Called with each chunk that passes its CRC and its uncompressed records."""


@dataclass
class ScanResult:
    """Everything a front-to-back walk found."""

    size: int
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    definition_offsets: dict[tuple[int, int], int] = field(default_factory=dict)
    """(opcode, id) -> offset of the data section's Schema and Channel records."""
    metadata: list[tuple[int, Metadata]] = field(default_factory=list)
    chunks: list[ChunkRef] = field(default_factory=list)
    """Whole chunks, in file order (each passed its CRC when the walk verified chunks)."""
    bad_chunks: list[ChunkRef] = field(default_factory=list)
    """Chunks whose framing holds but whose records fail their CRC or do not decompress."""
    partial_chunk: ChunkRef | None = None
    loose_messages: list[RawMessage] = field(default_factory=list)
    message_indexes: dict[int, dict[int, tuple[int, int]]] = field(default_factory=dict)
    """chunk offset -> {channel id: (offset, entries)} of the MessageIndex records after it."""
    damaged_indexes: set[int] = field(default_factory=set)
    """Chunks (offsets) among whose message indexes the walk met damage or the file's end."""
    data_end_offset: int | None = None
    data_section_crc_ok: bool | None = None
    """None when there is no DataEnd, or it holds no CRC."""
    footer: Footer | None = None
    footer_offset: int | None = None
    trailing_magic: bool = False
    stopped_at: int = 0
    """Offset just past the last record read whole."""
    problems: list[Problem] = field(default_factory=list)
    summary_problems: list[Problem] = field(default_factory=list)
    """Damage met in the summary section (the summary's own check says more)."""

    def indexed_count(self, chunk: ChunkRef) -> int | None:
        """Messages of a chunk by the message indexes after it (None without any)."""
        indexes = self.message_indexes.get(chunk.offset)
        return None if not indexes else sum(n for _, n in indexes.values())


_HEADER_SEARCH_BYTES = 64


def looks_like_mcap(buf: Buffer) -> bool:
    """Starts with MCAP magic, or has a Header record within its first bytes (the magic
    damaged, or bytes at the very start lost or repeated)."""
    if has_magic(buf):
        return True
    for offset in range(min(len(buf), _HEADER_SEARCH_BYTES)):
        header = record_at(buf, offset, strict=True)
        if header is not None and header.opcode == Opcode.HEADER:
            return True
    return False


def scan(
    buf: Buffer, *, verify_chunks: bool = True, on_chunk: ChunkSink | None = None
) -> ScanResult:
    """Walk every record from the front (see the module docstring). ``verify_chunks``:
    decompress and CRC-check every chunk (and hand each good one to ``on_chunk``); without it
    a chunk is taken by its framing alone."""
    size = len(buf)
    result = ScanResult(size=size, stopped_at=min(size, len(MAGIC)))
    if not has_magic(buf):
        result.problems.append(Problem("bad-magic", 0, "the file does not start with MCAP magic"))
        if not looks_like_mcap(buf):
            return result
    _Walk(buf, result, verify_chunks, on_chunk).run()
    damaged_footer = any(p.kind == "bad-footer" for p in result.problems)
    if result.footer is None and not damaged_footer:
        where = "DataEnd, summary or footer" if result.data_end_offset is None else "a footer"
        result.problems.append(
            Problem("missing-summary", None, f"no summary: the file ends without {where}")
        )
    return result


_DATA, _SUMMARY, _TRAILING = "data", "summary", "trailing"


class _Walk:
    def __init__(
        self, buf: Buffer, result: ScanResult, verify: bool, on_chunk: ChunkSink | None
    ) -> None:
        self.buf = buf
        self.size = len(buf)
        self.result = result
        self.verify = verify
        self.on_chunk = on_chunk
        self.section = _DATA
        self.floor = len(MAGIC)
        """Where a search for the next record starts: past a chunk that passed its CRC, else
        inside the last record's body (a damaged length may have swallowed a record)."""
        self.last: Record | ChunkRef | None = None
        self.last_chunk: int | None = None
        self.damaged_chunk: str | None = None
        self.pattern = _candidates_pattern(self.size)

    # --- the walk -------------------------------------------------------------------------

    def run(self) -> None:
        pos = len(MAGIC)
        while pos < self.size:
            after = self._step(pos)
            if after is not None:
                pos = self.result.stopped_at = after
                continue
            found = self._resync(pos)
            if found is None:
                self._note_tail(pos)
                return
            self._note_skipped(pos, found)
            pos = self.floor = found

    def _step(self, pos: int) -> int | None:
        """Read the record at ``pos``: the offset after it, or None when there is none."""
        if self.size - pos < 9:
            return None
        opcode, _ = RECORD_HEADER.unpack_from(self.buf, pos)
        if opcode == Opcode.CHUNK:
            return self._chunk(pos, any_opcode=False)
        # the summary is read, and CRC-checked, by sat_replay.log.summary; its schemas and
        # channels are kept here too, for when those of the data section are damaged
        summary = self.section == _SUMMARY
        definition = opcode in (Opcode.SCHEMA, Opcode.CHANNEL)
        record = record_at(self.buf, pos, parse=definition or not summary)
        if record is None:
            # a chunk whose opcode byte is damaged still passes its CRC
            return self._chunk(pos, any_opcode=True) if self.verify else None
        if self.section == _DATA:
            self._note_data_record(record)
        elif summary and record.opcode == Opcode.FOOTER:
            return self._note_footer(record)
        elif summary and opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            known = self.result.schemas if opcode == Opcode.SCHEMA else self.result.channels
            known.setdefault(record.value.id, record.value)
        if record.opcode != Opcode.MESSAGE_INDEX:
            self.last_chunk = None
        elif self.last_chunk is not None:
            head: MessageIndexHead = record.value
            indexes = self.result.message_indexes.setdefault(self.last_chunk, {})
            indexes[head.channel_id] = (record.offset, head.entries)
        self.last = record
        self.floor = record.offset + 9
        return record.end

    def _chunk(self, pos: int, *, any_opcode: bool) -> int | None:
        readings = chunk_readings(self.buf, pos, any_opcode=any_opcode)
        if not readings:
            return None
        if not self.verify:
            return self._accept_chunk(readings[0], None) if len(readings) == 1 else None
        error: ChunkError | None = None
        for ref in readings:
            try:
                raw = decompress_chunk(self.buf, ref)
            except ChunkError as exc:
                error = error or exc
                continue
            if any_opcode or len(readings) > 1:
                what = "opcode" if any_opcode else "length fields disagree"
                self.result.problems.append(
                    Problem("malformed", pos, f"chunk header damaged ({what}); its records pass")
                )
            return self._accept_chunk(ref, raw)
        assert error is not None
        ref = readings[0]
        if any_opcode:
            return None
        if len(readings) == 1 and _starts_record(self.buf, ref.end):
            # the framing holds (a record follows): only the chunk's records are damaged
            self.result.bad_chunks.append(ref)
            self.result.problems.append(error.problem)
            self.last, self.last_chunk, self.floor = ref, ref.offset, ref.data_offset
            return ref.end
        # the framing leads nowhere: the chunk's own bytes may hide the records that follow
        self.damaged_chunk = error.problem.detail
        self.floor = ref.data_offset
        return None

    def _accept_chunk(self, ref: ChunkRef, raw: bytes | None) -> int:
        self.result.chunks.append(ref)
        if raw is not None and self.on_chunk is not None:
            self.on_chunk(ref, raw)
        self.last, self.last_chunk, self.floor = ref, ref.offset, ref.end
        return ref.end

    def _resync(self, bad: int) -> int | None:
        """The first offset from ``self.floor`` (other than ``bad``) where a record starts."""
        at = self.floor
        while True:
            match = self.pattern.search(self.buf, at)
            if match is None:
                return None
            found = match.start()
            if found != bad and _starts_record(self.buf, found):
                return found
            at = found + 1

    # --- what the records say -------------------------------------------------------------

    def _note_data_record(self, record: Record) -> None:
        result = self.result
        value = record.value
        if record.opcode == Opcode.HEADER:
            if result.header is None:
                result.header = value
            else:
                result.problems.append(Problem("malformed", record.offset, "a second Header"))
        elif record.opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            known: dict = result.schemas if record.opcode == Opcode.SCHEMA else result.channels
            first = known.setdefault(value.id, value)
            result.definition_offsets.setdefault((record.opcode, value.id), record.offset)
            if first != value:
                result.problems.append(
                    Problem(
                        "malformed",
                        record.offset,
                        f"{opcode_name(record.opcode)} {value.id} differs from an earlier one",
                    )
                )
        elif record.opcode == Opcode.METADATA:
            result.metadata.append((record.offset, value))
        elif record.opcode == Opcode.MESSAGE:
            result.loose_messages.append(value)
        elif record.opcode == Opcode.DATA_END:
            self._note_data_end(record.offset, value)
        elif record.opcode == Opcode.FOOTER:
            result.problems.append(Problem("malformed", record.offset, "a footer before DataEnd"))

    def _note_data_end(self, offset: int, record: DataEnd) -> None:
        self.result.data_end_offset = offset
        self.section = _SUMMARY
        if record.data_section_crc == 0:
            return
        ok = crc32(self.buf, 0, offset) == record.data_section_crc
        self.result.data_section_crc_ok = ok
        if not ok:
            self.result.problems.append(
                Problem("bad-crc", offset, "the data section fails its CRC (DataEnd record)")
            )

    def _note_footer(self, record: Record) -> int:
        result = self.result
        end = record.end
        result.footer, result.footer_offset = record.value, record.offset
        self.last, self.floor = record, end
        self.section = _TRAILING
        result.trailing_magic = bytes(self.buf[end : end + len(MAGIC)]) == MAGIC
        if not result.trailing_magic:
            result.problems.append(
                Problem("bad-magic", end, "the footer is not followed by MCAP magic")
            )
            return end if self.size - end > len(MAGIC) else self.size
        if end + len(MAGIC) != self.size:
            result.problems.append(
                Problem(
                    "malformed",
                    end + len(MAGIC),
                    f"{self.size - end - len(MAGIC)} bytes after the final magic",
                )
            )
        self.floor = end + len(MAGIC)
        if bytes(self.buf[self.floor : self.floor + len(MAGIC)]) == MAGIC:  # a file appended
            self.floor += len(MAGIC)
        return self.floor

    def _note_skipped(self, pos: int, found: int) -> None:
        if self.last_chunk is not None:
            self.result.damaged_indexes.add(self.last_chunk)
        what, kind = self._what_is_at(pos)
        if found > pos:
            detail = f"{what}: {found - pos} bytes skipped up to the next record at byte {found}"
            problem = Problem(kind, pos, detail)
        else:
            last = self.last  # found < pos: the search started inside the last record
            if isinstance(last, ChunkRef):
                name = "Chunk"
            else:
                name = "last" if last is None else opcode_name(last.opcode)
            if name == "MessageIndex":
                kind = "bad-index"
            problem = Problem(
                kind,
                found if last is None else last.offset,
                f"the {name} record runs {pos - found} bytes into the next record (at byte "
                f"{found}): its length or its bytes are damaged",
            )
        self._problems().append(problem)

    def _what_is_at(self, pos: int) -> tuple[str, str]:
        """A description of the bytes at ``pos`` that are no record, and the problem's kind."""
        kind = "bad-summary" if self.section == _SUMMARY else "malformed"
        if self.damaged_chunk is not None:
            detail, self.damaged_chunk = self.damaged_chunk, None
            return f"a damaged Chunk record ({detail})", kind
        if self.size - pos < 9:
            return "bytes that are no record", kind
        opcode, _ = RECORD_HEADER.unpack_from(self.buf, pos)
        if not known_opcode(opcode):
            return "bytes that are no record", kind
        what = f"a damaged {opcode_name(opcode)} record"
        if opcode == Opcode.MESSAGE_INDEX:
            after = (
                "" if self.last_chunk is None else f" (after the chunk at byte {self.last_chunk})"
            )
            return what + after, "bad-index"
        if opcode == Opcode.FOOTER:
            return what, "bad-footer"
        return what, kind

    def _note_tail(self, pos: int) -> None:
        """The bytes from ``pos`` to the end hold no record and none follows."""
        if self.last_chunk is not None:  # its indexes were being read: some are cut off
            self.result.damaged_indexes.add(self.last_chunk)
        left = self.size - pos
        problems = self._problems()
        if left < 9:
            problems.append(Problem("truncated", pos, "the file ends inside a record header"))
            return
        opcode, length = RECORD_HEADER.unpack_from(self.buf, pos)
        footer_place = left == FOOTER_BYTES + len(MAGIC) and bytes(self.buf[-len(MAGIC) :]) == MAGIC
        if footer_place and self.section != _DATA:
            self._problems("bad-footer").append(
                Problem("bad-footer", pos, "the footer record is damaged")
            )
            return
        if opcode == Opcode.CHUNK:
            ref = chunk_ref_at(self.buf, pos, allow_partial=True)
            if isinstance(ref, ChunkRef) and not ref.complete:
                self.result.partial_chunk = ref
        if known_opcode(opcode) and pos + 9 + length > self.size:
            what = f"{opcode_name(opcode)} record (declares {9 + length} bytes, {left} left)"
            problems.append(Problem("truncated", pos, f"the file ends inside {what}"))
            return
        what, kind = self._what_is_at(pos)
        problems.append(Problem(kind, pos, f"{what}; the last {left} bytes hold no record"))

    def _problems(self, kind: str = "") -> list[Problem]:
        if self.section == _SUMMARY and kind != "bad-footer":
            return self.result.summary_problems
        return self.result.problems


def _starts_record(buf: Buffer, pos: int) -> bool:
    """Whether a record starts at ``pos``: the end of the file, a record that parses exactly,
    or a chunk whose header agrees with itself (cut short by the end of the file or not)."""
    if pos == len(buf):
        return True
    if record_at(buf, pos, strict=True) is not None:
        return True
    return isinstance(chunk_ref_at(buf, pos, allow_partial=True), ChunkRef)


def _candidates_pattern(size: int) -> re.Pattern[bytes]:
    """Where a record can start in a file of ``size`` bytes: an opcode the search takes (not
    Message: a length and 22 bytes of anything), then a length below 256^k >= ``size`` (its
    high bytes zero). Each match is then checked in full (:func:`_starts_record`)."""
    length_bytes = min(8, max(1, (size.bit_length() + 7) // 8))
    zeros = b"\x00" * (8 - length_bytes)
    return re.compile(rb"[\x01-\x04\x06-\x0f][\x00-\xff]{%d}" % length_bytes + re.escape(zeros))
