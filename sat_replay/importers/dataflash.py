"""ArduPilot DataFlash binary logs (``.bin``) through pymavlink's DFReader.

What is read: GPS (receiver instance 0) for the ``gps`` position source, POS (the autopilot's
position estimate) for ``nav``; ATT.Yaw for the heading; MODE, CMD (mission items) and MSG
(texts). Boot time is ``TimeUS`` (or, in logs before Copter 3.4 / Plane 3.5, ``T`` in GPS and
``TimeMS`` elsewhere, ms); records without a time of their own (old MSG) take the time of the
last timed record before them. GPS time: GWk/GMS (old: Week/TimeMS), converted to UTC with the
leap seconds.

A corrupt or truncated file is read as far as it goes: the bytes no record covers are reported
in ``ImportedFlight.skipped``.
"""

from __future__ import annotations

import math
from collections import Counter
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
from sat_replay.importers.errors import UnreadableFlightLogError
from sat_replay.importers.library_output import quiet

MAGIC = b"\xa3\x95"
"""A DataFlash log starts with a FMT record: its header bytes 0xA3 0x95."""


def _dataflash_boot_s(msg: Any, fields: tuple[str, ...]) -> float:
    """Boot time (s) of a DataFlash record, NaN for a record without one."""
    if "TimeUS" in fields:
        return float(msg.TimeUS) * 1e-6
    if msg.get_type() in ("GPS", "GPS2") and "T" in fields:
        return float(msg.T) * 1e-3  # old GPS: TimeMS is the GPS time of week, T the boot ms
    if "TimeMS" in fields and msg.get_type() not in ("GPS", "GPS2"):
        return float(msg.TimeMS) * 1e-3
    return math.nan


def read_dataflash(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
    """The flight in a DataFlash log (see the module docstring); raises
    UnreadableFlightLogError or NoPositionError naming the file."""
    with quiet():
        try:
            from pymavlink import DFReader

            reader = DFReader.DFReader_binary(str(path), zero_time_base=False)
        except Exception as exc:  # pymavlink raises bare exceptions on garbage
            raise UnreadableFlightLogError(path, f"not a readable DataFlash log ({exc})") from None
    skipped = gap_notes("DataFlash", reader.data_len, _dataflash_coverage(reader))
    types = ["GPS", "ATT", "MODE", "CMD", "MSG"] + (["POS"] if position_source == "nav" else [])
    rows: dict[str, list[tuple[float, Any]]] = {t: [] for t in types}
    fields: dict[str, tuple[str, ...]] = {}
    mode_names: list[str] = []
    last_boot = math.nan
    with quiet():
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
        vehicle=vehicle_from(texts),
        attitude=attitude,
        modes=fill_mode_times(modes),
        mission_items=dedupe_mission_items(items),
        texts=tuple(texts),
        skipped=tuple(skipped),
        input_files=(path,),
        notes=tuple(notes),
    )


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
        return byte_gaps(np.empty(0, np.int64), np.empty(0, np.int64), reader.data_len)
    return byte_gaps(np.concatenate(starts), np.concatenate(lengths), reader.data_len)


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
