"""A lean MCAP writer for field recording: chunked, zstd, indexed, flushed chunk by chunk.

Why not ``mcap.writer.Writer``: it builds a record object per field, which costs several times
this writer's CPU time on a mission's messages (docs/benchmarks.md) where recording has 5 % of a
simulation to spend, and it does not hand finished chunks to the operating system. This writer
appends message records to a ``bytearray`` with one ``struct.pack`` and writes every other record
with the ``mcap.records`` classes, so the file layout is exactly the library's.

Layout of a file written here::

    magic, Header, Metadata*, (Schema, Channel)* as topics appear, Chunk + its MessageIndex
    records, ..., DataEnd, summary (Schema, Channel, Statistics, ChunkIndex, MetadataIndex,
    SummaryOffset), Footer, magic

Schemas, channels and metadata are written outside chunks, each as soon as it is known, so a
damaged chunk never takes a channel definition with it. Each finished chunk, with its message
indexes, goes to the OS in one ``write`` call on an unbuffered file (optionally followed by
``fsync``): a killed recorder loses at most the chunk in progress.
"""

from __future__ import annotations

import operator
import os
import struct
import zlib
from pathlib import Path
from typing import Any, Literal

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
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

MAGIC = b"\x89MCAP0\r\n"
Compression = Literal["zstd", "none"]

_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, times
_MESSAGE_FIXED_BYTES = 2 + 4 + 8 + 8
_MESSAGE_RECORD_OVERHEAD = 9 + _MESSAGE_FIXED_BYTES
_OP_MESSAGE = int(Opcode.MESSAGE)
_INDEX_HEADER = struct.Struct("<BQHI")  # opcode, record length, channel, records byte length
_FOOTER_PREFIX = struct.Struct("<BQQQ")
_ZSTD_BLOCK_BYTES = 32 * 1024
"""The compressor ends a zstd block every 32 KiB of records, so a chunk cut short still
decompresses up to its last complete block (see recovery.py); costs ~0.5 % in size and
~10 % in compression time."""
ZSTD_LEVEL = 1
"""zstd level 1: ~35 % faster than the default 3 on mission data, files ~3 % larger (the
floats of positions hardly compress either way)."""


