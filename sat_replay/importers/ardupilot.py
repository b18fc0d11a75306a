"""ArduPilot logs: DataFlash binary (``.bin``), MAVLink telemetry (``.tlog``), both through
pymavlink, and DataFlash CSV dumps as ``mavlogdump.py --format csv`` writes them.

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

Boot time: DataFlash ``TimeUS`` (or, in logs before Copter 3.4 / Plane 3.5, ``T`` in GPS and
``TimeMS`` elsewhere, ms), MAVLink ``time_boot_ms`` and GPS_RAW_INT ``time_usec`` (ArduPilot
sends the fix's boot time there). Records without a time of their own (HEARTBEAT, mission
messages, old MSG) take the time of the last timed record before them in the file.
GPS time: DataFlash GWk/GMS (old: Week/TimeMS), converted to UTC with the leap seconds;
MAVLink SYSTEM_TIME (time_unix_usec against time_boot_ms).

A corrupt or truncated file is read as far as it goes: the bytes no record covers (corrupt
data, a record cut off at the end) and the messages with a bad checksum are reported in
``ImportedFlight.skipped``. pymavlink's own warnings (on stdout/stderr) are captured, not shown.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import statistics
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sat_replay.importers.base import (
    DEFAULT_MAX_SPEED_MPS,
    ImportedFlight,
    LogText,
    MissionItem,
    MissionProgress,
    ModeChange,
    PositionRecords,
    build_flight,
    command_name,
    dedupe_mission_items,
    fill_motion_from,
    fill_times,
    gps_to_unix_s,
    position_records,
)
from sat_replay.importers.errors import (
    FlightLogNotFoundError,
    NoPositionError,
    UnreadableFlightLogError,
)

KIND = "ardupilot"
POSITION_SOURCES = ("gps", "nav")
DATAFLASH_MAGIC = b"\xa3\x95"
_VEHICLE_TEXT = re.compile(
    r"(ArduPlane|ArduCopter|APM:Copter|APM:Plane|ArduRover|APM:Rover|"
    r"ArduSub|Rover|Blimp|AntennaTracker)\S*\s+V?\S+"
)
_MAV_AUTOPILOT_INVALID = 8
_MAV_TYPE_GCS = 6
_UINT16_UNKNOWN = 65535


def detect_format(path: Path) -> str:
    """``dataflash-bin``, ``mavlink-tlog`` or ``dataflash-csv``, from the suffix, else from the
    first bytes. Raises UnreadableFlightLogError for anything else."""
    suffix = path.suffix.lower()
    if suffix in (".bin", ".log") and _starts_with(path, DATAFLASH_MAGIC):
        return "dataflash-bin"
    if suffix == ".tlog":
        return "mavlink-tlog"
    if suffix == ".csv":
        return "dataflash-csv"
    if _starts_with(path, DATAFLASH_MAGIC):
        return "dataflash-bin"
    with open(path, "rb") as f:
        head = f.read(9)
    if len(head) == 9 and head[8] in (0xFE, 0xFD):
        return "mavlink-tlog"
    raise UnreadableFlightLogError(
        path,
        "not an ArduPilot log: expected a DataFlash .bin (starting A3 95), a MAVLink .tlog or a "
        "mavlogdump CSV dump (.csv)",
    )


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
    log_format = detect_format(path)
    reader = {
        "dataflash-bin": _read_dataflash_bin,
        "mavlink-tlog": _read_tlog,
        "dataflash-csv": _read_dataflash_csv,
    }[log_format]
    return reader(path, position_source, max_speed_mps)


# --- helpers --------------------------------------------------------------------------------


def _starts_with(path: Path, magic: bytes) -> bool:
    with open(path, "rb") as f:
        return f.read(len(magic)) == magic


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence what pymavlink prints: it reports corrupt bytes one line per byte, from Python
    and from its C indexer (hence the file-descriptor redirection). What was skipped is
    reported from the record coverage instead (:func:`_gaps`)."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:  # no standard streams to silence
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            yield
        return
    try:
        with open(os.devnull, "wb") as sink:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            with (
                contextlib.redirect_stdout(io.StringIO()),
                contextlib.redirect_stderr(io.StringIO()),
            ):
                yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


def _gaps(starts: np.ndarray, lengths: np.ndarray, size: int) -> tuple[int, int, int, int]:
    """Bytes of [0, size) covered by no record [start, start + length): (bytes, places, first
    place, bytes of a record cut off by the end of the file)."""
    if len(starts) == 0:
        return size, 1 if size else 0, 0, 0
    order = np.argsort(starts, kind="stable")
    s, ln = starts[order], lengths[order]
    ends = s + ln
    cut = int(max(0, ends[-1] - size))
    reach = np.maximum.accumulate(ends)
    holes_start = np.concatenate([[0], reach[:-1]])
    holes = np.clip(s - holes_start, 0, None)
    gap_bytes = int(holes.sum())
    places = int(np.count_nonzero(holes))
    first = int(holes_start[np.flatnonzero(holes)[0]]) if places else 0
    if reach[-1] < size:
        gap_bytes += size - int(reach[-1])
        places += 1
        if places == 1:
            first = int(reach[-1])
    return gap_bytes, places, first, cut


def _gap_notes(what: str, size: int, gaps: tuple[int, int, int, int]) -> list[str]:
    gap_bytes, places, first, cut = gaps
    notes = []
    if cut:
        notes.append(
            f"the file ends inside a {what} record ({cut} bytes missing): that record is skipped"
        )
    if gap_bytes:
        notes.append(
            f"{gap_bytes} bytes that are no {what} record skipped ({places} place(s), "
            f"the first at byte {first} of {size})"
        )
    return notes


def _vehicle_from(texts: list[LogText]) -> str:
    for text in texts:
        match = _VEHICLE_TEXT.search(text.text)
        if match:
            return match.group(0)
    return ""


def _level_of_severity(severity: int) -> str:
    """MAV_SEVERITY (0 emergency ... 7 debug) to an event level."""
    if severity <= 3:
        return "error"
    return "warning" if severity == 4 else "info"


# --- DataFlash binary -----------------------------------------------------------------------


def _dataflash_boot_s(msg: Any, fields: tuple[str, ...]) -> float:
    """Boot time (s) of a DataFlash record, NaN for a record without one."""
    if "TimeUS" in fields:
        return float(msg.TimeUS) * 1e-6
    if msg.get_type() in ("GPS", "GPS2") and "T" in fields:
        return float(msg.T) * 1e-3  # old GPS: TimeMS is the GPS time of week, T the boot ms
    if "TimeMS" in fields and msg.get_type() not in ("GPS", "GPS2"):
        return float(msg.TimeMS) * 1e-3
    return math.nan


def _read_dataflash_bin(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
    with _quiet():
        try:
            from pymavlink import DFReader

            reader = DFReader.DFReader_binary(str(path), zero_time_base=False)
        except Exception as exc:  # pymavlink raises bare exceptions on garbage
            raise UnreadableFlightLogError(path, f"not a readable DataFlash log ({exc})") from None
    skipped = _gap_notes("DataFlash", reader.data_len, _dataflash_coverage(reader))
    types = ["GPS", "ATT", "MODE", "CMD", "MSG"] + (["POS"] if position_source == "nav" else [])
    rows: dict[str, list[tuple[float, Any]]] = {t: [] for t in types}
    fields: dict[str, tuple[str, ...]] = {}
    mode_names: list[str] = []
    last_boot = math.nan
    with _quiet():
        while True:
            try:
                msg = reader.recv_match(type=types)
            except Exception as exc:
                skipped.append(f"stopped reading at byte {reader.offset}: {exc}")
                break
            if msg is None:
                break
            mtype = msg.get_type()
            if mtype not in fields:
                fields[mtype] = tuple(msg.get_fieldnames())
            boot = _dataflash_boot_s(msg, fields[mtype])
            if math.isfinite(boot):
                last_boot = boot
            else:
                boot = last_boot
            rows[mtype].append((boot, msg))
            if mtype == "MODE":
                mode_names.append(str(getattr(reader, "flightmode", "") or ""))
    texts = [
        LogText(t, str(m.Message))
        for t, m in zip(
            fill_times([t for t, _ in rows["MSG"]]), (m for _, m in rows["MSG"]), strict=True
        )
    ]
    gps, notes = _dataflash_gps(rows["GPS"], fields.get("GPS", ()))
    if position_source == "nav":
        records = fill_motion_from(_dataflash_pos(rows["POS"]), gps)
        what = "navigation positions (DataFlash POS)"
    else:
        records = gps
        what = "GPS fixes (DataFlash GPS)"
    att = rows["ATT"]
    attitude = None
    if att:
        from sat_replay.importers.base import AttitudeSamples

        attitude = AttitudeSamples(
            "ATT",
            np.array([t for t, _ in att]),
            np.radians(np.array([float(m.Yaw) for _, m in att])),
        )
    modes = tuple(
        ModeChange(t, name or f"MODE {_mode_number(m)}", _mode_number(m))
        for (t, m), name in zip(rows["MODE"], mode_names, strict=True)
    )
    items = [_dataflash_cmd(t, m, fields["CMD"]) for t, m in rows["CMD"]]
    return build_flight(
        kind=KIND,
        log_format="dataflash-bin",
        path=path,
        records=records,
        max_speed_mps=max_speed_mps,
        what=what,
        vehicle=_vehicle_from(texts),
        attitude=attitude,
        modes=_fill_mode_times(modes),
        mission_items=dedupe_mission_items(items),
        texts=tuple(texts),
        skipped=tuple(skipped),
        input_files=(path,),
        notes=tuple(notes),
    )


def _fill_mode_times(modes: tuple[ModeChange, ...]) -> tuple[ModeChange, ...]:
    times = fill_times([m.boot_s for m in modes])
    return tuple(ModeChange(t, m.name, m.number) for t, m in zip(times, modes, strict=True))


def _mode_number(msg: Any) -> int | None:
    for name in ("ModeNum", "Mode"):
        value = getattr(msg, name, None)
        if isinstance(value, int | float) and not isinstance(value, bool):
            return int(value)
    return None


def _dataflash_coverage(reader: Any) -> tuple[int, int, int, int]:
    starts, lengths = [], []
    for mtype, offsets in enumerate(reader.offsets):
        if offsets and mtype in reader.formats:
            starts.append(np.asarray(offsets, dtype=np.int64))
            lengths.append(np.full(len(offsets), reader.formats[mtype].len, dtype=np.int64))
    if not starts:
        return _gaps(np.empty(0, np.int64), np.empty(0, np.int64), reader.data_len)
    return _gaps(np.concatenate(starts), np.concatenate(lengths), reader.data_len)


def _dataflash_gps(
    rows: list[tuple[float, Any]], fields: tuple[str, ...]
) -> tuple[PositionRecords, list[str]]:
    """GPS records of receiver instance 0 (the first GPS); a note on the others."""
    notes = []
    instances = Counter(int(getattr(m, "I", 0)) for _, m in rows) if "I" in fields else Counter()
    if len(instances) > 1:
        others = ", ".join(f"instance {i}: {n}" for i, n in sorted(instances.items()) if i)
        notes.append(f"GPS receiver instance 0 imported; other receivers ignored ({others})")
        rows = [(t, m) for t, m in rows if int(m.I) == 0]
    new_style = "GWk" in fields
    week = np.array([float(m.GWk if new_style else getattr(m, "Week", 0)) for _, m in rows])
    tow_ms = np.array([float(m.GMS if new_style else getattr(m, "TimeMS", 0)) for _, m in rows])
    records = position_records(
        "gps",
        "GPS",
        [t for t, _ in rows],
        [m.Lat for _, m in rows],
        [m.Lng for _, m in rows],
        [m.Alt for _, m in rows],
        fix_ok=[int(m.Status) >= 3 for _, m in rows],
        ground_speed_mps=[m.Spd for _, m in rows],
        course_rad=np.radians([float(m.GCrs) for _, m in rows]),
        gps_unix_s=gps_to_unix_s(week, tow_ms) if rows else [],
    )
    return records, notes


def _dataflash_pos(rows: list[tuple[float, Any]]) -> PositionRecords:
    return position_records(
        "nav",
        "POS",
        [t for t, _ in rows],
        [m.Lat for _, m in rows],
        [m.Lng for _, m in rows],
        [m.Alt for _, m in rows],
    )


def _dataflash_cmd(boot_s: float, msg: Any, fields: tuple[str, ...]) -> MissionItem:
    command = int(msg.CId)
    lat, lon = float(msg.Lat), float(msg.Lng)
    has_position = not (lat == 0.0 and lon == 0.0)
    return MissionItem(
        boot_s=boot_s if math.isfinite(boot_s) else 0.0,
        seq=int(msg.CNum),
        command=command,
        command_name=command_name(command),
        latitude_deg=lat if has_position else None,
        longitude_deg=lon if has_position else None,
        altitude_m=float(msg.Alt) if has_position else None,
        frame=int(msg.Frame) if "Frame" in fields else None,
        params=tuple(float(getattr(msg, f"Prm{i}")) for i in range(1, 5)),
        total=int(msg.CTot),
    )


# --- MAVLink telemetry log ------------------------------------------------------------------

_TLOG_TYPES = [
    "ATTITUDE",
    "HEARTBEAT",
    "MISSION_ITEM",
    "MISSION_ITEM_INT",
    "MISSION_CURRENT",
    "MISSION_ITEM_REACHED",
    "STATUSTEXT",
    "SYSTEM_TIME",
]


def _read_tlog(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
    from pymavlink import mavutil

    pos_types = ["GPS_RAW_INT"] + (["GLOBAL_POSITION_INT"] if position_source == "nav" else [])
    size = path.stat().st_size
    with _quiet():
        try:
            conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
        except Exception as exc:
            raise UnreadableFlightLogError(path, f"not a readable MAVLink log ({exc})") from None
    skipped = _gap_notes("MAVLink", size, _tlog_coverage(path))
    messages: list[tuple[float, Any]] = []
    last_boot = math.nan
    with _quiet():
        while True:
            try:
                msg = conn.recv_match(type=pos_types + _TLOG_TYPES)
            except Exception as exc:
                skipped.append(f"stopped reading: {exc}")
                break
            if msg is None:
                break
            boot_ms = getattr(msg, "time_boot_ms", None)
            if boot_ms is not None:
                last_boot = boot_ms * 1e-3
            messages.append((last_boot, msg))
    errors = int(getattr(conn.mav, "total_receive_errors", 0))
    if errors:
        skipped.append(f"{errors} MAVLink message(s) with a bad checksum skipped")
    with contextlib.suppress(Exception):
        conn.close()
    vehicle_id = _vehicle_system(messages)
    if vehicle_id is None:
        raise NoPositionError(path, "no GPS_RAW_INT message from a vehicle: nothing to import")
    own = [(t, m) for t, m in messages if m.get_srcSystem() == vehicle_id]
    by_type: dict[str, list[tuple[float, Any]]] = {}
    for t, m in own:
        by_type.setdefault(m.get_type(), []).append((t, m))
    utc_offset_s = _unix_minus_boot_s(by_type.get("SYSTEM_TIME", []))
    gps = _tlog_gps(by_type.get("GPS_RAW_INT", []), utc_offset_s)
    if position_source == "nav":
        records = fill_motion_from(
            _tlog_global_position(by_type.get("GLOBAL_POSITION_INT", []), utc_offset_s), gps
        )
        what = "navigation positions (MAVLink GLOBAL_POSITION_INT)"
    else:
        records, what = gps, "GPS fixes (MAVLink GPS_RAW_INT)"
    attitude = None
    if by_type.get("ATTITUDE"):
        from sat_replay.importers.base import AttitudeSamples

        att = by_type["ATTITUDE"]
        attitude = AttitudeSamples(
            "ATTITUDE",
            np.array([m.time_boot_ms * 1e-3 for _, m in att]),
            np.array([float(m.yaw) for _, m in att]),
        )
    texts = [
        LogText(t, str(m.text), _level_of_severity(int(m.severity)))
        for t, m in by_type.get("STATUSTEXT", [])
    ]
    items = [
        _tlog_item(t, m)
        for t, m in messages
        if m.get_type() in ("MISSION_ITEM", "MISSION_ITEM_INT")
        and (m.get_srcSystem() == vehicle_id or getattr(m, "target_system", None) == vehicle_id)
    ]
    # A radio link delivers late packets out of order (this QuadPlane log has a fix 1 s late):
    # telemetry is put back in the autopilot's time order before the checks.
    return build_flight(
        kind=KIND,
        log_format="mavlink-tlog",
        path=path,
        records=records.take(np.argsort(records.boot_s, kind="stable")),
        max_speed_mps=max_speed_mps,
        what=what,
        vehicle=_vehicle_from(texts),
        attitude=attitude,
        modes=_fill_mode_times(_tlog_modes(by_type.get("HEARTBEAT", []))),
        mission_items=dedupe_mission_items(_fill_item_times(items)),
        mission_progress=_tlog_progress(by_type),
        texts=tuple(
            LogText(t, x.text, x.level)
            for t, x in zip(fill_times([x.boot_s for x in texts]), texts, strict=True)
        ),
        skipped=tuple(skipped),
        input_files=(path,),
        notes=(f"vehicle MAVLink system {vehicle_id}",),
    )


def _vehicle_system(messages: list[tuple[float, Any]]) -> int | None:
    """The first vehicle's system id: the first HEARTBEAT of an autopilot that is not a ground
    station, else the most common sender of GPS_RAW_INT."""
    for _, m in messages:
        if (
            m.get_type() == "HEARTBEAT"
            and m.autopilot != _MAV_AUTOPILOT_INVALID
            and m.type != _MAV_TYPE_GCS
        ):
            return int(m.get_srcSystem())
    senders = Counter(m.get_srcSystem() for _, m in messages if m.get_type() == "GPS_RAW_INT")
    return senders.most_common(1)[0][0] if senders else None


def _tlog_coverage(path: Path) -> tuple[int, int, int, int]:
    """The framing of a .tlog (8-byte timestamp, then a MAVLink v1 or v2 packet), scanned the
    way pymavlink's indexer does, to find the bytes that are no packet."""
    data = path.read_bytes()
    size = len(data)
    starts, lengths = [], []
    ofs = 0
    while ofs + 8 + 6 < size:
        marker = data[ofs + 8]
        payload = data[ofs + 9]
        if marker == 0xFE:
            length = 8 + 8 + payload
        elif marker == 0xFD:
            length = 8 + 12 + payload + (13 if data[ofs + 10] & 0x01 else 0)
        else:
            ofs += 1
            continue
        starts.append(ofs)
        lengths.append(length)
        ofs += length
    return _gaps(np.asarray(starts, dtype=np.int64), np.asarray(lengths, dtype=np.int64), size)


