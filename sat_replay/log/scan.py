"""Reading MCAP structure defensively: the summary of a complete file, a record-by-record scan
of any file (complete, cut short or damaged), and chunk decoding.

Nothing here trusts a length field: every record is bounds-checked against the file before it
is parsed, and what cannot be parsed becomes a :class:`Problem` with its byte offset instead of
an exception. Record bodies are parsed with the ``mcap.records`` classes.
"""

from __future__ import annotations

import mmap
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from typing import Any, Final

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from sat_replay.log.mcapfile import MAGIC

_RECORD_HEADER = struct.Struct("<BQ")
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")
_CHUNK_FIXED = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression len
_U64 = struct.Struct("<Q")
_FOOTER_BYTES = 9 + 8 + 8 + 4
_PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, IndexError)

Buffer = bytes | mmap.mmap


def opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.replace("_", " ").title().replace(" ", "")
    except ValueError:
        return f"record of unknown opcode 0x{opcode:02x}"


@dataclass(frozen=True)
class Problem:
    """Something wrong in a file: a ``kind`` (missing-summary, truncated, bad-crc, malformed,
    bad-summary, bad-magic, undecodable), the byte offset it was found at, and a sentence."""

    kind: str
    offset: int | None
    detail: str

    def __str__(self) -> str:
        where = "" if self.offset is None else f" at byte {self.offset}"
        return f"{self.kind}{where}: {self.detail}"


@dataclass
class ChunkRef:
    """Where a chunk record is and what its header says; ``available`` < ``data_length`` for a
    chunk cut short by the end of the file."""

    offset: int
    record_length: int
    start_ns: int
    end_ns: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    data_offset: int
    data_length: int
    available: int
    channel_ids: frozenset[int] | None = None
    """Channels with messages in the chunk, from its index; None when unknown."""

    @property
    def complete(self) -> bool:
        return self.available == self.data_length


RawMessage = tuple[int, int, int, int, bytes]
"""A message record as ``(channel_id, sequence, log_ns, publish_ns, data)``: a plain tuple,
as a reader makes one per message (a dataclass would cost more than parsing the record)."""
CHANNEL_ID: Final = 0
SEQUENCE: Final = 1
LOG_NS: Final = 2
PUBLISH_NS: Final = 3
DATA: Final = 4


@dataclass
class ChunkContent:
    messages: list[RawMessage]
    schemas: list[Schema]
    channels: list[Channel]


@dataclass
class SummaryInfo:
    """The summary section of a complete file."""

    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    statistics: Statistics | None
    chunks: list[ChunkRef]
    metadata_indexes: list[MetadataIndex]
    summary_start: int


@dataclass
class ScanResult:
    """Everything a front-to-back scan found."""

    size: int
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[tuple[int, Metadata]] = field(default_factory=list)
    chunks: list[ChunkRef] = field(default_factory=list)
    partial_chunk: ChunkRef | None = None
    loose_messages: list[RawMessage] = field(default_factory=list)
    message_indexes: dict[int, dict[int, int]] = field(default_factory=dict)
    """chunk offset -> {channel id: message count} from the MessageIndex records after it."""
    data_end_offset: int | None = None
    data_section_crc_ok: bool | None = None
    footer: Footer | None = None
    trailing_magic: bool = False
    stopped_at: int = 0
    """Offset just past the last record read whole."""
    problems: list[Problem] = field(default_factory=list)


_MAX_CHUNK_BYTES = 1 << 32
"""A chunk claiming more uncompressed bytes than this (4 GiB) has a damaged size field: the
writers this project knows cut chunks at a few MB."""


class ChunkError(Exception):
    """A chunk whose records cannot be had: ``kind`` is bad-crc, malformed or undecodable."""

    def __init__(self, kind: str, offset: int, detail: str) -> None:
        super().__init__(detail)
        self.problem = Problem(kind, offset, detail)


def has_magic(buf: Buffer) -> bool:
    return len(buf) >= len(MAGIC) and bytes(buf[: len(MAGIC)]) == MAGIC


# --- summary of a complete file ----------------------------------------------------------


