"""PX4 ULog files (``.ulg``) through pyulog.

What is read: position fixes from ``vehicle_gps_position`` (else ``sensor_gps`` instance 0) for
the ``gps`` source, or ``vehicle_global_position`` (the EKF estimate) for the ``nav`` source;
heading from ``vehicle_attitude`` (quaternion, NED: yaw is a true bearing); flight modes from
``vehicle_status.nav_state``; mission progress from ``mission_result`` and mission items from
``navigator_mission_item`` where logged; texts from the ULog logging messages.

What pyulog prints about a damaged file is kept as the import's warnings
(:mod:`~sat_replay.importers.library_output`), never shown on the command's own output; where
pyulog would read a damaged file for ever, it is stopped and the file refused
(:mod:`~sat_replay.importers.guarded_file`).

Boot time is ULog's ``timestamp`` (µs; in SITL this can be Unix time, which changes nothing:
only differences are used). GPS UTC is ``time_utc_usec`` of the fix (0 while unknown).
Field names changed across PX4 releases (``lat`` in 1e-7 degrees until 1.14, ``latitude_deg``
since); both are read.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.importers.base import (
    DEFAULT_MAX_SPEED_MPS,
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
    position_records,
)
from sat_replay.importers.errors import (
    FlightLogNotFoundError,
    NoPositionError,
    UnreadableFlightLogError,
)
from sat_replay.importers.guarded_file import GuardedFile, StalledReadError
from sat_replay.importers.library_output import captured_output

KIND = "px4"
POSITION_SOURCES = ("gps", "nav")
ULOG_MAGIC = b"ULog\x01\x12\x35"
TOPICS = [
    "vehicle_gps_position",
    "sensor_gps",
    "vehicle_global_position",
    "vehicle_attitude",
    "vehicle_status",
    "mission_result",
    "navigator_mission_item",
]
NAV_STATES = {  # vehicle_status.msg NAVIGATION_STATE_* (the numbers free since 1.14 are left out)
    0: "MANUAL",
    1: "ALTCTL",
    2: "POSCTL",
    3: "AUTO_MISSION",
    4: "AUTO_LOITER",
    5: "AUTO_RTL",
    10: "ACRO",
    12: "DESCEND",
    13: "TERMINATION",
    14: "OFFBOARD",
    15: "STAB",
    17: "AUTO_TAKEOFF",
    18: "AUTO_LAND",
    19: "AUTO_FOLLOW_TARGET",
    20: "AUTO_PRECLAND",
    21: "ORBIT",
    22: "AUTO_VTOL_TAKEOFF",
}
_LOG_LEVELS = {0: "error", 1: "error", 2: "error", 3: "error", 4: "warning"}  # syslog levels


def read_px4(
    path: str | Path,
    *,
    position_source: str = "gps",
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS,
) -> ImportedFlight:
    """Read a PX4 ULog file. Raises FlightLogNotFoundError, UnreadableFlightLogError or
    NoPositionError (a log without GPS: e.g. a bench test)."""
    path = Path(path)
    if not path.is_file():
        raise FlightLogNotFoundError(path)
    if position_source not in POSITION_SOURCES:
        raise ValueError(f"position_source must be one of {POSITION_SOURCES}")
    with open(path, "rb") as f:
        if f.read(7) != ULOG_MAGIC:
            raise UnreadableFlightLogError(path, "not a ULog file (bad magic bytes)")
    with captured_output() as printed, open(path, "rb") as file:
        try:
            from pyulog import ULog

            ulog = ULog(GuardedFile(file), TOPICS, disable_str_exceptions=True)
        except StalledReadError as exc:
            raise UnreadableFlightLogError(path, f"not a readable ULog file: {exc}") from None
        except Exception as exc:  # pyulog raises bare exceptions on damaged headers
            raise UnreadableFlightLogError(path, f"not a readable ULog file ({exc})") from None
    data = {(d.name, d.multi_id): d.data for d in ulog.data_list}
    gps_data = data.get(("vehicle_gps_position", 0), data.get(("sensor_gps", 0)))
    gps = _gps_records(gps_data) if gps_data is not None else None
    if position_source == "nav":
        nav = data.get(("vehicle_global_position", 0))
        if nav is None:
            raise NoPositionError(path, "no vehicle_global_position in the log: nothing to import")
        records = fill_motion_from(_nav_records(nav), gps)
        what = "navigation positions (vehicle_global_position)"
    else:
        if gps is None:
            raise NoPositionError(
                path,
                "no GPS in the log (no vehicle_gps_position or sensor_gps topic): nothing to "
                "import",
            )
        records, what = gps, f"GPS fixes ({gps.message})"
    skipped, notes = _problems(ulog)
    cut = _cut_bytes(path)
    if cut:
        skipped.append(
            f"the file ends inside a ULog message ({cut} bytes missing): that message is skipped"
        )
    info = ulog.msg_info_dict
    vehicle = " ".join(str(info[k]) for k in ("sys_name", "ver_hw", "ver_sw_release") if k in info)
    return build_flight(
        kind=KIND,
        log_format="ulog",
        path=path,
        records=records,
        max_speed_mps=max_speed_mps,
        what=what,
        vehicle=vehicle,
        attitude=_attitude(data.get(("vehicle_attitude", 0))),
        modes=_modes(data.get(("vehicle_status", 0))),
        mission_items=dedupe_mission_items(_items(data.get(("navigator_mission_item", 0)))),
        mission_progress=_progress(data.get(("mission_result", 0))),
        texts=tuple(
            LogText(m.timestamp * 1e-6, m.message, _LOG_LEVELS.get(int(m.log_level) % 8, "info"))
            for m in ulog.logged_messages
        ),
        skipped=tuple(skipped),
        input_files=(path,),
        notes=tuple(notes),
        warnings=tuple(f"pyulog: {line}" for line in printed.lines()),
    )


def _problems(ulog: Any) -> tuple[list[str], list[str]]:
    skipped, notes = [], []
    if getattr(ulog, "file_corruption", False):
        skipped.append("the file is corrupt or cut short: pyulog read the messages up to it")
    dropouts = getattr(ulog, "dropouts", [])
    if dropouts:
        total_s = sum(d.duration for d in dropouts) * 1e-3
        notes.append(f"{len(dropouts)} logging dropout(s), {total_s:.2f} s in all")
    return skipped, notes


def _cut_bytes(path: Path) -> int:
    """Bytes missing from a last message cut off by the end of the file (pyulog stops there
    without saying so): the ULog framing is a 16-byte header, then messages of a 3-byte header
    (uint16 payload size, uint8 type) and the payload."""
    data = path.read_bytes()
    size = len(data)
    ofs = 16
    while ofs + 3 <= size:
        ofs += 3 + int.from_bytes(data[ofs : ofs + 2], "little")
    if ofs < size:  # a message header cut short
        return 3 - (size - ofs)
    return ofs - size


def _column(d: dict[str, np.ndarray], *names: str) -> np.ndarray | None:
    for name in names:
        if name in d:
            return np.asarray(d[name], dtype=float)
    return None


def _gps_records(d: dict[str, np.ndarray]) -> PositionRecords:
    lat = _column(d, "latitude_deg")
    if lat is not None:
        lon = _column(d, "longitude_deg")
        alt = _column(d, "altitude_msl_m")
    else:  # before PX4 1.14: int32 1e-7 degrees, int32 mm
        lat = np.asarray(d["lat"], dtype=float) * 1e-7
        lon = np.asarray(d["lon"], dtype=float) * 1e-7
        alt = np.asarray(d["alt"], dtype=float) * 1e-3
    utc = np.asarray(d.get("time_utc_usec", np.zeros(len(lat))), dtype=float) * 1e-6
    return position_records(
        "gps",
        "vehicle_gps_position",
        np.asarray(d["timestamp"], dtype=float) * 1e-6,
        lat,
        lon,
        alt,
        fix_ok=np.asarray(d["fix_type"]) >= 3,
        ground_speed_mps=_column(d, "vel_m_s"),
        course_rad=np.mod(np.asarray(d["cog_rad"], dtype=float), 2.0 * math.pi)
        if "cog_rad" in d
        else None,
        gps_unix_s=np.where(utc > 0, utc, math.nan),
    )


def _nav_records(d: dict[str, np.ndarray]) -> PositionRecords:
    vn, ve = _column(d, "vel_n"), _column(d, "vel_e")  # until PX4 1.9
    speed = course = None
    if vn is not None and ve is not None:
        speed = np.hypot(vn, ve)
        course = np.mod(np.arctan2(ve, vn), 2.0 * math.pi)
    return position_records(
        "nav",
        "vehicle_global_position",
        np.asarray(d["timestamp"], dtype=float) * 1e-6,
        d["lat"],
        d["lon"],
        d["alt"],
        ground_speed_mps=speed,
        course_rad=course,
    )


def quaternion_yaw_rad(w: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Yaw (rad) of a body-to-NED quaternion (w, x, y, z): the heading clockwise from north,
    the z-y-x Euler angle psi = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))."""
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _attitude(d: dict[str, np.ndarray] | None) -> AttitudeSamples | None:
    if d is None:
        return None
    t = np.asarray(d["timestamp"], dtype=float) * 1e-6
    if "q[0]" in d:
        yaw = quaternion_yaw_rad(*(np.asarray(d[f"q[{i}]"], dtype=float) for i in range(4)))
    elif "yaw" in d:  # before PX4 1.6 the attitude carried Euler angles
        yaw = np.asarray(d["yaw"], dtype=float)
    else:
        return None
    return AttitudeSamples("vehicle_attitude", t, yaw)


