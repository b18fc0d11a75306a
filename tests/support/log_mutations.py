"""Mutations of real mission logs, each with its oracle: which messages must survive it.

An :class:`IntactLog` is a log as the mcap library sees it: each chunk's byte range and
messages, the byte range of every record (to aim at length fields and opcodes) and of the
mission metadata record. A :class:`Mutant` is changed bytes plus what a recovery of them must
keep (every message of every chunk whose bytes are untouched) and may keep (the messages the
intact logs hold), and whether the mission metadata and the file's start survived.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk

MessageKey = tuple[str, int, bytes]
"""topic, log time (ns), payload"""
Span = tuple[int, int]
_RECORD_HEADER = struct.Struct("<BQ")
_METADATA = 0x0C
_HEADER = 0x01


@dataclass(frozen=True)
class IntactLog:
    name: str
    data: bytes
    chunks: tuple[tuple[Span, frozenset[MessageKey]], ...]
    records: tuple[tuple[int, int], ...]
    """(offset, opcode) of every record outside chunks' data, in file order."""
    metadata: Span
    header: Span

    def __repr__(self) -> str:
        return f"IntactLog({self.name!r}, {len(self.data)} bytes, {len(self.chunks)} chunks)"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:  # hypothesis's reports
        printer.text(repr(self))

    def start_survives(self, data: bytes) -> bool:
        """Whether ``data`` starts as an MCAP file: this log's magic, or its Header record
        within the first bytes (a change at the very start moves it)."""
        start, end = self.header
        return data[:8] == self.data[:8] or self.data[start:end] in data[: end + 64]

    @property
    def universe(self) -> frozenset[MessageKey]:
        return frozenset().union(*(m for _, m in self.chunks))


def intact_log(path: Path) -> IntactLog:
    """A log's chunks and records, by the mcap library (its summary, its chunk parser)."""
    data = path.read_bytes()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        topics = {cid: c.topic for cid, c in summary.channels.items()}
        chunks = []
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            f.seek(index.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            keys = frozenset(
                (topics[r.channel_id], r.log_time, r.data)
                for r in breakup_chunk(chunk, validate_crc=True)
                if isinstance(r, Message)
            )
            start = index.chunk_start_offset
            chunks.append(((start, start + index.chunk_length), keys))
    records = []
    pos = 8
    while pos + 9 <= len(data) - 8:
        opcode, length = _RECORD_HEADER.unpack_from(data, pos)
        records.append((pos, opcode))
        pos += 9 + length
    metadata = next(_span(data, p) for p, op in records if op == _METADATA)
    header = next(_span(data, p) for p, op in records if op == _HEADER)
    return IntactLog(path.stem, data, tuple(chunks), tuple(records), metadata, header)


def library_messages(path: Path) -> list[MessageKey]:
    """A log's messages as the mcap library reads them, CRCs checked."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_summary() is not None
        return [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]


def _span(data: bytes, offset: int) -> Span:
    (length,) = struct.unpack_from("<Q", data, offset + 1)
    return offset, offset + 9 + length


@dataclass(frozen=True)
class Mutant:
    """Changed log bytes and their oracle."""

    how: str
    data: bytes
    must_keep: frozenset[MessageKey]
    may_keep: frozenset[MessageKey]
    metadata_intact: bool
    start_intact: bool
    """The leading magic, or the Header record near the start, survived."""
    changed: bool
    """False when the bytes equal an intact log's (a change that changes nothing)."""

    def __repr__(self) -> str:
        return f"Mutant({self.how!r})"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.text(repr(self))


Survives = Callable[[Span], bool]
"""Whether a byte range of an intact log survives a mutation whole (possibly moved)."""


def _mutant(how: str, log: IntactLog, data: bytes, survives: Survives) -> Mutant:
    keep = frozenset().union(*(m for span, m in log.chunks if survives(span)))
    start = survives((0, 8)) or survives(log.header)
    return Mutant(how, data, keep, log.universe, survives(log.metadata), start, data != log.data)


def change_byte(log: IntactLog, position: int, value: int, how: str = "byte") -> Mutant:
    data = bytearray(log.data)
    data[position] = value
    same = log.data[position] == value

    def survives(s: Span) -> bool:
        return same or not s[0] <= position < s[1]

    return _mutant(f"{how} {position}={value:#04x}", log, bytes(data), survives)


def flip_bit(log: IntactLog, position: int, bit: int) -> Mutant:
    return change_byte(log, position, log.data[position] ^ (1 << bit), "bit flip at")


def change_length(log: IntactLog, record: int, byte: int, value: int) -> Mutant:
    """A byte of the length field of the ``record``-th record outside chunks."""
    offset, _ = log.records[record % len(log.records)]
    return change_byte(log, offset + 1 + byte % 8, value, "length byte")


def change_opcode(log: IntactLog, record: int, value: int) -> Mutant:
    offset, _ = log.records[record % len(log.records)]
    return change_byte(log, offset, value, "opcode")


def truncate(log: IntactLog, cut: int) -> Mutant:
    def survives(s: Span) -> bool:
        return s[1] <= cut

    return _mutant(f"cut at {cut}", log, log.data[:cut], survives)


def remove_range(log: IntactLog, start: int, end: int) -> Mutant:
    data = log.data[:start] + log.data[end:]

    def survives(s: Span) -> bool:
        return start == end or s[1] <= start or s[0] >= end

    return _mutant(f"remove [{start}, {end})", log, data, survives)


def duplicate_range(log: IntactLog, start: int, end: int) -> Mutant:
    """The bytes of [start, end) once more, right after themselves: a range survives unless
    it straddles the seam (it then reads on into the repeat)."""
    data = log.data[:end] + log.data[start:]

    def survives(s: Span) -> bool:
        return start == end or s[1] <= end or s[0] >= start

    return _mutant(f"repeat [{start}, {end})", log, data, survives)


def splice(first: IntactLog, second: IntactLog, cut: int, resume: int) -> Mutant:
    """``first`` up to ``cut``, then ``second`` from ``resume`` (two logs of one mission)."""
    data = first.data[:cut] + second.data[resume:]
    keep = frozenset().union(
        *(m for span, m in first.chunks if span[1] <= cut),
        *(m for span, m in second.chunks if span[0] >= resume),
    )
    return Mutant(
        f"splice {first.name}[:{cut}] + {second.name}[{resume}:]",
        data,
        keep,
        first.universe | second.universe,
        first.metadata[1] <= cut or second.metadata[0] >= resume,
        first.start_survives(data) or second.start_survives(data),
        data not in (first.data, second.data),
    )
