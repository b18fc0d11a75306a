"""ArduPilot DataFlash CSV dumps, as ``mavlogdump.py --format csv`` writes them: one file per
message, ``<name>GPS<...>.csv`` and the POS dump beside it.

What is read: the GPS dump (receiver instance 0; columns TimeUS, Status, Lat, Lng, Alt, Spd,
GCrs, and GWk/GMS for GPS time where present) for the ``gps`` position source, the POS dump for
``nav``. There is no attitude: the heading is the GPS course.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import polars as pl

from sat_replay.importers.ardupilot_common import KIND
from sat_replay.importers.base import (
    ImportedFlight,
    PositionRecords,
    build_flight,
    fill_motion_from,
    gps_to_unix_s,
    position_records,
)
from sat_replay.importers.errors import NoPositionError, UnreadableFlightLogError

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


def read_csv_dump(path: Path, position_source: str, max_speed_mps: float) -> ImportedFlight:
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
