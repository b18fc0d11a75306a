"""One MCAP record at a byte offset, read without trusting it.

Every length field is bounds-checked against the file before a body is parsed, and a body is
parsed with the ``mcap.records`` classes through a stream whose reads past the end raise. What
cannot be read becomes a :class:`Problem` (or None) instead of an exception. Chunks are read in
:mod:`sat_replay.log.chunks`; the walk over a whole file is :mod:`sat_replay.log.scan`.
"""

from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass
from io import BytesIO
from typing import Any, Final

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from sat_replay.log.mcapfile import MAGIC

Buffer = bytes | mmap.mmap

RECORD_HEADER: Final = struct.Struct("<BQ")
"""opcode, body length: the 9 bytes before every record's body."""
U64: Final = struct.Struct("<Q")
FOOTER_BYTES: Final = 9 + 8 + 8 + 4
MESSAGE_FIXED_BYTES: Final = 2 + 4 + 8 + 8
PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, IndexError)
_CRC_PIECE_BYTES = 1 << 20
_OPCODES: Final = frozenset(int(o) for o in Opcode)


def opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.replace("_", " ").title().replace(" ", "")
    except ValueError:
        return f"record of unknown opcode 0x{opcode:02x}"


@dataclass(frozen=True)
class Problem:
    """Something wrong in a file: a ``kind``, the byte offset it was found at, and a sentence.

    Kinds: ``missing-summary`` (the file ends before its summary: cut short), ``truncated``
    (the file ends inside a record), ``bad-crc`` (a chunk, the data section or the summary
    fails its CRC), ``bad-index`` (a message index that is damaged or disagrees with its chunk),
    ``bad-summary`` (a summary that is damaged or disagrees with the data), ``bad-footer``,
    ``bad-magic``, ``malformed`` (bytes that are no record, a record that does not parse),
    ``undecodable`` (a message that is not its topic's type).
    """

    kind: str
    offset: int | None
    detail: str

    def __str__(self) -> str:
        where = "" if self.offset is None else f" at byte {self.offset}"
        return f"{self.kind}{where}: {self.detail}"


def has_magic(buf: Buffer) -> bool:
    return len(buf) >= len(MAGIC) and bytes(buf[: len(MAGIC)]) == MAGIC


def crc32(buf: Buffer, start: int, end: int, value: int = 0) -> int:
    """CRC-32 of ``buf[start:end]``, a MiB at a time (no copy of the whole range)."""
    for at in range(start, end, _CRC_PIECE_BYTES):
        value = zlib.crc32(buf[at : min(end, at + _CRC_PIECE_BYTES)], value)
    return value


class _StrictStream(ReadDataStream):
    """A ReadDataStream whose reads past the end raise (the library's return short bytes)."""

    def read(self, length: int) -> bytes:
        data = super().read(length)
        if len(data) != length:
            raise EndOfFile()
        return data


def stream_of(body: Buffer) -> ReadDataStream:
    return _StrictStream(BytesIO(bytes(body)))


def read_exact(reader: Any, body: Buffer) -> Any:
    """Parse a record body with an ``mcap.records`` reader; raises when a field runs past the
    body (trailing bytes are allowed: later spec versions may append fields)."""
    return reader(stream_of(body))


_READERS: dict[int, Any] = {
    Opcode.HEADER: Header.read,
    Opcode.FOOTER: Footer.read,
    Opcode.SCHEMA: Schema.read,
    Opcode.CHANNEL: Channel.read,
    Opcode.CHUNK_INDEX: ChunkIndex.read,
    Opcode.ATTACHMENT: Attachment.read,
    Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
    Opcode.STATISTICS: Statistics.read,
    Opcode.METADATA: Metadata.read,
    Opcode.METADATA_INDEX: MetadataIndex.read,
    Opcode.SUMMARY_OFFSET: SummaryOffset.read,
    Opcode.DATA_END: DataEnd.read,
}
_FIXED_LENGTHS: dict[int, int] = {Opcode.FOOTER: FOOTER_BYTES - 9, Opcode.DATA_END: 4}