def read_summary(buf: Buffer) -> SummaryInfo | Problem:
    """The summary of a complete file, or the Problem that keeps it from being read."""
    size = len(buf)
    if size < 2 * len(MAGIC) + _FOOTER_BYTES or bytes(buf[size - len(MAGIC) :]) != MAGIC:
        return Problem("missing-summary", size, "the file does not end with a footer and magic")
    footer_at = size - len(MAGIC) - _FOOTER_BYTES
    opcode, length = _RECORD_HEADER.unpack_from(buf, footer_at)
    if opcode != Opcode.FOOTER or length != _FOOTER_BYTES - 9:
        return Problem("missing-summary", footer_at, "no footer record before the final magic")
    footer = Footer.read(_stream(buf[footer_at + 9 : footer_at + _FOOTER_BYTES]))
    if footer.summary_start == 0:
        return Problem("missing-summary", footer_at, "the footer points to no summary")
    if not len(MAGIC) <= footer.summary_start <= footer_at:
        return Problem("bad-summary", footer_at, "the footer points outside the file")
    if footer.summary_crc != 0:
        crc = zlib.crc32(buf[footer.summary_start : footer_at + _FOOTER_BYTES - 4])
        if crc != footer.summary_crc:
            return Problem("bad-crc", footer.summary_start, "the summary section fails its CRC")
    info = SummaryInfo({}, {}, None, [], [], footer.summary_start)
    for offset, opcode, body in _records(buf, footer.summary_start, footer_at):
        if body is None:
            return Problem("bad-summary", offset, "a summary record runs past the footer")
        try:
            record = _parse_summary_record(opcode, body)
        except _PARSE_ERRORS as exc:
            return Problem("bad-summary", offset, f"malformed {opcode_name(opcode)} ({exc})")
        if isinstance(record, Schema):
            info.schemas[record.id] = record
        elif isinstance(record, Channel):
            info.channels[record.id] = record
        elif isinstance(record, Statistics):
            info.statistics = record
        elif isinstance(record, MetadataIndex):
            info.metadata_indexes.append(record)
        elif isinstance(record, ChunkIndex):
            ref = chunk_ref_at(buf, record.chunk_start_offset)
            if isinstance(ref, Problem) or ref.record_length != record.chunk_length:
                return Problem(
                    "bad-summary",
                    offset,
                    f"chunk index points to no chunk at byte {record.chunk_start_offset}",
                )
            if record.message_index_offsets:
                ref.channel_ids = frozenset(record.message_index_offsets)
            info.chunks.append(ref)
    return info


def _parse_summary_record(opcode: int, body: Buffer) -> Any:
    readers: dict[int, Any] = {
        Opcode.SCHEMA: Schema.read,
        Opcode.CHANNEL: Channel.read,
        Opcode.STATISTICS: Statistics.read,
        Opcode.CHUNK_INDEX: ChunkIndex.read,
        Opcode.METADATA_INDEX: MetadataIndex.read,
    }
    reader = readers.get(opcode)
    return None if reader is None else _read_exact(reader, body)


def read_metadata_at(buf: Buffer, index: MetadataIndex) -> Metadata | Problem:
    """The Metadata record a MetadataIndex points to."""
    end = index.offset + index.length
    if index.length < 9 or end > len(buf):
        return Problem("bad-summary", index.offset, "metadata index points outside the file")
    opcode, length = _RECORD_HEADER.unpack_from(buf, index.offset)
    if opcode != Opcode.METADATA or 9 + length != index.length:
        return Problem("bad-summary", index.offset, "metadata index points to no metadata record")
    try:
        return _read_exact(Metadata.read, buf[index.offset + 9 : end])
    except _PARSE_ERRORS as exc:
        return Problem("malformed", index.offset, f"malformed Metadata record ({exc})")


# --- front-to-back scan ------------------------------------------------------------------


