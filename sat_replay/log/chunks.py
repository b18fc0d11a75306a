"""Chunk records read without trusting them: the header bounds-checked, the data decompressed
into a buffer no larger than the chunk says (and than its stored bytes can plausibly give),
the records CRC-checked and parsed.

A chunk is trusted by its own CRC (of its uncompressed records), whatever happened around it;
its length fields and times are not covered by that CRC, so :func:`chunk_readings` offers both
framings a chunk with one damaged length field can have, and the CRC decides.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import lz4.frame
import zstandard
from mcap.opcode import Opcode
from mcap.records import Channel, Schema

from sat_replay.log.records import (
    PARSE_ERRORS,
    RECORD_HEADER,
    U64,
    Buffer,
    Problem,
    RawMessage,
    read_exact,
)

_MESSAGE_HEADER = struct.Struct("<BQHIQQ")
_CHUNK_FIXED = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression len
_COMPRESSIONS = ("zstd", "lz4", "")
_MAX_NAME_BYTES = 64
MAX_CHUNK_BYTES = 1 << 26
"""A chunk claiming more uncompressed bytes than this (64 MiB) is refused, unread: the writers
of this project cut chunks at 256 KiB (one message can make one larger: a detection set of
200 000 entries is 4.4 MB), other MCAP writers at a few MiB. It bounds what reading one chunk
allocates."""
MAX_RATIO = 1 << 15
"""No chunk can hold more than this many uncompressed bytes per stored byte (plus 64 KiB): a
zstd block of 128 KiB takes at least 4 bytes (an RLE block), an lz4 one far more. A chunk that
claims more has a damaged size field. Mission chunks compress 2-5 times; messages that differ
only in their time, 90 to 2 000 times."""
_PRIVATE_OPCODES = 0x80
"""MCAP leaves opcodes from 0x80 to writers' own records; a reader skips them."""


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

    @property
    def end(self) -> int:
        """The offset just past the record."""
        return self.offset + self.record_length


@dataclass
class ChunkContent:
    messages: list[RawMessage]
    schemas: list[Schema]
    channels: list[Channel]


class ChunkError(Exception):
    """A chunk whose records cannot be had: ``kind`` is bad-crc, malformed or undecodable."""

    def __init__(self, kind: str, offset: int, detail: str) -> None:
        super().__init__(detail)
        self.problem = Problem(kind, offset, detail)


@dataclass(frozen=True)
class _Head:
    """A chunk header's fields, before its lengths are reconciled."""

    start_ns: int
    end_ns: int
    uncompressed_size: int
    crc: int
    compression: str
    data_offset: int
    data_length: int
    """From the records-length field."""
    record_end: int
    """From the record-length field."""


def _head(buf: Buffer, offset: int, any_opcode: bool) -> _Head | Problem:
    size = len(buf)
    if offset + 9 > size:
        return Problem("truncated", offset, "chunk record header cut short")
    opcode, length = RECORD_HEADER.unpack_from(buf, offset)
    if opcode != Opcode.CHUNK and not any_opcode:
        return Problem("malformed", offset, "not a chunk record")
    head = offset + 9
    if head + _CHUNK_FIXED.size > size:
        return Problem("truncated", offset, "chunk header cut short")
    start_ns, end_ns, uncompressed_size, crc, name_length = _CHUNK_FIXED.unpack_from(buf, head)
    if name_length > _MAX_NAME_BYTES:
        return Problem("malformed", offset, f"chunk compression name of {name_length} bytes")
    name_at = head + _CHUNK_FIXED.size
    data_at = name_at + name_length + 8
    if data_at > size:
        return Problem("truncated", offset, "chunk header cut short")
    try:
        compression = bytes(buf[name_at : name_at + name_length]).decode()
    except UnicodeDecodeError:
        return Problem("malformed", offset, "chunk compression name is not UTF-8")
    (data_length,) = U64.unpack_from(buf, data_at - 8)
    return _Head(
        start_ns,
        end_ns,
        uncompressed_size,
        crc,
        compression,
        data_at,
        data_length,
        offset + 9 + length,
    )


def _ref(buf: Buffer, offset: int, head: _Head, data_length: int) -> ChunkRef:
    available = max(0, min(len(buf), head.data_offset + data_length) - head.data_offset)
    return ChunkRef(
        offset=offset,
        record_length=head.data_offset + data_length - offset,
        start_ns=head.start_ns,
        end_ns=head.end_ns,
        uncompressed_size=head.uncompressed_size,
        uncompressed_crc=head.crc,
        compression=head.compression,
        data_offset=head.data_offset,
        data_length=data_length,
        available=available,
    )


def chunk_ref_at(buf: Buffer, offset: int, *, allow_partial: bool = False) -> ChunkRef | Problem:
    """The chunk record at ``offset``, its header fields parsed, bounds-checked and agreeing
    with each other (a chunk cut short by the end of the file only if ``allow_partial``)."""
    head = _head(buf, offset, any_opcode=False)
    if isinstance(head, Problem):
        return head
    if head.data_offset + head.data_length != head.record_end:
        return Problem("malformed", offset, "chunk records length disagrees with the record")
    if head.compression not in _COMPRESSIONS:
        return Problem("malformed", offset, f"unknown chunk compression {head.compression!r}")
    ref = _ref(buf, offset, head, head.data_length)
    if not ref.complete and not allow_partial:
        return Problem("truncated", offset, "chunk cut short")
    return ref


