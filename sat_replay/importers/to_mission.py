"""An :class:`~sat_replay.importers.base.ImportedFlight` -> a sat_replay mission log.

What the log holds:

* ``/uav/0/state``: one UavState per kept fix, at its mission time. x, y from the local
  transverse Mercator (:mod:`sat_replay.geodesy`); heading from the attitude yaw
  interpolated at the fix time where an attitude sample lies within ``MAX_ATTITUDE_GAP_S``,
  else the GPS course, else the direction of the track between neighbouring fixes (each true
  bearing turned into a grid heading, counter-clockwise from east); speed the log's ground speed
  (the track's finite-difference speed where the log has none); turn rate the time derivative
  of the unwrapped heading (central differences on the uneven fix times, ``numpy.gradient``).
* ``/uav/0/fix``: the log's own geodetic fix (latitude, longitude, altitude) at the same times.
* ``/events``: the import summary, GPS time, flight-mode changes, mission items and progress,
  autopilot texts, what was skipped, and the virtual targets' entries.
* with ``targets``: ``/detections`` and ``/truth/targets`` (:mod:`.virtual_targets`).

The MissionConfig has scenario ``import``, source ``import:<kind>``, the origin (the first kept
fix unless given), the parameters known (projection, FOV and sensor, target placement, counts)
and the provenance (input files' names and SHA-256, importer version, GPS time of t = 0).
Records timed before the first fix (a mode set at boot) are written at t = 0 and those after the
last fix at its time, and say so, so that every message lies in the mission's duration.

The log is written to ``OUT.partial`` and renamed to ``OUT`` only when complete
(:func:`sat_replay.outputs.atomic_output`): a failed import leaves no partial log under the
final name and an existing ``OUT`` as it was, and an ``OUT`` that is one of the input files
under another name (a hard or symbolic link) is refused before anything is written.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.angles import wrap_pi
from sat_replay.geodesy import LocalProjection
from sat_replay.importers.base import DEFAULT_MAX_SPEED_MPS, ImportedFlight, utc_text
from sat_replay.importers.errors import ImportOptionError
from sat_replay.importers.virtual_targets import TargetSetup, resolve_targets, simulate_sensor
from sat_replay.log import topics
from sat_replay.log.fix import GeoFix
from sat_replay.log.writer import MissionWriter
from sat_replay.outputs import atomic_output
from sat_replay.provenance import IMPORT_DISTRIBUTIONS, file_sha256, software_versions
from sat_replay.types import Event, GeoOrigin, MissionConfig, ParamValue, UavState

IMPORTER_VERSION = "1.0"
MAX_ATTITUDE_GAP_S = 1.0
"""An attitude sample further than this from a fix does not give its heading (s)."""
UAV_ID = 0


@dataclass(frozen=True, eq=False)
class UavTrack:
    """The flight in the local frame, one row per kept fix (arrays of equal length).

    ``t_s`` mission time; ``x_m``, ``y_m``; ``heading_rad`` counter-clockwise from grid east in
    (-pi, pi]; ``speed_mps``; ``turn_rate_rps``; ``bearing_rad`` the true bearing the heading
    came from; ``heading_sources`` how many headings came from yaw, course and track.
    """

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    speed_mps: np.ndarray
    turn_rate_rps: np.ndarray
    bearing_rad: np.ndarray
    heading_sources: dict[str, int]

    @property
    def xy_m(self) -> np.ndarray:
        return np.column_stack([self.x_m, self.y_m])

    @property
    def distance_m(self) -> float:
        """Length of the track (sum of the straight steps between fixes), m."""
        return float(np.hypot(np.diff(self.x_m), np.diff(self.y_m)).sum())

    def states(self, uav_id: int = UAV_ID) -> list[UavState]:
        return [
            UavState(uav_id, t, x, y, h, v, w)
            for t, x, y, h, v, w in zip(
                self.t_s.tolist(),
                self.x_m.tolist(),
                self.y_m.tolist(),
                self.heading_rad.tolist(),
                self.speed_mps.tolist(),
                self.turn_rate_rps.tolist(),
                strict=True,
            )
        ]


def default_origin(flight: ImportedFlight) -> GeoOrigin:
    """The first kept fix (latitude, longitude, altitude above mean sea level)."""
    f = flight.fixes
    return GeoOrigin(float(f.latitude_deg[0]), float(f.longitude_deg[0]), float(f.altitude_m[0]))


def build_track(flight: ImportedFlight, projection: LocalProjection) -> UavTrack:
    """The UAV track of the kept fixes in ``projection``'s frame (see the module docstring)."""
    f = flight.fixes
    t = flight.mission_time(f.boot_s)
    x, y = projection.to_local(f.latitude_deg, f.longitude_deg)
    n = len(t)
    bearing = np.full(n, math.nan)
    source = np.full(n, "", dtype=object)
    yaw = _yaw_at(flight, f.boot_s)
    use = np.isfinite(yaw)
    bearing[use], source[use] = yaw[use], "yaw"
    use = ~np.isfinite(bearing) & np.isfinite(f.course_rad)
    bearing[use], source[use] = f.course_rad[use], "course"
    heading = projection.heading_from_bearing(
        np.nan_to_num(bearing), f.latitude_deg, f.longitude_deg
    )
    track_heading = _track_heading(x, y)
    use = ~np.isfinite(bearing)
    heading[use], source[use] = track_heading[use], "track"
    # A bearing for the fix view where only the track direction was known:
    gamma = projection.grid_convergence_rad(f.latitude_deg, f.longitude_deg)
    bearing[use] = np.mod(0.5 * math.pi - heading[use] - gamma[use], 2.0 * math.pi)
    speed = np.where(np.isfinite(f.ground_speed_mps), f.ground_speed_mps, _track_speed(t, x, y))
    turn_rate = np.gradient(np.unwrap(heading), t) if n >= 2 else np.zeros(n)
    return UavTrack(
        t,
        x,
        y,
        wrap_pi(heading),
        speed,
        turn_rate,
        bearing,
        {k: int(v) for k, v in Counter(source.tolist()).items()},
    )


