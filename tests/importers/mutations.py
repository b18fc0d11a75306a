"""Mutants of the real autopilot logs in ../shared/data/flights, as hypothesis strategies.

Binary logs (DataFlash ``.bin``, MAVLink ``.tlog``, PX4 ``.ulg``): one to four edits, each a
bit flip, a cut (truncation), a range removed, a range copied elsewhere, or a range overwritten
(with noise, zeros or 0xFF). CSV dumps: edits of rows and cells (a numeric field set to a huge,
negative, NaN, infinite or non-numeric value; TimeUS set to 2^63 - 1 and its kin; rows removed,
duplicated or swapped), of the header (a column renamed, dropped or duplicated; the header line
lost or replaced), and a byte edit as for the binary logs.

Each edit is a small dataclass, so a failing example prints as the edits that made it. Places
are shares of the file (0..1), so an edit stays meaningful whatever the edits before it did to
the length. The seeds are the real files, cut to a part that imports in about a second where
the whole file takes longer (:func:`seed_bytes`): mutants of that part still meet every record
kind the file has.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hypothesis import strategies as st

CSV_DIR = "flights/arduplane_p23_csv"
CSV_ROWS = 600
"""GPS rows of the ArduPlane dump kept in the CSV seed (2 min of flight at 5 Hz)."""
BINARY_SEEDS = {
    # name in the shared data -> share of the file kept
    "flights/dronekit_la_log171.bin": 0.45,
    "flights/uavlogviewer_vtol.tlog": 0.3,
    "flights/sample_px4_events.ulg": 1.0,
}
DATAFLASH_RECORD_START = b"\xa3\x95"

NUMBERS = (
    str(2**63 - 1),
    str(2**64 - 1),
    str(-(2**63)),
    "-1",
    "0",
    "1e30",
    "-1e30",
    "1e308",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "",
    "abc",
    "0x10",
    " 12 ",
    "1,5",
    "9" * 40,
)
"""Values a damaged or hand-edited dump may hold in a numeric cell."""
TIMES_US = (str(2**63 - 1), str(2**64 - 1), "-1", "0", "1e30", "nan", "9" * 25)


def seed_bytes(shared_data: Path, name: str) -> bytes:
    """The seed of a binary log: its first ``BINARY_SEEDS[name]`` share (a DataFlash log cut at
    a record start)."""
    data = (shared_data / name).read_bytes()
    share = BINARY_SEEDS[name]
    if share >= 1.0:
        return data
    cut = int(len(data) * share)
    if name.endswith(".bin"):
        cut = data.find(DATAFLASH_RECORD_START, cut)
    return data[:cut]


def csv_seeds(shared_data: Path) -> tuple[str, str]:
    """(GPS dump, POS dump) of the ArduPlane flight: the first ``CSV_ROWS`` GPS rows and the POS
    rows of the same time span."""
    folder = shared_data / CSV_DIR
    gps = (folder / "bin_parser_GPS.csv").read_text().splitlines(keepends=True)[: CSV_ROWS + 1]
    last_us = int(gps[-1].split(",")[gps[0].split(",").index("TimeUS")])
    pos = (folder / "bin_parser_POS.csv").read_text().splitlines(keepends=True)
    at = pos[0].split(",").index("TimeUS")
    kept = [pos[0]] + [row for row in pos[1:] if int(row.split(",")[at]) <= last_us]
    return "".join(gps), "".join(kept)


# --- byte edits ------------------------------------------------------------------------------


def _at(data: bytes | list, share: float) -> int:
    return min(int(len(data) * share), max(0, len(data) - 1))


@dataclass(frozen=True)
class Flip:
    share: float
    bit: int

    def __call__(self, data: bytes) -> bytes:
        if not data:
            return data
        i = _at(data, self.share)
        return data[:i] + bytes([data[i] ^ (1 << self.bit)]) + data[i + 1 :]


@dataclass(frozen=True)
class Cut:
    share: float

    def __call__(self, data: bytes) -> bytes:
        return data[: int(len(data) * self.share)]


@dataclass(frozen=True)
class Remove:
    share: float
    length: int

    def __call__(self, data: bytes) -> bytes:
        i = _at(data, self.share)
        return data[:i] + data[i + self.length :]


@dataclass(frozen=True)
class Copy:
    share: float
    length: int
    to_share: float

    def __call__(self, data: bytes) -> bytes:
        i, j = _at(data, self.share), _at(data, self.to_share)
        return data[:j] + data[i : i + self.length] + data[j:]


@dataclass(frozen=True)
class Overwrite:
    share: float
    fill: bytes

    def __call__(self, data: bytes) -> bytes:
        i = _at(data, self.share)
        return data[:i] + self.fill[: len(data) - i] + data[i + len(self.fill) :]


shares = st.floats(min_value=0.0, max_value=1.0)
byte_edits = st.one_of(
    st.builds(Flip, shares, st.integers(0, 7)),
    st.builds(Cut, shares),
    st.builds(Remove, shares, st.integers(1, 4096)),
    st.builds(Copy, shares, st.integers(1, 4096), shares),
    st.builds(
        Overwrite,
        shares,
        st.one_of(
            st.binary(min_size=1, max_size=64),
            st.integers(1, 512).map(bytes),
            st.integers(1, 512).map(lambda n: b"\xff" * n),
        ),
    ),
)
binary_edits = st.lists(byte_edits, min_size=1, max_size=4)


def mutated(data: bytes, edits: list) -> bytes:
    for edit in edits:
        data = edit(data)
    return data


# --- CSV edits: on rows of cells, the header first ----------------------------------------------

Rows = list[list[str]]


def _row(rows: Rows, share: float) -> list[str]:
    return rows[1 + _at(rows[1:], share)]


@dataclass(frozen=True)
class SetCell:
    share: float
    column: int
    value: str

    def __call__(self, rows: Rows) -> None:
        if len(rows) > 1 and (cells := _row(rows, self.share)):
            cells[self.column % len(cells)] = self.value


@dataclass(frozen=True)
class SetTime:
    share: float
    value: str

    def __call__(self, rows: Rows) -> None:
        if len(rows) > 1 and "TimeUS" in rows[0]:
            cells = _row(rows, self.share)
            at = rows[0].index("TimeUS")
            if at < len(cells):
                cells[at] = self.value


@dataclass(frozen=True)
class EditRows:
    kind: str  # remove, duplicate, swap
    share: float
    count: int
    to_share: float

    def __call__(self, rows: Rows) -> None:
        if len(rows) < 2:
            return
        i, j = 1 + _at(rows[1:], self.share), 1 + _at(rows[1:], self.to_share)
        if self.kind == "remove":
            del rows[i : i + self.count]
        elif self.kind == "duplicate":
            rows[j:j] = [list(r) for r in rows[i : i + self.count]]
        else:
            rows[i], rows[j] = rows[j], rows[i]


@dataclass(frozen=True)
class EditHeader:
    kind: str  # rename, drop, duplicate, lose, replace
    column: int
    name: str

    def __call__(self, rows: Rows) -> None:
        header = rows[0]
        if not header:
            return
        at = self.column % len(header)
        if self.kind == "rename":
            header[at] = self.name
        elif self.kind == "drop":
            del header[at]
        elif self.kind == "duplicate":
            header[at] = header[(at + 1) % len(header)]
        elif self.kind == "lose":
            del rows[0]
        else:
            rows[0] = [self.name]


csv_row_edits = st.one_of(
    st.builds(
        SetCell,
        shares,
        st.integers(0, 40),
        st.one_of(
            st.sampled_from(NUMBERS),
            st.floats().map(repr),
            st.integers(-(2**70), 2**70).map(str),
        ),
    ),
    st.builds(SetTime, shares, st.sampled_from(TIMES_US)),
    st.builds(
        EditRows,
        st.sampled_from(["remove", "duplicate", "swap"]),
        shares,
        st.integers(1, 50),
        shares,
    ),
    st.builds(
        EditHeader,
        st.sampled_from(["rename", "drop", "duplicate", "lose", "replace"]),
        st.integers(0, 40),
        st.sampled_from(["", "timeus", "Lat ", "x", "\x00", "Status,Status"]),
    ),
)
csv_edits = st.tuples(
    st.lists(csv_row_edits, min_size=1, max_size=4), st.lists(byte_edits, max_size=1)
)


def csv_mutated(text: str, row_edits: list, edits: list) -> bytes:
    """``text`` with the row and header edits, then the byte edits."""
    rows = [line.split(",") for line in text.split("\n")]
    ends_with_newline = rows[-1] == [""]
    if ends_with_newline:
        rows.pop()
    for edit in row_edits:
        if rows:
            edit(rows)
    body = "\n".join(",".join(cells) for cells in rows) + ("\n" if ends_with_newline else "")
    return mutated(body.encode(), edits)