def scan(buf: Buffer) -> ScanResult:
    """Read every record from the front, stopping at the end of the file, at the footer or at
    the first record that runs past the end (a cut-short file). Does not decompress chunks."""
    size = len(buf)
    result = ScanResult(size=size, stopped_at=min(size, len(MAGIC)))
    if not has_magic(buf):
        result.problems.append(Problem("bad-magic", 0, "the file does not start with MCAP magic"))
        return result
    last_chunk: int | None = None
    for offset, opcode, body in _records(buf, len(MAGIC), size):
        if body is None:
            _note_cut(buf, result, offset, opcode)
            break
        end = offset + 9 + len(body)
        if result.data_end_offset is None:
            if opcode == Opcode.DATA_END:
                _note_data_end(buf, result, offset, body)
            elif opcode == Opcode.CHUNK:
                last_chunk = _note_chunk(buf, result, offset)
            elif opcode == Opcode.MESSAGE_INDEX and last_chunk is not None:
                _note_message_index(result, last_chunk, offset, body)
            else:
                _note_record(result, offset, opcode, body)
        elif opcode == Opcode.FOOTER:
            _note_footer(buf, result, offset, body)
            return result
        result.stopped_at = end
    where = "DataEnd, summary or footer" if result.data_end_offset is None else "a footer"
    result.problems.append(
        Problem("missing-summary", None, f"no summary: the file ends without {where}")
    )
    return result


def _note_footer(buf: Buffer, result: ScanResult, offset: int, body: bytes) -> None:
    end = offset + 9 + len(body)
    try:
        result.footer = _read_exact(Footer.read, body)
    except _PARSE_ERRORS as exc:
        result.problems.append(Problem("malformed", offset, f"malformed Footer ({exc})"))
    result.stopped_at = end
    result.trailing_magic = bytes(buf[end : end + len(MAGIC)]) == MAGIC
    if not result.trailing_magic:
        result.problems.append(
            Problem("bad-magic", end, "the footer is not followed by MCAP magic")
        )
    elif end + len(MAGIC) != len(buf):
        result.problems.append(
            Problem("malformed", end + len(MAGIC), "bytes after the final magic")
        )


def _note_cut(buf: Buffer, result: ScanResult, offset: int, opcode: int) -> None:
    size = len(buf)
    if opcode == Opcode.CHUNK:
        ref = chunk_ref_at(buf, offset, allow_partial=True)
        if isinstance(ref, ChunkRef):
            result.partial_chunk = ref
    if opcode < 0:
        what = "a record header"
    else:
        (length,) = _U64.unpack_from(buf, offset + 1)
        what = f"{opcode_name(opcode)} record (declares {9 + length} bytes, {size - offset} left)"
    result.problems.append(Problem("truncated", offset, f"the file ends inside {what}"))


def _note_data_end(buf: Buffer, result: ScanResult, offset: int, body: Buffer) -> None:
    result.data_end_offset = offset
    try:
        record = _read_exact(DataEnd.read, body)
    except _PARSE_ERRORS as exc:
        result.problems.append(Problem("malformed", offset, f"malformed DataEnd ({exc})"))
        return
    if record.data_section_crc != 0:
        result.data_section_crc_ok = zlib.crc32(buf[:offset]) == record.data_section_crc
        if not result.data_section_crc_ok:
            result.problems.append(
                Problem("bad-crc", offset, "the data section fails its CRC (DataEnd record)")
            )


def _note_chunk(buf: Buffer, result: ScanResult, offset: int) -> int | None:
    ref = chunk_ref_at(buf, offset)
    if isinstance(ref, Problem):
        result.problems.append(ref)
        return None
    result.chunks.append(ref)
    return offset


def _note_message_index(result: ScanResult, chunk: int, offset: int, body: Buffer) -> None:
    if len(body) < 6:
        result.problems.append(Problem("malformed", offset, "malformed MessageIndex record"))
        return
    channel_id, records_length = struct.unpack_from("<HI", body, 0)
    if records_length % 16 or 6 + records_length != len(body):
        result.problems.append(Problem("malformed", offset, "malformed MessageIndex record"))
        return
    result.message_indexes.setdefault(chunk, {})[channel_id] = records_length // 16