@dataclass(frozen=True)
class MessageIndexHead:
    """The fixed fields of a MessageIndex record: its channel and how many entries it has."""

    channel_id: int
    entries: int


RawMessage = tuple[int, int, int, int, bytes]
"""A message record as ``(channel_id, sequence, log_ns, publish_ns, data)``: a plain tuple,
as a reader makes one per message (a dataclass would cost more than parsing the record)."""
CHANNEL_ID: Final = 0
SEQUENCE: Final = 1
LOG_NS: Final = 2
PUBLISH_NS: Final = 3
DATA: Final = 4


@dataclass(frozen=True)
class Record:
    """A record read whole at ``offset``: its opcode, where it ends, and its value (an
    ``mcap.records`` object, a :class:`MessageIndexHead`, a :data:`RawMessage`, or None when
    read by its framing alone)."""

    offset: int
    opcode: int
    end: int
    value: Any


def record_at(
    buf: Buffer, offset: int, *, strict: bool = False, parse: bool = True
) -> Record | None:
    """The record at ``offset`` if one is there whole and parses; None otherwise. Chunks are
    not read here (:func:`sat_replay.log.chunks.chunk_ref_at`).

    ``strict``: for a resynchronising search, where a false find costs a record: the body must
    be exactly its fields, and a Message record (a length and 22 bytes of anything) or a
    record of unknown opcode is never taken. Not ``parse``: a record of known opcode and
    variable length is taken by its framing alone (value None), for records read elsewhere.
    """
    size = len(buf)
    if offset + 9 > size:
        return None
    opcode, length = RECORD_HEADER.unpack_from(buf, offset)
    end = offset + 9 + length
    if end > size or opcode == Opcode.CHUNK:
        return None
    fixed = _FIXED_LENGTHS.get(opcode)
    if fixed is not None and length != fixed:
        return None
    body = buf[offset + 9 : end]
    if opcode == Opcode.MESSAGE_INDEX:
        head = _message_index_head(body)
        return None if head is None else Record(offset, opcode, end, head)
    if opcode == Opcode.MESSAGE:
        if strict or length < MESSAGE_FIXED_BYTES:
            return None
        return Record(offset, opcode, end, message_from_body(body))
    reader = _READERS.get(opcode)
    if reader is None:
        return None
    if not parse and fixed is None:
        return Record(offset, opcode, end, None)
    stream = stream_of(body)
    try:
        value = reader(stream)
    except PARSE_ERRORS:
        return None
    if strict and stream.count != length:
        return None
    return Record(offset, opcode, end, value)


def known_opcode(opcode: int) -> bool:
    return opcode in _OPCODES


def _message_index_head(body: Buffer) -> MessageIndexHead | None:
    if len(body) < 6:
        return None
    channel_id, records_length = struct.unpack_from("<HI", body, 0)
    if records_length % 16 or 6 + records_length != len(body):
        return None
    return MessageIndexHead(channel_id, records_length // 16)


def message_index_entries(buf: Buffer, offset: int) -> list[tuple[int, int]]:
    """The (log_ns, offset in the chunk's records) entries of the MessageIndex record at
    ``offset`` (one :func:`record_at` accepted)."""
    (length,) = U64.unpack_from(buf, offset + 1)
    count = (length - 6) // 16
    flat = struct.unpack_from(f"<{2 * count}Q", buf, offset + 9 + 6)
    return list(zip(flat[::2], flat[1::2], strict=True))


def message_from_body(body: Buffer) -> RawMessage:
    channel_id, sequence, log_ns, publish_ns = struct.unpack_from("<HIQQ", body, 0)
    return (channel_id, sequence, log_ns, publish_ns, bytes(body[MESSAGE_FIXED_BYTES:]))