def _yaw_at(flight: ImportedFlight, boot_s: np.ndarray) -> np.ndarray:
    """Attitude yaw (true bearing, rad) interpolated at ``boot_s``, NaN where no attitude sample
    is within MAX_ATTITUDE_GAP_S."""
    att = flight.attitude
    out = np.full(len(boot_s), math.nan)
    if att is None or len(att) == 0:
        return out
    order = np.argsort(att.boot_s, kind="stable")
    t_a, yaw = att.boot_s[order], att.yaw_rad[order]
    good = np.isfinite(t_a) & np.isfinite(yaw)
    t_a, yaw = t_a[good], np.unwrap(yaw[good])
    if len(t_a) == 0:
        return out
    j = np.searchsorted(t_a, boot_s)
    before = t_a[np.clip(j - 1, 0, len(t_a) - 1)]
    after = t_a[np.clip(j, 0, len(t_a) - 1)]
    nearest = np.minimum(np.abs(boot_s - before), np.abs(after - boot_s))
    inside = (boot_s >= t_a[0]) & (boot_s <= t_a[-1]) & (nearest <= MAX_ATTITUDE_GAP_S)
    out[inside] = np.mod(np.interp(boot_s[inside], t_a, yaw), 2.0 * math.pi)
    return out


def _track_heading(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Direction of the track (rad, counter-clockwise from east) through each fix: central
    differences; a fix where the UAV stands still takes the previous direction (0 at first)."""
    n = len(x)
    if n < 2:
        return np.zeros(n)
    dx, dy = np.gradient(x), np.gradient(y)
    heading = np.arctan2(dy, dx)
    moving = np.hypot(dx, dy) > 1e-6
    last = 0.0
    for i in range(n):
        if moving[i]:
            last = heading[i]
        else:
            heading[i] = last
    return heading


def _track_speed(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    if len(t) < 2:
        return np.zeros(len(t))
    return np.hypot(np.gradient(x, t), np.gradient(y, t))


# --- the mission log ------------------------------------------------------------------------


@dataclass(frozen=True)
class ImportSummary:
    """What an import did: counts, duration (s), distance (m), the origin and the output."""

    input_path: str
    out_path: str
    kind: str
    log_format: str
    vehicle: str
    position_source: str
    records_read: int
    fixes_kept: int
    dropped: dict[str, int]
    duration_s: float
    distance_m: float
    origin: GeoOrigin
    heading_sources: dict[str, int]
    events: int
    messages: int
    skipped: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    targets: dict[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {
            "input": self.input_path,
            "out": self.out_path,
            "kind": self.kind,
            "log_format": self.log_format,
            "vehicle": self.vehicle,
            "position_source": self.position_source,
            "fixes_read": self.records_read,
            "fixes_kept": self.fixes_kept,
            "fixes_dropped": sum(self.dropped.values()),
            "dropped_by_reason": {k: v for k, v in self.dropped.items() if v},
            "duration_s": round(self.duration_s, 3),
            "distance_m": round(self.distance_m, 1),
            "origin": [self.origin.latitude_deg, self.origin.longitude_deg, self.origin.altitude_m],
            "heading_sources": self.heading_sources,
            "events": self.events,
            "messages": self.messages,
            "skipped": list(self.skipped),
            "notes": list(self.notes),
            "warnings": list(self.warnings),
            "targets": self.targets,
        }


def write_mission(
    flight: ImportedFlight,
    out: str | Path,
    *,
    origin: GeoOrigin | None = None,
    targets: str | None = None,
    fov_radius_m: float | None = None,
    seed: int = 0,
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS,
) -> ImportSummary:
    """Write ``flight`` (and, with ``targets``, its virtual targets) to the mission log ``out``.

    Raises ImportOptionError / TargetSpecError for bad options, OutputError for an ``out``
    that cannot be written (or is an input) and LogWriteError when a value cannot be stored
    (all SatReplayError); then no log is left under ``out``, and an existing one is kept.
    """
    out = Path(out)
    if fov_radius_m is not None and targets is None:
        raise ImportOptionError("--fov", "needs --targets (the FOV is the simulated sensor's)")
    given = origin is not None
    origin = origin or default_origin(flight)
    try:
        projection = LocalProjection(origin)
    except ValueError as exc:
        if given:
            raise ImportOptionError("--origin", str(exc)) from None
        raise ImportOptionError(
            "--origin", f"needed: the first fix of {flight.path.name} cannot be it ({exc})"
        ) from None
    track = build_track(flight, projection)
    setup = (
        resolve_targets(targets, track.xy_m, seed=seed, fov_radius_m=fov_radius_m)
        if targets is not None
        else None
    )
    events = _events(flight, projection, track)
    sensor_info: dict[str, Any] = {}
    writes: list[tuple[float, int, str, Any]] = []
    if setup is not None:
        run = simulate_sensor(setup, track.t_s, track.xy_m, seed=seed, uav_id=UAV_ID)
        writes += [(s.t_s, 2, "detections", s) for s in run.scans]
        writes += [(s.t_s, 3, "truth", s) for s in run.truths]
        events += _target_events(setup, run.entries)
        sensor_info = _target_summary(setup, run, track)
    writes += [(e.t_s, 0, "event", e) for e in events]
    fixes = _geo_fixes(flight, track)
    writes += [(s.t_s, 1, "state", s) for s in track.states(UAV_ID)]
    writes += [(g.t_s, 1, "fix", g) for g in fixes]
    writes.sort(key=lambda w: (w[0], w[1]))
    config = _config(flight, origin, track, setup, seed, max_speed_mps)
    inputs = [flight.path, *flight.input_files] + ([Path(targets)] if targets else [])
    with (
        atomic_output(out, inputs, what="mission log") as partial,
        MissionWriter(partial, config, write_fix=False) as writer,
    ):
        fix_topic = topics.uav_fix_topic(UAV_ID)
        for t_s, _, what, obj in writes:
            if what == "state":
                writer.write_uav_state(obj)
            elif what == "fix":
                writer.write(fix_topic, t_s, obj)
            elif what == "event":
                writer.write_event(obj)
            elif what == "detections":
                writer.write_detections(obj)
            else:
                writer.write_truth(obj)
        messages = writer.message_count
    return ImportSummary(
        input_path=str(flight.path),
        out_path=str(out),
        kind=flight.kind,
        log_format=flight.log_format,
        vehicle=flight.vehicle,
        position_source=flight.fixes.source,
        records_read=flight.records_read,
        fixes_kept=len(flight.fixes),
        dropped=dict(flight.dropped),
        duration_s=flight.duration_s,
        distance_m=track.distance_m,
        origin=origin,
        heading_sources=track.heading_sources,
        events=len(events),
        messages=messages,
        skipped=flight.skipped,
        notes=flight.notes,
        targets=sensor_info,
        warnings=flight.warnings,
    )


def _geo_fixes(flight: ImportedFlight, track: UavTrack) -> list[GeoFix]:
    f = flight.fixes
    course = np.where(np.isfinite(f.course_rad), f.course_rad, track.bearing_rad)
    east = track.speed_mps * np.sin(course)
    north = track.speed_mps * np.cos(course)
    return [
        GeoFix(UAV_ID, t, lat, lon, alt, b, ve, vn)
        for t, lat, lon, alt, b, ve, vn in zip(
            track.t_s.tolist(),
            f.latitude_deg.tolist(),
            f.longitude_deg.tolist(),
            f.altitude_m.tolist(),
            np.mod(track.bearing_rad, 2.0 * math.pi).tolist(),
            east.tolist(),
            north.tolist(),
            strict=True,
        )
    ]


def _at(flight: ImportedFlight, boot_s: float) -> tuple[float, str]:
    """Mission time of a record, within [0, duration], and for one logged before the first fix
    or after the last, a note saying so."""
    t_s = float(flight.mission_time(boot_s))
    if t_s < 0.0:
        return 0.0, f" (logged {-t_s:.3f} s before the first fix, at boot time {boot_s:.3f} s)"
    end_s = flight.duration_s
    if t_s > end_s:
        return end_s, (
            f" (logged {t_s - end_s:.3f} s after the last fix, at boot time {boot_s:.3f} s)"
        )
    return t_s, ""


def _events(flight: ImportedFlight, projection: LocalProjection, track: UavTrack) -> list[Event]:
    dropped = ", ".join(f"{k} {v}" for k, v in flight.dropped.items() if v) or "none"
    events = [
        Event(
            0.0,
            "import",
            f"{flight.log_format} {flight.path.name}: {len(flight.fixes)} of "
            f"{flight.records_read} {flight.fixes.message} fixes kept (dropped: {dropped}); "
            f"{flight.duration_s:.1f} s, {track.distance_m:.0f} m",
        )
    ]
    events += [Event(0.0, "import_skipped", line, "warning") for line in flight.skipped]
    events += [Event(0.0, "import_warning", line, "warning") for line in flight.warnings]
    events += [Event(0.0, "import_note", line) for line in flight.notes]
    utc0 = flight.gps_unix_at_t0_s
    events.append(
        Event(
            0.0,
            "gps_time",
            f"t = 0 is autopilot boot time {flight.boot_t0_s:.6f} s"
            + (
                f", GPS time {utc_text(float(utc0))} UTC"
                if math.isfinite(utc0)
                else ", GPS time unknown"
            ),
        )
    )
    for mode in flight.modes:
        t_s, late = _at(flight, mode.boot_s)
        number = f" (mode {mode.number})" if mode.number is not None else ""
        events.append(Event(t_s, "flight_mode", f"{mode.name}{number}{late}"))
    for item in flight.mission_items:
        t_s, late = _at(flight, item.boot_s)
        total = f"/{item.total}" if item.total else ""
        where = ""
        if item.latitude_deg is not None and item.longitude_deg is not None:
            x, y = projection.to_local(item.latitude_deg, item.longitude_deg)
            where = (
                f" at x={float(x):.1f} m, y={float(y):.1f} m ({item.latitude_deg:.7f}, "
                f"{item.longitude_deg:.7f}, alt {item.altitude_m:.1f} m)"
            )
        events.append(
            Event(t_s, "mission_item", f"item {item.seq}{total}: {item.command_name}{where}{late}")
        )
    for p in flight.mission_progress:
        t_s, late = _at(flight, p.boot_s)
        events.append(Event(t_s, f"mission_{p.what}", f"mission item {p.seq} {p.what}{late}"))
    for text in flight.texts:
        t_s, late = _at(flight, text.boot_s)
        events.append(Event(t_s, "autopilot_text", f"{text.text}{late}", text.level))
    return events


def _target_events(setup: TargetSetup, entries: tuple[tuple[float, int], ...]) -> list[Event]:
    placed = (
        f"; placed under the flight: centre ({setup.offset_m[0]:.1f}, {setup.offset_m[1]:.1f}) m"
        f", scale {setup.scale:.4g}"
        if setup.scenario is not None
        else ""
    )
    events = [
        Event(
            0.0,
            "virtual_targets",
            f"{len(setup.targets)} virtual targets from {setup.spec}{placed}; sensor FOV "
            f"{setup.fov_radius_m:g} m every {setup.sensor_period_s:g} s",
        )
    ]
    events += [Event(t_s, "target_added", f"virtual target {tid} enters") for t_s, tid in entries]
    return events


def _target_summary(setup: TargetSetup, run: Any, track: UavTrack) -> dict[str, Any]:
    seen: Counter[int] = Counter()
    for scan in run.scans:
        seen.update(d.target_id for d in scan.detections)
    closest = {
        t.target_id: round(float(np.hypot(track.x_m - t.x_m, track.y_m - t.y_m).min()), 1)
        for t in setup.targets
    }
    return {
        "spec": setup.spec,
        "count": len(setup.targets),
        "scans": len(run.scans),
        "scans_in_gps_gaps": run.gap_scans,
        "detections": int(sum(seen.values())),
        "detections_by_target": {str(t.target_id): seen[t.target_id] for t in setup.targets},
        "closest_pass_m": {str(k): v for k, v in closest.items()},
        "scale": setup.scale,
        "fov_radius_m": setup.fov_radius_m,
    }


def _config(
    flight: ImportedFlight,
    origin: GeoOrigin,
    track: UavTrack,
    setup: TargetSetup | None,
    seed: int,
    max_speed_mps: float,
) -> MissionConfig:
    params: dict[str, ParamValue] = {
        "projection": "tmerc",
        "position_source": flight.fixes.source,
        "fixes_read": flight.records_read,
        "fixes_kept": len(flight.fixes),
        "fixes_dropped": flight.dropped_total,
        "max_speed_mps": max_speed_mps,
        "distance_m": track.distance_m,
    }
    params.update({f"dropped.{k}": v for k, v in flight.dropped.items()})
    if setup is not None:
        params.update(setup.params())
    provenance = {
        "input_file": flight.path.name,
        "input_sha256": file_sha256(flight.path),
        "importer": f"sat_replay.importers.{flight.kind}",
        "importer_version": IMPORTER_VERSION,
        "log_format": flight.log_format,
        "vehicle": flight.vehicle,
        "boot_s_at_t0": repr(flight.boot_t0_s),
    }
    for i, extra in enumerate(f for f in flight.input_files if f != flight.path):
        provenance[f"input_file_{i + 2}"] = extra.name
        provenance[f"input_sha256_{i + 2}"] = file_sha256(extra)
    utc0 = flight.gps_unix_at_t0_s
    if math.isfinite(utc0):
        provenance["gps_utc_at_t0"] = utc_text(float(utc0))
    return MissionConfig(
        scenario="import",
        seed=seed,
        duration_s=flight.duration_s,
        planner="none",
        planner_version="",
        origin=origin,
        params=params,
        software={**software_versions(IMPORT_DISTRIBUTIONS), "importer": IMPORTER_VERSION},
        source=f"import:{flight.kind}",
        provenance=provenance,
    )