def _note_record(result: ScanResult, offset: int, opcode: int, body: Buffer) -> None:
    try:
        if opcode == Opcode.HEADER:
            result.header = _read_exact(Header.read, body)
        elif opcode == Opcode.SCHEMA:
            schema = _read_exact(Schema.read, body)
            result.schemas.setdefault(schema.id, schema)
        elif opcode == Opcode.CHANNEL:
            channel = _read_exact(Channel.read, body)
            result.channels.setdefault(channel.id, channel)
        elif opcode == Opcode.METADATA:
            result.metadata.append((offset, _read_exact(Metadata.read, body)))
        elif opcode == Opcode.MESSAGE:
            result.loose_messages.append(_message_from_body(body))
        elif opcode == Opcode.FOOTER:
            result.problems.append(Problem("malformed", offset, "a footer before DataEnd"))
    except _PARSE_ERRORS as exc:
        result.problems.append(
            Problem("malformed", offset, f"malformed {opcode_name(opcode)} record ({exc})")
        )


def _records(buf: Buffer, start: int, end: int) -> Iterator[tuple[int, int, bytes | None]]:
    """(offset, opcode, body) of each record in [start, end); body None (and opcode -1 when
    even the 9-byte record header is cut) for a record that runs past ``end``."""
    pos = start
    while pos < end:
        if end - pos < 9:
            yield pos, -1, None
            return
        opcode, length = _RECORD_HEADER.unpack_from(buf, pos)
        body_end = pos + 9 + length
        if body_end > end:
            yield pos, opcode, None
            return
        yield pos, opcode, buf[pos + 9 : body_end]
        pos = body_end


class _StrictStream(ReadDataStream):
    """A ReadDataStream whose reads past the end raise (the library's return short bytes)."""

    def read(self, length: int) -> bytes:
        data = super().read(length)
        if len(data) != length:
            raise EndOfFile()
        return data


def _stream(body: Buffer) -> ReadDataStream:
    return _StrictStream(BytesIO(bytes(body)))


def _read_exact(reader: Any, body: Buffer) -> Any:
    """Parse a record body with an ``mcap.records`` reader; raises when a field runs past the
    body (trailing bytes are allowed: later spec versions may append fields)."""
    return reader(_stream(body))


def _message_from_body(body: Buffer) -> RawMessage:
    if len(body) < 22:
        raise ValueError("message record shorter than its fixed fields")
    channel_id, sequence, log_ns, publish_ns = struct.unpack_from("<HIQQ", body, 0)
    return (channel_id, sequence, log_ns, publish_ns, bytes(body[22:]))


# --- chunks ------------------------------------------------------------------------------


def chunk_ref_at(buf: Buffer, offset: int, *, allow_partial: bool = False) -> ChunkRef | Problem:
    """The chunk record at ``offset`` (its header fields parsed and bounds-checked)."""
    size = len(buf)
    if offset + 9 > size:
        return Problem("truncated", offset, "chunk record header cut short")
    opcode, length = _RECORD_HEADER.unpack_from(buf, offset)
    if opcode != Opcode.CHUNK:
        return Problem("malformed", offset, "not a chunk record")
    record_end = offset + 9 + length
    head = offset + 9
    if head + _CHUNK_FIXED.size > min(size, record_end):
        return Problem("truncated", offset, "chunk header cut short")
    start_ns, end_ns, uncompressed_size, crc, name_length = _CHUNK_FIXED.unpack_from(buf, head)
    name_at = head + _CHUNK_FIXED.size
    data_at = name_at + name_length + 8
    if data_at > min(size, record_end):
        return Problem("malformed", offset, "chunk compression name runs past the record")
    try:
        compression = bytes(buf[name_at : name_at + name_length]).decode()
    except UnicodeDecodeError:
        return Problem("malformed", offset, "chunk compression name is not UTF-8")
    (data_length,) = _U64.unpack_from(buf, data_at - 8)
    if data_at + data_length != record_end:
        return Problem("malformed", offset, "chunk records length disagrees with the record")
    available = min(size, record_end) - data_at
    if available < data_length and not allow_partial:
        return Problem("truncated", offset, "chunk cut short")
    return ChunkRef(
        offset=offset,
        record_length=9 + length,
        start_ns=start_ns,
        end_ns=end_ns,
        uncompressed_size=uncompressed_size,
        uncompressed_crc=crc,
        compression=compression,
        data_offset=data_at,
        data_length=data_length,
        available=available,
    )


