"""The common result of every importer: :class:`ImportedFlight`, and the checks that decide which
position fixes are kept.

Time base: every record carries the autopilot's boot time ``boot_s`` (seconds since the
autopilot started, from the log's own ``TimeUS``/``time_boot_ms``/ULog ``timestamp``). Mission
time is ``t_s = boot_s - boot_s[first kept fix]`` (:meth:`ImportedFlight.mission_time`), so
t = 0 at the first valid fix. GPS (UTC) time is kept beside it where the log gives it
(``gps_unix_s``, NaN where unknown).

Fix checks (:func:`clean_fixes`), in this order, each record counted once under the first
reason that drops it:

``not_finite``       latitude, longitude, altitude or time is NaN or infinite
``bad_time``         a negative time, or one outside the span one flight can have around the
                     median time of the records (:func:`~.plausible.flight_window_s`)
``no_3d_fix``        the receiver reported less than a 3D fix (fix type < 3)
``zero_position``    latitude and longitude are both 0 (a receiver with no solution yet)
``out_of_range``     latitude, longitude or altitude outside its physical range
                     (:mod:`~sat_replay.importers.plausible`)
``duplicate_time``   the same time as the previous kept fix (a telemetry stream resending it)
``time_backwards``   earlier than the previous kept fix (a reboot, or a corrupt record)
``jump``             reaching it from the previous kept fix needs more than ``max_speed_mps``,
                     or it comes more than ``MAX_UNCONFIRMED_GAP_S`` after it

A jump is a glitch only if the track comes back: fixes that fail the step test are held back,
and if ``JUMP_CONFIRM_FIXES`` of them in a row agree with one another (each reachable from the
one before within the speed limit and the gap), the receiver really is there (a reacquisition
after a glitch or an outage) and they are all kept; if fewer than that were kept before the
step, those were the glitch (a bad first fix) and are dropped as ``jump`` instead. Held-back
fixes that are not confirmed are dropped as ``jump``. So a bad first fix can neither stay in the
track nor make the importer drop the whole flight, and one record whose time is corrupt (hours
ahead) can neither end the track there nor stretch it over those hours.

Of the kept fixes, a ground speed outside [0, ``max_speed_mps``] and a GPS time outside the
receivers' range are unknown (NaN) and counted in the notes; records of other kinds (modes,
mission, texts) timed outside the flight's span are left out and counted in the notes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import cast

import numpy as np

from sat_replay.angles import wrap_pi
from sat_replay.geodesy import local_radii_m
from sat_replay.importers.plausible import flight_window_s, geodetic_ok, in_window, utc_ok

DROP_REASONS = (
    "not_finite",
    "bad_time",
    "no_3d_fix",
    "zero_position",
    "out_of_range",
    "duplicate_time",
    "time_backwards",
    "jump",
)
DEFAULT_MAX_SPEED_MPS = 120.0
"""Speed above which a fix-to-fix step is a glitch: three times a fast small UAV (40 m/s), far
below a GNSS jump of hundreds of metres between 5 Hz fixes."""
JUMP_CONFIRM_FIXES = 5
"""Consecutive self-consistent fixes that confirm a step in the track as real."""
MAX_UNCONFIRMED_GAP_S = 60.0
"""A fix further than this after the previous kept one needs confirming like a jump (s): over
a long gap any position passes the speed test, and a corrupt time can make any gap."""


@dataclass(frozen=True, eq=False)
class PositionRecords:
    """Position records of one source (GNSS fixes or the navigation filter's estimate), as
    parallel arrays of equal length.

    ``boot_s``: autopilot boot time, s. ``latitude_deg``, ``longitude_deg``: WGS-84 degrees;
    ``altitude_m``: metres above mean sea level. ``fix_ok``: the receiver reported a 3D fix or
    better (all True for a source without a fix status). ``ground_speed_mps``: m/s;
    ``course_rad``: course over ground, a true bearing (clockwise from north), radians;
    ``gps_unix_s``: UTC of the fix as Unix seconds. Each of the last three is NaN where unknown.
    """

    source: str
    """``gps`` (the receiver's fixes) or ``nav`` (the autopilot's position estimate)."""
    message: str
    """The log message read, e.g. ``GPS``, ``GPS_RAW_INT``, ``vehicle_gps_position``."""
    boot_s: np.ndarray
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    altitude_m: np.ndarray
    fix_ok: np.ndarray
    ground_speed_mps: np.ndarray
    course_rad: np.ndarray
    gps_unix_s: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.boot_s)
        for name in (
            "latitude_deg",
            "longitude_deg",
            "altitude_m",
            "fix_ok",
            "ground_speed_mps",
            "course_rad",
            "gps_unix_s",
        ):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} values, boot_s has {n}")

    def __len__(self) -> int:
        return len(self.boot_s)

    def take(self, index: np.ndarray) -> PositionRecords:
        """The records at ``index`` (an integer index array or a boolean mask)."""
        return replace(
            self,
            boot_s=self.boot_s[index],
            latitude_deg=self.latitude_deg[index],
            longitude_deg=self.longitude_deg[index],
            altitude_m=self.altitude_m[index],
            fix_ok=self.fix_ok[index],
            ground_speed_mps=self.ground_speed_mps[index],
            course_rad=self.course_rad[index],
            gps_unix_s=self.gps_unix_s[index],
        )


def position_records(
    source: str,
    message: str,
    boot_s: object,
    latitude_deg: object,
    longitude_deg: object,
    altitude_m: object,
    *,
    fix_ok: object = None,
    ground_speed_mps: object = None,
    course_rad: object = None,
    gps_unix_s: object = None,
) -> PositionRecords:
    """Build :class:`PositionRecords` from sequences; missing optional columns are NaN (fix_ok:
    all True)."""
    t = np.asarray(boot_s, dtype=float)
    n = len(t)

    def column(values: object) -> np.ndarray:
        return np.full(n, math.nan) if values is None else np.asarray(values, dtype=float)

    return PositionRecords(
        source,
        message,
        t,
        np.asarray(latitude_deg, dtype=float),
        np.asarray(longitude_deg, dtype=float),
        np.asarray(altitude_m, dtype=float),
        np.ones(n, dtype=bool) if fix_ok is None else np.asarray(fix_ok, dtype=bool),
        column(ground_speed_mps),
        column(course_rad),
        column(gps_unix_s),
    )


@dataclass(frozen=True, eq=False)
class AttitudeSamples:
    """The autopilot's attitude heading: ``boot_s`` (s) and ``yaw_rad``, the true bearing of the
    body x axis (clockwise from north), radians."""

    message: str
    boot_s: np.ndarray
    yaw_rad: np.ndarray

    def __len__(self) -> int:
        return len(self.boot_s)


@dataclass(frozen=True)
class ModeChange:
    """The autopilot entered flight mode ``name`` (``number`` its code) at ``boot_s``."""

    boot_s: float
    name: str
    number: int | None = None


@dataclass(frozen=True)
class MissionItem:
    """One mission command as the log stored it (uploaded, downloaded or started).

    ``command`` is the MAVLink MAV_CMD code (or PX4's nav_cmd, the same codes) and
    ``command_name`` its name without the ``MAV_CMD_`` prefix. The position is None for a
    command without one (e.g. a DO command, or latitude and longitude both 0).
    """

    boot_s: float
    seq: int
    command: int
    command_name: str
    latitude_deg: float | None = None
    longitude_deg: float | None = None
    altitude_m: float | None = None
    frame: int | None = None
    params: tuple[float, ...] = ()
    total: int | None = None


@dataclass(frozen=True)
class MissionProgress:
    """The autopilot's mission progress: ``what`` is ``current`` (item ``seq`` became the active
    one) or ``reached`` (item ``seq`` was reached)."""

    boot_s: float
    what: str
    seq: int


@dataclass(frozen=True)
class LogText:
    """A text message of the autopilot (DataFlash MSG, MAVLink STATUSTEXT, ULog logging)."""

    boot_s: float
    text: str
    level: str = "info"


@dataclass(frozen=True, eq=False)
class ImportedFlight:
    """A real flight read from an autopilot log: the kept fixes (time-ordered), what was dropped
    and why, the attitude heading, flight modes, mission items and texts.

    ``records_read`` counts the position records of the chosen source that were read;
    ``records_read == len(fixes) + sum(dropped.values())``. ``skipped`` says what of the file
    could not be read (corrupt bytes, a truncated end), one line each; ``warnings`` what the
    library that read it printed (pyulog on a damaged file), one line each.
    """

    kind: str
    log_format: str
    path: Path
    fixes: PositionRecords
    records_read: int
    dropped: Mapping[str, int]
    vehicle: str = ""
    attitude: AttitudeSamples | None = None
    modes: tuple[ModeChange, ...] = ()
    mission_items: tuple[MissionItem, ...] = ()
    mission_progress: tuple[MissionProgress, ...] = ()
    texts: tuple[LogText, ...] = ()
    skipped: tuple[str, ...] = ()
    input_files: tuple[Path, ...] = ()
    notes: tuple[str, ...] = field(default=())
    """What the importer chose (e.g. GPS instance 0 of 2), one line each."""
    warnings: tuple[str, ...] = ()

    @property
    def boot_t0_s(self) -> float:
        """Boot time of the first kept fix: mission time 0."""
        return float(self.fixes.boot_s[0])

    @property
    def gps_unix_at_t0_s(self) -> float:
        """UTC (Unix s) of mission time 0, NaN if no kept fix has a GPS time: from the first
        fix that has one, back along the boot time (a receiver gives the fix before the GPS
        week, so the first fix may lack it while the next ones carry it)."""
        known = np.flatnonzero(np.isfinite(self.fixes.gps_unix_s))
        if len(known) == 0:
            return math.nan
        k = int(known[0])
        return float(self.fixes.gps_unix_s[k] - (self.fixes.boot_s[k] - self.fixes.boot_s[0]))

    def mission_time(self, boot_s: float | np.ndarray) -> np.ndarray:
        """Mission time (s) of boot time(s) ``boot_s``: 0 at the first kept fix."""
        return np.asarray(boot_s, dtype=float) - self.boot_t0_s

    @property
    def duration_s(self) -> float:
        """From the first kept fix to the last, s."""
        return float(self.fixes.boot_s[-1] - self.fixes.boot_s[0])

    @property
    def dropped_total(self) -> int:
        return int(sum(self.dropped.values()))


def clean_fixes(
    records: PositionRecords, max_speed_mps: float = DEFAULT_MAX_SPEED_MPS
) -> tuple[PositionRecords, dict[str, int]]:
    """The fixes kept (in record order) and the count of dropped records by reason (every reason
    of ``DROP_REASONS`` present, zeros included). See the module docstring for the checks."""
    if not (math.isfinite(max_speed_mps) and max_speed_mps > 0):
        raise ValueError(f"max_speed_mps must be > 0, got {max_speed_mps!r}")
    dropped = dict.fromkeys(DROP_REASONS, 0)
    lat, lon, alt, t = (
        records.latitude_deg,
        records.longitude_deg,
        records.altitude_m,
        records.boot_s,
    )
    finite = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt) & np.isfinite(t)
    reason = np.full(len(records), "", dtype=object)
    reason[~finite] = "not_finite"
    with np.errstate(invalid="ignore"):
        checks = (
            ("bad_time", ~in_window(t, flight_window_s(t))),
            ("no_3d_fix", ~records.fix_ok),
            ("zero_position", (lat == 0.0) & (lon == 0.0)),
            ("out_of_range", ~geodetic_ok(lat, lon, alt)),
        )
    for name, bad in checks:
        reason[(reason == "") & bad] = name
    candidates = np.flatnonzero(reason == "")
    kept = _sequential_checks(records, candidates, reason, max_speed_mps)
    for name in DROP_REASONS:
        dropped[name] = int(np.count_nonzero(reason == name))
    return records.take(np.asarray(kept, dtype=np.int64)), dropped


def _sequential_checks(
    records: PositionRecords,
    candidates: np.ndarray,
    reason: np.ndarray,
    max_speed_mps: float,
) -> list[int]:
    """Time order and jumps, record by record (see the module docstring); marks ``reason``."""
    if len(candidates) == 0:
        return []
    lat0 = float(records.latitude_deg[candidates[0]])
    m_m, n_m = local_radii_m(lat0)
    north_m_per_rad = m_m
    east_m_per_rad = n_m * math.cos(math.radians(lat0))
    lat = np.radians(records.latitude_deg)
    lon = np.radians(records.longitude_deg)
    t = records.boot_s

    def step_ok(i: int, j: int) -> bool:
        """Whether record j can follow record i: within the speed limit (equirectangular
        distance: exact to 1e-6 over the metres between consecutive fixes) and the gap."""
        if t[j] - t[i] > MAX_UNCONFIRMED_GAP_S:
            return False
        dlon = wrap_pi(lon[j] - lon[i])
        d = math.hypot(dlon * east_m_per_rad, (lat[j] - lat[i]) * north_m_per_rad)
        return d / (t[j] - t[i]) <= max_speed_mps

    kept: list[int] = []
    pending: list[int] = []
    segment_start = 0  # first kept fix after the last confirmed step
    for i in candidates.tolist():
        last = kept[-1] if kept else None
        if last is not None:
            if t[i] == t[last]:
                reason[i] = "duplicate_time"
                continue
            if t[i] < t[last]:
                reason[i] = "time_backwards"
                continue
        if last is None or step_ok(last, i):
            for j in pending:  # a glitch the track came back from
                reason[j] = "jump"
            pending.clear()
            kept.append(i)
            continue
        if pending and (t[i] <= t[pending[-1]] or not step_ok(pending[-1], i)):
            for j in pending:
                reason[j] = "jump"
            pending.clear()
        pending.append(i)
        if len(pending) >= JUMP_CONFIRM_FIXES:  # the receiver really is over there
            if len(kept) - segment_start < JUMP_CONFIRM_FIXES:
                # the fixes before the step were too few to be trusted either (a glitch at the
                # very start): they are the jump
                for j in kept[segment_start:]:
                    reason[j] = "jump"
                del kept[segment_start:]
            segment_start = len(kept)
            kept.extend(pending)
            pending.clear()
    for j in pending:
        reason[j] = "jump"
    return kept


# --- GPS time -------------------------------------------------------------------------------

GPS_EPOCH_UNIX_S = 315964800.0
"""1980-01-06T00:00:00Z, the GPS epoch, in Unix seconds."""
SECONDS_PER_WEEK = 604800.0
_LEAP_SECONDS = (  # (UTC Unix time from which it holds, GPS - UTC in s), IERS Bulletin C
    (362793600.0, 1),  # 1981-07-01
    (394329600.0, 2),  # 1982-07-01
    (425865600.0, 3),  # 1983-07-01
    (489024000.0, 4),  # 1985-07-01
    (567993600.0, 5),  # 1988-01-01
    (631152000.0, 6),  # 1990-01-01
    (662688000.0, 7),  # 1991-01-01
    (709948800.0, 8),  # 1992-07-01
    (741484800.0, 9),  # 1993-07-01
    (773020800.0, 10),  # 1994-07-01
    (820454400.0, 11),  # 1996-01-01
    (867715200.0, 12),  # 1997-07-01
    (915148800.0, 13),  # 1999-01-01
    (1136073600.0, 14),  # 2006-01-01
    (1230768000.0, 15),  # 2009-01-01
    (1341100800.0, 16),  # 2012-07-01
    (1435708800.0, 17),  # 2015-07-01
    (1483228800.0, 18),  # 2017-01-01
)


def gps_to_unix_s(week: np.ndarray, time_of_week_ms: np.ndarray) -> np.ndarray:
    """UTC Unix seconds of GPS week and time of week (ms); NaN where the week is 0 (no GPS
    time yet). GPS time runs ahead of UTC by the leap seconds since 1980."""
    week = np.asarray(week, dtype=float)
    gps_s = GPS_EPOCH_UNIX_S + week * SECONDS_PER_WEEK + np.asarray(time_of_week_ms) / 1000.0
    leap = np.zeros_like(gps_s)
    for start_utc_s, offset_s in _LEAP_SECONDS:
        leap[gps_s - offset_s >= start_utc_s] = offset_s
    out = gps_s - leap
    out[~(week > 0)] = math.nan
    return out


def utc_text(unix_s: float) -> str:
    """ISO-8601 UTC text of Unix seconds, to the millisecond (e.g. 2023-08-09T12:49:19.400Z)."""
    moment = datetime.fromtimestamp(unix_s, tz=UTC)
    return moment.strftime("%Y-%m-%dT%H:%M:%S.") + f"{moment.microsecond // 1000:03d}Z"


def command_name(command: int) -> str:
    """MAV_CMD name of a command code without the prefix (``NAV_WAYPOINT``), ``CMD_<n>`` when
    pymavlink does not know it."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    entry = mavlink.enums["MAV_CMD"].get(int(command))
    if entry is None or entry.name.endswith("ENUM_END"):
        return f"CMD_{command}"
    return entry.name.removeprefix("MAV_CMD_")


def fill_motion_from(records: PositionRecords, gps: PositionRecords | None) -> PositionRecords:
    """Navigation-filter records with the receiver's ground speed, course and UTC where their
    own are unknown: interpolated at their times from the valid fixes of ``gps`` (linear in
    speed and UTC, along the unit circle for the course), and only inside the fixes' time span.
    """
    if gps is None:
        return records
    ok = gps.fix_ok & np.isfinite(gps.boot_s)
    if np.count_nonzero(ok) < 2:
        return records
    order = np.argsort(gps.boot_s[ok], kind="stable")
    t_g = gps.boot_s[ok][order]
    t = records.boot_s
    inside = (t >= t_g[0]) & (t <= t_g[-1])

    def interp(values: np.ndarray) -> np.ndarray:
        v = values[ok][order]
        good = np.isfinite(v)
        out = np.full(len(t), math.nan)
        if np.count_nonzero(good) >= 2:
            out[inside] = np.interp(t[inside], t_g[good], v[good])
        return out

    speed = np.where(
        np.isfinite(records.ground_speed_mps),
        records.ground_speed_mps,
        interp(gps.ground_speed_mps),
    )
    east, north = interp(np.sin(gps.course_rad)), interp(np.cos(gps.course_rad))
    course_g = np.mod(np.arctan2(east, north), 2.0 * math.pi)
    course = np.where(np.isfinite(records.course_rad), records.course_rad, course_g)
    utc = np.where(np.isfinite(records.gps_unix_s), records.gps_unix_s, interp(gps.gps_unix_s))
    return replace(records, ground_speed_mps=speed, course_rad=course, gps_unix_s=utc)


def dedupe_mission_items(items: list[MissionItem]) -> tuple[MissionItem, ...]:
    """Items in log order, without the exact repeats of an item already stored at the same seq
    (telemetry resends a mission at every download)."""
    last: dict[int, tuple[object, ...]] = {}
    out = []
    for item in items:
        key = (
            item.command,
            item.latitude_deg,
            item.longitude_deg,
            item.altitude_m,
            item.frame,
            item.params,
        )
        if last.get(item.seq) == key:
            continue
        last[item.seq] = key
        out.append(item)
    return tuple(out)


def fill_times(boot_s: list[float]) -> list[float]:
    """Times of untimed records (NaN: logged before any timed record) set to the first known
    time; the rest unchanged."""
    first = next((t for t in boot_s if math.isfinite(t)), 0.0)
    return [t if math.isfinite(t) else first for t in boot_s]


def build_flight(
    *,
    kind: str,
    log_format: str,
    path: Path,
    records: PositionRecords,
    max_speed_mps: float,
    what: str,
    notes: tuple[str, ...] = (),
    **extra: object,
) -> ImportedFlight:
    """Check the records (:func:`clean_fixes`), the kept fixes' motion and the times of the
    modes, mission records and texts in ``extra`` (see the module docstring), and assemble the
    flight.

    Raises NoPositionError when there is no record, or no record survives the checks; ``what``
    names the records in that message (e.g. "GPS fixes (DataFlash GPS)").
    """
    from sat_replay.importers.errors import NoPositionError

    if len(records) == 0:
        raise NoPositionError(path, f"no {what} in the log: nothing to import")
    kept, dropped = clean_fixes(records, max_speed_mps)
    if len(kept) < 2:
        reasons = ", ".join(f"{k} {v}" for k, v in dropped.items() if v)
        raise NoPositionError(
            path,
            f"{len(kept)} of its {len(records)} {what} passed the checks "
            f"(dropped: {reasons or 'none'}); a track needs at least 2",
        )
    kept, motion_notes = _unknown_bad_motion(kept, max_speed_mps)
    events, event_notes = _records_inside(flight_window_s(records.boot_s), extra)
    return ImportedFlight(
        kind=kind,
        log_format=log_format,
        path=path,
        fixes=kept,
        records_read=len(records),
        dropped=dropped,
        notes=(*notes, *motion_notes, *event_notes),
        **{**extra, **events},  # type: ignore[arg-type]
    )


TimedRecord = ModeChange | MissionItem | MissionProgress | LogText
_TIMED_RECORDS = {
    "modes": "flight mode",
    "mission_items": "mission item",
    "mission_progress": "mission progress",
    "texts": "text",
}
"""The records of an ImportedFlight, other than fixes, that carry a boot time."""


def _records_inside(
    window: tuple[float, float], extra: Mapping[str, object]
) -> tuple[dict[str, tuple[object, ...]], list[str]]:
    """The modes, mission records and texts of ``extra`` whose time lies in the flight's
    ``window``, and a note for each kind of which some were left out."""
    kept: dict[str, tuple[object, ...]] = {}
    notes = []
    for name, what in _TIMED_RECORDS.items():
        records = cast("tuple[TimedRecord, ...]", extra.get(name, ()))
        if not records:
            continue
        inside = in_window(np.array([r.boot_s for r in records], dtype=float), window)
        kept[name] = tuple(r for r, ok in zip(records, inside.tolist(), strict=True) if ok)
        left_out = len(records) - len(kept[name])
        if left_out:
            notes.append(
                f"{left_out} {what} record(s) timed outside the flight left out (bad_time)"
            )
    return kept, notes


def _unknown_bad_motion(
    fixes: PositionRecords, max_speed_mps: float
) -> tuple[PositionRecords, list[str]]:
    """The fixes with a ground speed outside [0, ``max_speed_mps``] or a GPS time outside the
    receivers' range taken as unknown (NaN), and a note for each kind of which some were."""
    speed, utc = fixes.ground_speed_mps, fixes.gps_unix_s
    with np.errstate(invalid="ignore"):
        bad_speed = np.isfinite(speed) & ~((speed >= 0.0) & (speed <= max_speed_mps))
    bad_utc = np.isfinite(utc) & ~utc_ok(utc)
    notes = []
    if bad_speed.any():
        notes.append(
            f"{int(bad_speed.sum())} ground speed(s) outside [0, {max_speed_mps:g}] m/s taken "
            "as unknown (the track's speed used)"
        )
    if bad_utc.any():
        notes.append(f"{int(bad_utc.sum())} GPS time(s) outside 1980..2100 taken as unknown")
    return (
        replace(
            fixes,
            ground_speed_mps=np.where(bad_speed, math.nan, speed),
            gps_unix_s=np.where(bad_utc, math.nan, utc),
        ),
        notes,
    )


def crop(flight: ImportedFlight, start_s: float = 0.0, end_s: float = math.inf) -> ImportedFlight:
    """The part of the flight from mission time ``start_s`` to ``end_s`` (s after the first kept
    fix, both included), re-timed so that its first fix is t = 0.

    Fixes outside are left out (``outside_window`` in the notes, not a drop reason: they were
    valid; the drop counts stay those of the whole log). Of the flight modes the one in force at
    the start is kept with those inside; mission items are all kept (the mission as loaded);
    texts and mission progress inside only.
    Raises ValueError for an empty window or one with fewer than 2 fixes.
    """
    if not start_s <= end_s:
        raise ValueError(f"window start {start_s} s is after its end {end_s} s")
    t = flight.mission_time(flight.fixes.boot_s)
    inside = (t >= start_s) & (t <= end_s)
    if np.count_nonzero(inside) < 2:
        raise ValueError(
            f"the window {start_s:g}..{end_s:g} s holds {np.count_nonzero(inside)} fixes "
            f"(the flight has fixes from 0 to {t[-1]:.1f} s); a track needs at least 2"
        )
    fixes = flight.fixes.take(np.flatnonzero(inside))
    lo, hi = float(fixes.boot_s[0]), float(fixes.boot_s[-1])
    before = [m for m in flight.modes if m.boot_s < lo]
    modes = before[-1:] + [m for m in flight.modes if lo <= m.boot_s <= hi]
    outside = len(flight.fixes) - len(fixes)
    return replace(
        flight,
        fixes=fixes,
        records_read=flight.records_read - outside,
        modes=tuple(modes),
        mission_progress=tuple(p for p in flight.mission_progress if lo <= p.boot_s <= hi),
        texts=tuple(x for x in flight.texts if lo <= x.boot_s <= hi),
        notes=(
            *flight.notes,
            f"window {start_s:g}..{end_s:g} s of the flight: {outside} valid fixes outside it "
            "left out (outside_window)",
        ),
    )