def _unix_minus_boot_s(rows: list[tuple[float, Any]]) -> float:
    """UTC Unix time minus boot time (s), the median over SYSTEM_TIME with a UTC set; NaN if
    none."""
    diffs = [m.time_unix_usec * 1e-6 - m.time_boot_ms * 1e-3 for _, m in rows if m.time_unix_usec]
    return statistics.median(diffs) if diffs else math.nan


def _tlog_gps(rows: list[tuple[float, Any]], utc_offset_s: float) -> PositionRecords:
    boot = np.array([m.time_usec * 1e-6 for _, m in rows])
    vel = np.array([float(m.vel) for _, m in rows])
    cog = np.array([float(m.cog) for _, m in rows])
    return position_records(
        "gps",
        "GPS_RAW_INT",
        boot,
        [m.lat * 1e-7 for _, m in rows],
        [m.lon * 1e-7 for _, m in rows],
        [m.alt * 1e-3 for _, m in rows],
        fix_ok=[int(m.fix_type) >= 3 for _, m in rows],
        ground_speed_mps=np.where(vel == _UINT16_UNKNOWN, math.nan, vel * 0.01),
        course_rad=np.where(cog == _UINT16_UNKNOWN, math.nan, np.radians(cog * 0.01)),
        gps_unix_s=boot + utc_offset_s,
    )