def _modes(d: dict[str, np.ndarray] | None) -> tuple[ModeChange, ...]:
    if d is None or "nav_state" not in d:
        return ()
    states = np.asarray(d["nav_state"], dtype=np.int64)
    t = np.asarray(d["timestamp"], dtype=float) * 1e-6
    changes = np.flatnonzero(np.concatenate([[True], states[1:] != states[:-1]]))
    return tuple(
        ModeChange(
            float(t[i]), NAV_STATES.get(int(states[i]), f"NAV_STATE_{states[i]}"), int(states[i])
        )
        for i in changes
    )


def _progress(d: dict[str, np.ndarray] | None) -> tuple[MissionProgress, ...]:
    if d is None:
        return ()
    t = np.asarray(d["timestamp"], dtype=float) * 1e-6
    out: list[MissionProgress] = []
    for field, what in (("seq_current", "current"), ("seq_reached", "reached")):
        if field not in d:
            continue
        seq = np.asarray(d[field], dtype=np.int64)
        changed = np.concatenate([[True], seq[1:] != seq[:-1]])
        out.extend(
            MissionProgress(float(t[i]), what, int(seq[i]))
            for i in np.flatnonzero(changed & (seq >= 0))
            if not (what == "current" and d.get("seq_total") is not None and d["seq_total"][i] == 0)
        )
    out.sort(key=lambda p: p.boot_s)
    return tuple(out)


def _items(d: dict[str, np.ndarray] | None) -> list[MissionItem]:
    if d is None or "nav_cmd" not in d:
        return []
    items = []
    seq_field = "sequence_current" if "sequence_current" in d else "instance_count"
    for i in range(len(d["timestamp"])):
        command = int(d["nav_cmd"][i])
        lat, lon = float(d["latitude"][i]), float(d["longitude"][i])
        has_position = not (lat == 0.0 and lon == 0.0) and math.isfinite(lat)
        items.append(
            MissionItem(
                boot_s=float(d["timestamp"][i]) * 1e-6,
                seq=int(d[seq_field][i]),
                command=command,
                command_name=command_name(command),
                latitude_deg=lat if has_position else None,
                longitude_deg=lon if has_position else None,
                altitude_m=float(d["altitude"][i]) if has_position else None,
            )
        )
    return items