def chunk_readings(buf: Buffer, offset: int, *, any_opcode: bool = False) -> list[ChunkRef]:
    """The ways the bytes at ``offset`` can be read as a whole chunk: one when its header
    agrees with itself; when its two length fields disagree (one is damaged), each that fits
    in the file, the records length first. ``any_opcode``: the opcode byte may be damaged."""
    head = _head(buf, offset, any_opcode)
    if isinstance(head, Problem):
        return []
    lengths = [head.data_length, head.record_end - head.data_offset]
    refs = []
    for data_length in dict.fromkeys(lengths):
        if data_length >= 0 and head.data_offset + data_length <= len(buf):
            refs.append(_ref(buf, offset, head, data_length))
    return refs


def decompress_chunk(buf: Buffer, ref: ChunkRef, *, check_crc: bool = True) -> bytes:
    """The uncompressed records of a complete chunk; raises ChunkError."""
    _check_size(ref)
    data = bytes(buf[ref.data_offset : ref.data_offset + ref.data_length])  # a slice is bytes
    try:
        if ref.compression == "zstd":
            raw = _zstd(data, ref)
        elif ref.compression == "lz4":
            raw = lz4.frame.LZ4FrameDecompressor().decompress(
                data, max_length=ref.uncompressed_size + 1
            )
        elif ref.compression == "":
            raw = data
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


def _check_size(ref: ChunkRef) -> None:
    claimed = ref.uncompressed_size
    if claimed > MAX_CHUNK_BYTES or claimed > MAX_RATIO * ref.data_length + (1 << 16):
        raise ChunkError(
            "malformed",
            ref.offset,
            f"chunk claims {claimed} uncompressed bytes from {ref.data_length} stored",
        )


def _zstd(data: bytes, ref: ChunkRef) -> bytes:
    """zstd data decompressed into a buffer of the chunk's claimed size (bounded by
    :func:`_check_size`). The frame's own content size is checked first: zstandard allocates it
    whatever the caller's limit."""
    content_size = zstandard.get_frame_parameters(data).content_size
    if content_size not in (ref.uncompressed_size, zstandard.CONTENTSIZE_UNKNOWN):
        raise ChunkError("bad-crc", ref.offset, "chunk decompresses to the wrong size")
    limit = ref.uncompressed_size + 1  # for a frame without its content size
    return zstandard.ZstdDecompressor().decompress(data, max_output_size=limit)


def salvage_partial_chunk(buf: Buffer, ref: ChunkRef) -> bytes:
    """The records a chunk cut short still gives: its stored prefix when uncompressed, else
    what streaming decompression of the stored prefix yields (whole zstd blocks / lz4 blocks),
    at most the chunk's uncompressed size. The caller keeps only whole records of it; nothing
    here is CRC-checked (the CRC covers the whole chunk)."""
    try:
        _check_size(ref)
    except ChunkError:
        return b""
    data = bytes(buf[ref.data_offset : ref.data_offset + ref.available])
    limit = ref.uncompressed_size
    try:
        if ref.compression == "":
            return data[:limit]
        if ref.compression == "zstd":
            return zstandard.ZstdDecompressor().stream_reader(data).read(limit)
        if ref.compression == "lz4":
            return lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=limit)
    except (zstandard.ZstdError, RuntimeError, ValueError, MemoryError):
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
            opcode, length = RECORD_HEADER.unpack_from(raw, pos)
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
                    content.schemas.append(read_exact(Schema.read, raw[pos + 9 : end]))
                else:
                    content.channels.append(read_exact(Channel.read, raw[pos + 9 : end]))
            except PARSE_ERRORS as exc:
                if partial:
                    break
                raise ChunkError(
                    "malformed", offset, f"malformed record in chunk ({exc})"
                ) from None
        elif partial or opcode < _PRIVATE_OPCODES:
            # a chunk holds only those three kinds (and records of private opcodes, skipped)
            if partial:
                break
            raise ChunkError("malformed", offset, f"record of opcode {opcode} in chunk at {pos}")
        pos = end
    return content


def message_offsets(raw: bytes) -> list[tuple[int, int, int]]:
    """(channel_id, log_ns, offset) of each message record in uncompressed chunk data that
    :func:`parse_chunk_records` accepted: what the chunk's message indexes must say."""
    out = []
    size = len(raw)
    pos = 0
    while pos + 9 <= size:
        opcode, length = RECORD_HEADER.unpack_from(raw, pos)
        if opcode == Opcode.MESSAGE and pos + 31 <= size:
            channel_id, _, log_ns = struct.unpack_from("<HIQ", raw, pos + 9)
            out.append((channel_id, log_ns, pos))
        pos += 9 + length
    return out