def _tlog_global_position(rows: list[tuple[float, Any]], utc_offset_s: float) -> PositionRecords:
    boot = np.array([m.time_boot_ms * 1e-3 for _, m in rows])
    vn = np.array([m.vx * 0.01 for _, m in rows])
    ve = np.array([m.vy * 0.01 for _, m in rows])
    return position_records(
        "nav",
        "GLOBAL_POSITION_INT",
        boot,
        [m.lat * 1e-7 for _, m in rows],
        [m.lon * 1e-7 for _, m in rows],
        [m.alt * 1e-3 for _, m in rows],
        ground_speed_mps=np.hypot(vn, ve),
        course_rad=np.mod(np.arctan2(ve, vn), 2.0 * math.pi),
        gps_unix_s=boot + utc_offset_s,
    )


def _tlog_modes(rows: list[tuple[float, Any]]) -> tuple[ModeChange, ...]:
    from pymavlink import mavutil

    modes = []
    previous = None
    for t, m in rows:
        if m.autopilot == _MAV_AUTOPILOT_INVALID or m.type == _MAV_TYPE_GCS:
            continue
        name = mavutil.mode_string_v10(m)
        if name != previous:
            modes.append(ModeChange(t, name, int(m.custom_mode)))
            previous = name
    return tuple(modes)


