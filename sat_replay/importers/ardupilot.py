"""ArduPilot logs: DataFlash binary (``.bin``, :mod:`~sat_replay.importers.dataflash`), MAVLink
telemetry (``.tlog``, :mod:`~sat_replay.importers.tlog`), both through pymavlink, and DataFlash
CSV dumps as ``mavlogdump.py --format csv`` writes them (:mod:`~sat_replay.importers.csv_dump`).

What is read (``gps`` position source / ``nav`` position source):

=============== =================================== ======================== ==================
format          position fixes                      heading (attitude yaw)   modes, mission
=============== =================================== ======================== ==================
DataFlash .bin  GPS (instance 0) / POS              ATT.Yaw                  MODE; CMD; MSG
MAVLink .tlog   GPS_RAW_INT / GLOBAL_POSITION_INT   ATTITUDE.yaw             HEARTBEAT;
                                                                             MISSION_ITEM(_INT),
                                                                             MISSION_CURRENT,
                                                                             ..._REACHED;
                                                                             STATUSTEXT
CSV dump        <name>GPS<...>.csv / sibling POS    (none: GPS course)       (none)
=============== =================================== ======================== ==================

The format is told by the file's first bytes, not its name: a DataFlash log starts with the FMT
header bytes 0xA3 0x95, a .tlog with an 8-byte timestamp and then a MAVLink v1 (0xFE) or v2
(0xFD) start byte; a ``.csv`` is a dump. A ``.bin``, ``.tlog`` or ``.csv`` whose bytes are of
another format is refused with a message saying what the file looks like; a ``.bin`` or
``.tlog`` whose first bytes are of no known format is read as its name says (a log damaged at
its start).

A corrupt or truncated file is read as far as it goes: the bytes no record covers (corrupt
data, a record cut off at the end) and the messages with a bad checksum are reported in
``ImportedFlight.skipped``. pymavlink's own warnings (on stdout/stderr) are captured, not shown.
"""

from __future__ import annotations

from pathlib import Path

from sat_replay.importers import dataflash, tlog
from sat_replay.importers.base import DEFAULT_MAX_SPEED_MPS, ImportedFlight
from sat_replay.importers.csv_dump import read_csv_dump
from sat_replay.importers.errors import FlightLogNotFoundError, UnreadableFlightLogError

POSITION_SOURCES = ("gps", "nav")
FORMAT_OF_SUFFIX = {".bin": "dataflash-bin", ".tlog": "mavlink-tlog", ".csv": "dataflash-csv"}
"""The format a file's name promises (other suffixes promise nothing)."""
_FORMAT_NAMES = {
    "dataflash-bin": ("a DataFlash .bin", ".bin"),
    "mavlink-tlog": ("a MAVLink .tlog", ".tlog"),
    "dataflash-csv": ("a mavlogdump CSV dump", ".csv"),
}
_OTHER_MAGIC = {
    b"ULog": "a PX4 ULog (import it as px4)",
    b"\x89MCAP": "an MCAP file",
}


def detect_format(path: Path) -> str:
    """``dataflash-bin``, ``mavlink-tlog`` or ``dataflash-csv``, from the first bytes (see the
    module docstring). Raises UnreadableFlightLogError, saying what the file looks like, when
    the bytes are of no ArduPilot format or of another one than the suffix names."""
    with open(path, "rb") as f:
        head = f.read(16)
    found = sniff_format(head)
    promised = FORMAT_OF_SUFFIX.get(path.suffix.lower())
    if found is None and promised == "dataflash-csv":
        return promised
    if found is None and promised in ("mavlink-tlog", "dataflash-bin") and not _other_format(head):
        return promised  # a log damaged at its start: its reader says what it skips
    if found is None:
        raise UnreadableFlightLogError(
            path,
            f"not an ArduPilot log: {describe_bytes(head)}; expected a DataFlash .bin "
            "(starting A3 95), a MAVLink .tlog or a mavlogdump CSV dump (.csv)",
        )
    if promised is not None and promised != found:
        name, suffix = _FORMAT_NAMES[found]
        raise UnreadableFlightLogError(
            path,
            f"{describe_bytes(head)}, so {name} and not {_FORMAT_NAMES[promised][0]} as its name "
            f"says: rename it to {path.stem}{suffix}",
        )
    return found


def sniff_format(head: bytes) -> str | None:
    """The binary format of a file from its first bytes: ``dataflash-bin``, ``mavlink-tlog``
    or None."""
    if head.startswith(dataflash.MAGIC):
        return "dataflash-bin"
    if len(head) > tlog.TIMESTAMP_BYTES and head[tlog.TIMESTAMP_BYTES] in (
        tlog.MAVLINK_V1_START,
        tlog.MAVLINK_V2_START,
    ):
        return "mavlink-tlog"
    return None


def describe_bytes(head: bytes) -> str:
    """What a file's first bytes look like, for a message."""
    if head.startswith(dataflash.MAGIC):
        return "it starts with the DataFlash FMT header bytes A3 95"
    start = head[tlog.TIMESTAMP_BYTES] if len(head) > tlog.TIMESTAMP_BYTES else None
    if start in (tlog.MAVLINK_V1_START, tlog.MAVLINK_V2_START):
        version = 1 if start == tlog.MAVLINK_V1_START else 2
        return f"it has a MAVLink v{version} start byte {start:02X} after an 8-byte tlog timestamp"
    return _other_format(head) or f"it starts with bytes {head[:4].hex(' ').upper()}"


def _other_format(head: bytes) -> str | None:
    """What the first bytes are when they are of a known kind that no ArduPilot reader reads."""
    if not head:
        return "the file is empty"
    for magic, what in _OTHER_MAGIC.items():
        if head.startswith(magic):
            return f"it looks like {what}"
    if all(32 <= b < 127 or b in b"\t\r\n" for b in head):
        return "it is text"
    return None


def read_ardupilot(
    path: str | Path,
    *,
    position_source: str = "gps",
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS,
) -> ImportedFlight:
    """Read an ArduPilot log (format detected, see :func:`detect_format`).

    ``position_source``: ``gps`` (the receiver's fixes) or ``nav`` (the autopilot's position
    estimate: POS, GLOBAL_POSITION_INT). Raises FlightLogNotFoundError, UnreadableFlightLogError
    or NoPositionError (all SatReplayError) naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise FlightLogNotFoundError(path)
    if position_source not in POSITION_SOURCES:
        raise ValueError(f"position_source must be one of {POSITION_SOURCES}")
    reader = {
        "dataflash-bin": dataflash.read_dataflash,
        "mavlink-tlog": tlog.read_tlog,
        "dataflash-csv": read_csv_dump,
    }[detect_format(path)]
    return reader(path, position_source, max_speed_mps)