class McapFileWriter:
    """Writes one MCAP file. Not thread-safe; call :meth:`close` (or use ``with``) to finish.

    A chunk is finished and flushed once its uncompressed records reach ``chunk_size_bytes``,
    or before a message that would make it span ``chunk_span_ns`` of log time or more.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size_bytes: int,
        chunk_span_ns: int,
        compression: Compression = "zstd",
        fsync: bool = False,
        library: str = "sat_replay",
        profile: str = "",
    ) -> None:
        if chunk_size_bytes <= 0 or chunk_span_ns <= 0:
            raise ValueError("chunk_size_bytes and chunk_span_ns must be positive")
        if compression not in ("zstd", "none"):
            raise ValueError(f"compression must be 'zstd' or 'none', got {compression!r}")
        self.path = Path(path)
        self._file = open(self.path, "wb", buffering=0)  # noqa: SIM115 -- closed in close()
        self._pos = 0
        self._data_crc = 0
        self._fsync = fsync
        self._chunk_size = chunk_size_bytes
        self._chunk_span_ns = chunk_span_ns
        self._compression = compression
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL, write_content_size=True)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._counts: dict[int, int] = {}
        self._sequences: dict[int, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._closed = False
        self._pending: list[tuple[int, int, int, int, bytes]] = []
        """The chunk in progress: (log_ns, channel_id, sequence, publish_ns, data) per message;
        its records are built when it is finished (one pass, cheaper than one per message)."""
        self._pending_bytes = 0
        self._chunk_first_ns = 0
        self._emit(MAGIC)
        self._emit_record(Header(profile=profile, library=library))

    # --- records outside chunks ---------------------------------------------------------

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a Metadata record now (and index it in the summary)."""
        offset = self._pos
        length = self._emit_record(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Write a Schema record now; returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._emit_record(schema)
        return schema.id

    def add_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str] | None
    ) -> int:
        """Write a Channel record now; returns its id (1, 2, ...)."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata or {}),
        )
        self._channels.append(channel)
        self._counts[channel.id] = 0
        self._sequences[channel.id] = 0
        self._emit_record(channel)
        return channel.id

    # --- messages -------------------------------------------------------------------------

    def add_message(
        self, channel_id: int, log_ns: int, data: bytes, publish_ns: int, sequence: int = -1
    ) -> None:
        """Add a message to the chunk in progress (times: ns, unsigned 64-bit). ``sequence``
        -1: the next number of the channel (1, 2, ...), assigned when the chunk is built."""
        if self._closed:
            raise ValueError(f"{self.path}: write after close")
        pending = self._pending
        if not pending:
            self._chunk_first_ns = log_ns
        elif log_ns - self._chunk_first_ns >= self._chunk_span_ns:
            self.finish_chunk()  # a chunk spans less than chunk_span_ns of log time
            pending = self._pending
            self._chunk_first_ns = log_ns
        pending.append((log_ns, channel_id, sequence, publish_ns, data))
        self._pending_bytes += len(data)
        if self._pending_bytes + _MESSAGE_RECORD_OVERHEAD * len(pending) >= self._chunk_size:
            self.finish_chunk()

    def finish_chunk(self) -> None:
        """Build, compress and write the chunk in progress with its message indexes, then hand
        it to the OS (and fsync it if asked).

        Messages added out of log-time order are put in order first (viewers such as Rerun flag
        chunks whose rows are out of order); messages of equal time keep their order.
        """
        pending = self._pending
        if not pending:
            return
        times = [m[0] for m in pending]
        if not all(map(operator.le, times, times[1:])):
            pending.sort(key=operator.itemgetter(0))  # stable
        raw, index = _chunk_records(pending, self._sequences)
        if self._compression == "zstd":
            compression, data = "zstd", self._compress(raw)
        else:
            compression, data = "", raw
        chunk = Chunk(
            compression=compression,
            data=data,
            message_start_time=pending[0][0],
            message_end_time=pending[-1][0],
            uncompressed_crc=zlib.crc32(raw),
            uncompressed_size=len(raw),
        )
        builder = RecordBuilder()
        chunk.write(builder)
        chunk_length = builder.count
        parts = [builder.end()]
        offsets: dict[int, int] = {}
        at = self._pos + chunk_length
        for channel_id, entries in index.items():
            offsets[channel_id] = at
            part = _message_index_bytes(channel_id, entries)
            parts.append(part)
            at += len(part)
            self._counts[channel_id] += len(entries) // 2
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=chunk.message_start_time,
                message_end_time=chunk.message_end_time,
                chunk_start_offset=self._pos,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=at - self._pos - chunk_length,
                compression=compression,
                compressed_size=len(data),
                uncompressed_size=len(raw),
            )
        )
        if self._start_ns is None or chunk.message_start_time < self._start_ns:
            self._start_ns = chunk.message_start_time
        self._end_ns = max(self._end_ns, chunk.message_end_time)
        self._pending = []
        self._pending_bytes = 0
        self._emit(b"".join(parts))
        if self._fsync:
            os.fsync(self._file.fileno())

    # --- finishing ------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def message_count(self) -> int:
        """Messages in finished chunks plus the chunk in progress."""
        return sum(self._counts.values()) + self.pending_messages

    @property
    def pending_messages(self) -> int:
        """Messages of the chunk in progress (not yet handed to the OS)."""
        return len(self._pending)

    def abandon(self) -> None:
        """Close this process's handle without finishing the file: for a forked child that
        goes on writing it (sat_replay/mission/recorder_process.py)."""
        self._closed = True
        self._file.close()

    def close(self, sync: bool = True) -> None:
        """Finish the last chunk, write DataEnd, the summary, the footer; fsync (unless not
        ``sync``: the caller syncs later); close."""
        if self._closed:
            return
        try:
            self.finish_chunk()
            self._emit_record(DataEnd(data_section_crc=self._data_crc))
            self._write_summary()
            if sync:
                os.fsync(self._file.fileno())
        finally:
            self._closed = True
            self._file.close()

    def _write_summary(self) -> None:
        summary_start = self._pos
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: Opcode, records: list[Any]) -> None:
            start = builder.count
            for record in records:
                record.write(builder)
            if records:
                offsets.append(SummaryOffset(opcode, summary_start + start, builder.count - start))

        statistics = Statistics(
            message_count=sum(self._counts.values()),
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=self._start_ns or 0,
            message_end_time=self._end_ns,
            channel_message_counts=dict(self._counts),
        )
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [statistics])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(
            _FOOTER_PREFIX.pack(Opcode.FOOTER, 20, summary_start, summary_offset_start), crc
        )
        footer = RecordBuilder()
        Footer(summary_start, summary_offset_start, crc).write(footer)
        self._emit(summary + footer.end() + MAGIC)

    # --- internals ------------------------------------------------------------------------

    def _compress(self, raw: bytes) -> bytes:
        compressor = self._zstd.compressobj(size=len(raw))
        parts = []
        for start in range(0, len(raw), _ZSTD_BLOCK_BYTES):
            parts.append(compressor.compress(raw[start : start + _ZSTD_BLOCK_BYTES]))
            parts.append(compressor.flush(zstandard.COMPRESSOBJ_FLUSH_BLOCK))
        parts.append(compressor.flush(zstandard.COMPRESSOBJ_FLUSH_FINISH))
        return b"".join(parts)

    def _emit_record(self, record: Header | Metadata | Schema | Channel | DataEnd) -> int:
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._emit(data)
        return len(data)

    def _emit(self, data: bytes) -> None:
        """Hand bytes to the OS now (unbuffered file: one write call, retried if short)."""
        if self._closed:
            raise ValueError(f"{self.path}: write after close")
        view = memoryview(data)
        while view:
            written = self._file.write(view)
            if written is None:  # non-blocking file; not used here
                continue
            view = view[written:]
        self._pos += len(data)
        self._data_crc = zlib.crc32(data, self._data_crc)


def _chunk_records(
    pending: list[tuple[int, int, int, int, bytes]], sequences: dict[int, int]
) -> tuple[bytes, dict[int, list[int]]]:
    """The chunk's message records, and per channel the flat list (log_ns, offset, ...) of
    its messages for the message index. Sequence numbers -1 become the channel's next one
    (``sequences`` holds each channel's last)."""
    parts = []
    index: dict[int, list[int]] = {}
    offset = 0
    pack = _MESSAGE_HEADER.pack
    for log_ns, channel_id, sequence, publish_ns, data in pending:
        if sequence < 0:
            sequence = sequences[channel_id] = (sequences[channel_id] + 1) & 0xFFFFFFFF
        parts.append(
            pack(
                _OP_MESSAGE,
                _MESSAGE_FIXED_BYTES + len(data),
                channel_id,
                sequence,
                log_ns,
                publish_ns,
            )
        )
        parts.append(data)
        entries = index.get(channel_id)
        if entries is None:
            entries = index[channel_id] = []
        entries += (log_ns, offset)
        offset += _MESSAGE_RECORD_OVERHEAD + len(data)
    return b"".join(parts), index


def _message_index_bytes(channel_id: int, flat: list[int]) -> bytes:
    """A MessageIndex record from (log time, offset in the chunk's records) pairs, flattened."""
    body_length = 8 * len(flat)
    return _INDEX_HEADER.pack(
        Opcode.MESSAGE_INDEX, 2 + 4 + body_length, channel_id, body_length
    ) + struct.pack(f"<{len(flat)}Q", *flat)