def _tlog_item(boot_s: float, m: Any) -> MissionItem:
    scale = 1e-7 if m.get_type() == "MISSION_ITEM_INT" else 1.0
    lat, lon = float(m.x) * scale, float(m.y) * scale
    has_position = not (lat == 0.0 and lon == 0.0)
    return MissionItem(
        boot_s=boot_s,
        seq=int(m.seq),
        command=int(m.command),
        command_name=command_name(int(m.command)),
        latitude_deg=lat if has_position else None,
        longitude_deg=lon if has_position else None,
        altitude_m=float(m.z) if has_position else None,
        frame=int(m.frame),
        params=(float(m.param1), float(m.param2), float(m.param3), float(m.param4)),
    )


def _fill_item_times(items: list[MissionItem]) -> list[MissionItem]:
    from dataclasses import replace

    times = fill_times([i.boot_s for i in items])
    return [replace(i, boot_s=t) for i, t in zip(items, times, strict=True)]


def _tlog_progress(by_type: dict[str, list[tuple[float, Any]]]) -> tuple[MissionProgress, ...]:
    progress = []
    current = None
    for t, m in by_type.get("MISSION_CURRENT", []):
        if m.seq != current:
            progress.append(MissionProgress(t, "current", int(m.seq)))
            current = m.seq
    progress.extend(
        MissionProgress(t, "reached", int(m.seq))
        for t, m in by_type.get("MISSION_ITEM_REACHED", [])
    )
    progress.sort(key=lambda p: p.boot_s if math.isfinite(p.boot_s) else -math.inf)
    times = fill_times([p.boot_s for p in progress])
    return tuple(MissionProgress(t, p.what, p.seq) for t, p in zip(times, progress, strict=True))


