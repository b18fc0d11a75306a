"""MAVLink telemetry logs (``.tlog``, as ground stations record them) through pymavlink.

A .tlog is a sequence of packets, each an 8-byte big-endian timestamp (µs, the ground station's
clock) then a MAVLink v1 (start byte 0xFE) or v2 (0xFD) packet. What is read, from the vehicle's
MAVLink system: GPS_RAW_INT for the ``gps`` position source, GLOBAL_POSITION_INT for ``nav``;
ATTITUDE.yaw for the heading; HEARTBEAT (flight modes), MISSION_ITEM(_INT), MISSION_CURRENT,
MISSION_ITEM_REACHED and STATUSTEXT. Boot time is ``time_boot_ms``, and GPS_RAW_INT
``time_usec`` (ArduPilot sends the fix's boot time there); messages without a time of their own
(HEARTBEAT, mission messages) take the time of the last timed message before them. GPS time:
SYSTEM_TIME (time_unix_usec against time_boot_ms).

A corrupt or truncated file is read as far as it goes: the bytes that are no packet and the
messages with a bad checksum are reported in ``ImportedFlight.skipped``.
"""

from __future__ import annotations

import contextlib
import math
import statistics
from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.importers.ardupilot_common import (
    KIND,
    byte_gaps,
    fill_mode_times,
    gap_notes,
    vehicle_from,
)
from sat_replay.importers.base import (
    AttitudeSamples,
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
    position_records,
)
from sat_replay.importers.errors import NoPositionError, UnreadableFlightLogError
from sat_replay.importers.library_output import quiet

TIMESTAMP_BYTES = 8
"""Each packet of a .tlog follows the ground station's 8-byte timestamp."""
MAVLINK_V1_START = 0xFE
MAVLINK_V2_START = 0xFD
_MAV_AUTOPILOT_INVALID = 8
_MAV_TYPE_GCS = 6
_UINT16_UNKNOWN = 65535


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


def read_tlog(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
    """The flight of the first vehicle in a MAVLink telemetry log (see the module docstring);
    raises UnreadableFlightLogError or NoPositionError naming the file."""
    from pymavlink import mavutil

    pos_types = ["GPS_RAW_INT"] + (["GLOBAL_POSITION_INT"] if position_source == "nav" else [])
    size = path.stat().st_size
    with quiet():
        try:
            # The file reader itself: mavlink_connection picks a reader from the path's
            # name (DataFlash for .bin; it even executes a path with /bin/ in it).
            mavutil.set_dialect("ardupilotmega")
            conn = mavutil.mavmmaplog(str(path))
        except Exception as exc:
            raise UnreadableFlightLogError(path, f"not a readable MAVLink log ({exc})") from None
    skipped = gap_notes("MAVLink", size, _tlog_coverage(path))
    messages: list[tuple[float, Any]] = []
    last_boot = math.nan
    with quiet():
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
        vehicle=vehicle_from(texts),
        attitude=attitude,
        modes=fill_mode_times(_tlog_modes(by_type.get("HEARTBEAT", []))),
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
    return byte_gaps(np.asarray(starts, dtype=np.int64), np.asarray(lengths, dtype=np.int64), size)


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


def _level_of_severity(severity: int) -> str:
    """MAV_SEVERITY (0 emergency ... 7 debug) to an event level."""
    if severity <= 3:
        return "error"
    return "warning" if severity == 4 else "info"
