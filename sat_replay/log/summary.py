"""The summary section of an MCAP file, read from its footer and checked by its CRC.

A summary that passes its CRC is taken as written even when chunks it points to are damaged:
those chunk indexes are listed apart (``unresolved``), the damage being the chunks'.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, Footer, Metadata, MetadataIndex, Schema, Statistics

from sat_replay.log.chunks import ChunkRef, chunk_ref_at
from sat_replay.log.mcapfile import MAGIC
from sat_replay.log.records import (
    FOOTER_BYTES,
    PARSE_ERRORS,
    RECORD_HEADER,
    Buffer,
    Problem,
    crc32,
    opcode_name,
    read_exact,
    record_at,
)


@dataclass
class SummaryInfo:
    """The summary section of a complete file."""

    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    statistics: Statistics | None
    chunks: list[ChunkRef]
    """The chunks the chunk indexes point to, where a whole chunk is there."""
    metadata_indexes: list[MetadataIndex]
    summary_start: int
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    unresolved: list[int] = field(default_factory=list)
    """Offsets the chunk indexes give where no whole chunk of that length is."""


def read_summary(buf: Buffer, footer_offset: int | None = None) -> SummaryInfo | Problem:
    """The summary of a complete file, or the Problem that keeps it from being read.
    ``footer_offset``: where the footer is (default: just before the final magic)."""
    size = len(buf)
    if footer_offset is None:
        if size < 2 * len(MAGIC) + FOOTER_BYTES or bytes(buf[size - len(MAGIC) :]) != MAGIC:
            return Problem("missing-summary", size, "the file does not end with a footer and magic")
        footer_offset = size - len(MAGIC) - FOOTER_BYTES
    opcode, length = RECORD_HEADER.unpack_from(buf, footer_offset)
    if opcode != Opcode.FOOTER or length != FOOTER_BYTES - 9:
        return Problem("bad-footer", footer_offset, "no footer record before the final magic")
    footer = read_exact(Footer.read, buf[footer_offset + 9 : footer_offset + FOOTER_BYTES])
    if footer.summary_start == 0:
        return Problem("missing-summary", footer_offset, "the footer points to no summary")
    if not len(MAGIC) <= footer.summary_start <= footer_offset:
        return Problem("bad-footer", footer_offset, "the footer points outside the file")
    if footer.summary_crc != 0:
        crc = crc32(buf, footer.summary_start, footer_offset + FOOTER_BYTES - 4)
        if crc != footer.summary_crc:
            detail = "the summary section fails its CRC (it, or the footer's CRC, is damaged)"
            return Problem("bad-crc", footer.summary_start, detail)
    return _read_records(buf, footer.summary_start, footer_offset)


def _read_records(buf: Buffer, start: int, end: int) -> SummaryInfo | Problem:
    info = SummaryInfo({}, {}, None, [], [], start)
    pos = start
    while pos < end:
        record = record_at(buf, pos)
        if record is None or record.end > end:
            return Problem("bad-summary", pos, "a summary record is damaged")
        value = record.value
        if isinstance(value, Schema):
            info.schemas[value.id] = value
        elif isinstance(value, Channel):
            info.channels[value.id] = value
        elif isinstance(value, Statistics):
            info.statistics = value
        elif isinstance(value, MetadataIndex):
            info.metadata_indexes.append(value)
        elif isinstance(value, ChunkIndex):
            info.chunk_indexes.append(value)
            ref = chunk_ref_at(buf, value.chunk_start_offset)
            if isinstance(ref, Problem) or ref.record_length != value.chunk_length:
                info.unresolved.append(value.chunk_start_offset)
            else:
                if value.message_index_offsets:
                    ref.channel_ids = frozenset(value.message_index_offsets)
                info.chunks.append(ref)
        pos = record.end
    return info


def read_metadata_at(buf: Buffer, index: MetadataIndex) -> Metadata | Problem:
    """The Metadata record a MetadataIndex points to."""
    end = index.offset + index.length
    if index.length < 9 or end > len(buf):
        return Problem("bad-summary", index.offset, "metadata index points outside the file")
    opcode, length = RECORD_HEADER.unpack_from(buf, index.offset)
    if opcode != Opcode.METADATA or 9 + length != index.length:
        return Problem("bad-summary", index.offset, "metadata index points to no metadata record")
    try:
        return read_exact(Metadata.read, buf[index.offset + 9 : end])
    except PARSE_ERRORS as exc:
        return Problem("malformed", index.offset, f"malformed {opcode_name(opcode)} record ({exc})")