# --- DataFlash CSV dumps --------------------------------------------------------------------

_GPS_COLUMNS = ("TimeUS", "Status", "Lat", "Lng", "Alt", "Spd", "GCrs")
_POS_COLUMNS = ("TimeUS", "Lat", "Lng", "Alt")


def sibling_csv(path: Path, want: str) -> Path | None:
    """The CSV dump of message ``want`` (GPS or POS) beside ``path``: its name with the last
    ``GPS``/``POS`` replaced (``bin_parser_GPS.csv`` -> ``bin_parser_POS.csv``)."""
    name = path.name
    for have in ("GPS", "POS"):
        at = name.rfind(have)
        if at >= 0:
            candidate = path.with_name(name[:at] + want + name[at + len(have) :])
            return candidate if candidate != path and candidate.is_file() else None
    return None


def _read_csv_columns(path: Path, required: tuple[str, ...]) -> tuple[pl.DataFrame, int]:
    """The dump's columns as floats (unparsable cells are NaN) and the count of rows that had
    an unparsable or missing required cell."""
    try:
        frame = pl.read_csv(path, infer_schema=False, truncate_ragged_lines=True)
    except (pl.exceptions.PolarsError, OSError, UnicodeDecodeError) as exc:
        raise UnreadableFlightLogError(path, f"not a readable CSV dump ({exc})") from None
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise UnreadableFlightLogError(
            path,
            f"not a mavlogdump CSV of this message: no column(s) {', '.join(missing)} "
            f"(has: {', '.join(frame.columns[:12])})",
        )
    numeric = frame.select(
        pl.col(c).str.strip_chars().cast(pl.Float64, strict=False).fill_null(math.nan)
        for c in frame.columns
        if c in required or c in ("I", "GMS", "GWk", "U")
    )
    bad = int(numeric.select(pl.any_horizontal(pl.col(c).is_nan() for c in required).sum()).item())
    return numeric, bad