def decompress_chunk(buf: Buffer, ref: ChunkRef, *, check_crc: bool = True) -> bytes:
    """The uncompressed records of a complete chunk; raises ChunkError."""
    if ref.uncompressed_size > _MAX_CHUNK_BYTES:  # a damaged size field, not a real chunk
        raise ChunkError(
            "malformed", ref.offset, f"chunk claims {ref.uncompressed_size} uncompressed bytes"
        )
    data = buf[ref.data_offset : ref.data_offset + ref.data_length]
    try:
        if ref.compression == "zstd":
            raw = zstandard.ZstdDecompressor().decompress(
                data, max_output_size=ref.uncompressed_size
            )
        elif ref.compression == "lz4":
            raw = lz4.frame.decompress(bytes(data))
        elif ref.compression == "":
            raw = bytes(data)
        else:
            raise ChunkError(
                "undecodable", ref.offset, f"unsupported chunk compression {ref.compression!r}"
            )
    except (zstandard.ZstdError, RuntimeError, ValueError, MemoryError) as exc:
        raise ChunkError("bad-crc", ref.offset, f"chunk does not decompress ({exc})") from None
    if len(raw) != ref.uncompressed_size:
        raise ChunkError("bad-crc", ref.offset, "chunk decompresses to the wrong size")
    if check_crc and ref.uncompressed_crc != 0 and zlib.crc32(raw) != ref.uncompressed_crc:
        raise ChunkError("bad-crc", ref.offset, "chunk CRC mismatch")
    return raw


def salvage_partial_chunk(buf: Buffer, ref: ChunkRef) -> bytes:
    """The records a chunk cut short still gives: its stored prefix when uncompressed, else
    what streaming decompression of the stored prefix yields (whole zstd blocks / lz4 blocks).
    The caller keeps only whole records of it; nothing here is CRC-checked (the CRC covers the
    whole chunk)."""
    data = bytes(buf[ref.data_offset : ref.data_offset + ref.available])
    if ref.compression == "":
        return data
    try:
        if ref.compression == "zstd":
            decompressor = zstandard.ZstdDecompressor().decompressobj()
            return decompressor.decompress(data)
        if ref.compression == "lz4":
            return lz4.frame.LZ4FrameDecompressor().decompress(data)
    except (zstandard.ZstdError, RuntimeError, ValueError):
        return b""
    return b""


def parse_chunk_records(raw: bytes, offset: int, *, partial: bool = False) -> ChunkContent:
    """The message, schema and channel records in uncompressed chunk data.

    ``partial``: the data is a prefix (of a chunk cut short); stop at the first record that is
    not whole or not well formed instead of raising ChunkError (kind malformed): what follows
    it is not to be trusted.
    """
    messages: list[RawMessage] = []
    content = ChunkContent(messages, [], [])
    append = messages.append
    unpack_message = _MESSAGE_HEADER.unpack_from
    size = len(raw)
    pos = 0
    while pos < size:
        if size - pos >= 31:
            opcode, length, channel_id, sequence, log_ns, publish_ns = unpack_message(raw, pos)
        elif size - pos >= 9:
            opcode, length = _RECORD_HEADER.unpack_from(raw, pos)
        else:
            opcode, length = -1, size
        end = pos + 9 + length
        if end > size:
            if partial:
                break
            raise ChunkError("malformed", offset, f"chunk record at {pos} runs past the chunk")
        if opcode == Opcode.MESSAGE:
            if length < 22:
                if partial:
                    break
                raise ChunkError("malformed", offset, f"message record at {pos} too short")
            append((channel_id, sequence, log_ns, publish_ns, raw[pos + 31 : end]))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            try:
                if opcode == Opcode.SCHEMA:
                    content.schemas.append(_read_exact(Schema.read, raw[pos + 9 : end]))
                else:
                    content.channels.append(_read_exact(Channel.read, raw[pos + 9 : end]))
            except _PARSE_ERRORS as exc:
                if partial:
                    break
                raise ChunkError(
                    "malformed", offset, f"malformed record in chunk ({exc})"
                ) from None
        pos = end
    return content