def _csv_gps(path: Path) -> tuple[PositionRecords, list[str]]:
    frame, bad = _read_csv_columns(path, _GPS_COLUMNS)
    notes = [f"{bad} row(s) of {path.name} have unreadable cells"] if bad else []
    if "I" in frame.columns:
        instances = frame["I"].value_counts()
        if instances.height > 1:
            notes.append(
                f"GPS receiver instance 0 imported; {frame.height - int((frame['I'] == 0).sum())}"
                " rows of other receivers ignored"
            )
            frame = frame.filter(pl.col("I") == 0)
    gps_unix = (
        gps_to_unix_s(frame["GWk"].to_numpy(), frame["GMS"].to_numpy())
        if {"GWk", "GMS"} <= set(frame.columns)
        else None
    )
    status = frame["Status"].to_numpy()
    return (
        position_records(
            "gps",
            "GPS",
            frame["TimeUS"].to_numpy() * 1e-6,
            frame["Lat"].to_numpy(),
            frame["Lng"].to_numpy(),
            frame["Alt"].to_numpy(),
            fix_ok=np.nan_to_num(status, nan=0.0) >= 3,
            ground_speed_mps=frame["Spd"].to_numpy(),
            course_rad=np.radians(frame["GCrs"].to_numpy()),
            gps_unix_s=gps_unix,
        ),
        notes,
    )


def _csv_pos(path: Path) -> tuple[PositionRecords, list[str]]:
    frame, bad = _read_csv_columns(path, _POS_COLUMNS)
    notes = [f"{bad} row(s) of {path.name} have unreadable cells"] if bad else []
    return (
        position_records(
            "nav",
            "POS",
            frame["TimeUS"].to_numpy() * 1e-6,
            frame["Lat"].to_numpy(),
            frame["Lng"].to_numpy(),
            frame["Alt"].to_numpy(),
        ),
        notes,
    )


def _csv_header(path: Path) -> list[str]:
    with open(path, encoding="utf-8", errors="replace") as f:
        return [c.strip() for c in f.readline().split(",")]


def _read_dataflash_csv(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
    """A GPS dump (``Status`` column) and the POS dump beside it, or a POS dump and the GPS
    dump beside it."""
    header = _csv_header(path)
    is_gps = "Status" in header
    if not is_gps and not set(_POS_COLUMNS) <= set(header):
        missing = [c for c in _GPS_COLUMNS if c not in header]
        raise UnreadableFlightLogError(
            path,
            f"not a mavlogdump CSV of GPS or POS: no column(s) {', '.join(missing)} "
            f"(has: {', '.join(header[:12])})",
        )
    gps_path = path if is_gps else sibling_csv(path, "GPS")
    pos_path = sibling_csv(path, "POS") if is_gps else path
    notes: list[str] = []
    gps = None
    if gps_path is not None:
        gps, gps_notes = _csv_gps(gps_path)
        notes += gps_notes
    if position_source == "nav":
        if pos_path is None:
            raise NoPositionError(
                path, "--position nav needs the POS dump beside the GPS dump: none found"
            )
        pos, pos_notes = _csv_pos(pos_path)
        notes += pos_notes
        records = fill_motion_from(pos, gps)
        what = "navigation positions (POS dump)"
        inputs = (pos_path,) + ((gps_path,) if gps_path else ())
    else:
        if gps is None:
            raise NoPositionError(
                path, "a POS dump without the GPS dump beside it: use --position nav"
            )
        records, what = gps, "GPS fixes (GPS dump)"
        inputs = (gps_path,)  # type: ignore[assignment]
        if pos_path is not None:
            notes.append(f"POS dump {pos_path.name} found beside it (--position nav imports it)")
    return build_flight(
        kind=KIND,
        log_format="dataflash-csv",
        path=path,
        records=records,
        max_speed_mps=max_speed_mps,
        what=what,
        input_files=inputs,
        notes=tuple(notes),
    )
