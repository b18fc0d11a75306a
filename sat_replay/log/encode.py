"""Domain objects -> the protobuf bytes of their topics.

An :class:`Encoder` (one per writer; it reuses its protobuf messages, so it is not thread-safe)
turns a domain object into the serialized message of its topic; :mod:`sat_replay.log.decode`
reads them back. Values cross exactly: every float is a protobuf ``double``, so what is read
compares equal to what was written (NaN objectives and gaps included, -0.0 keeps its sign).

Foxglove messages (``LocationFix``, ``Grid``, ``Log``) carry the exact ``t_s`` (and an event's
free-form level) in a :class:`~sat_replay.log.pb.trailer_pb2.Trailer` appended to their bytes;
see ``schemas/trailer.proto``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from foxglove_schemas_protobuf.Grid_pb2 import Grid as FoxGrid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix as FoxLocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log as FoxLog
from google.protobuf.message import Message

from sat_replay.log import wire
from sat_replay.log.fix import GeoFix, fix_colour, fix_fields
from sat_replay.log.pb import (
    detections_pb2,
    estimate_pb2,
    mavlink_pb2,
    plan_pb2,
    trailer_pb2,
    truth_pb2,
    uav_pb2,
)
from sat_replay.log.topics import TopicKind
from sat_replay.types import (
    DetectionSet,
    Event,
    MavlinkRaw,
    NvpSet,
    Plan,
    ProbabilityGrid,
    SolverStats,
    TrackSet,
    TruthSet,
    UavState,
)

if TYPE_CHECKING:  # pyproj: reading a log needs no projection
    from sat_replay.geodesy import LocalProjection

FRAME_ID = wire.GRID_FRAME_ID
"""Foxglove frame of the local planar frame (x east, y north): "map"."""
NS_PER_S = 1_000_000_000

MESSAGE_CLASSES: dict[TopicKind, type[Message]] = {
    TopicKind.UAV_STATE: uav_pb2.UavState,
    TopicKind.UAV_FIX: FoxLocationFix,
    TopicKind.DETECTIONS: detections_pb2.DetectionSet,
    TopicKind.TRUTH: truth_pb2.TruthSet,
    TopicKind.TRACKS: estimate_pb2.TrackSet,
    TopicKind.GRID: estimate_pb2.ProbabilityGrid,
    TopicKind.GRID_FOXGLOVE: FoxGrid,
    TopicKind.NVP: estimate_pb2.NvpSet,
    TopicKind.PLAN: plan_pb2.Plan,
    TopicKind.EVENTS: FoxLog,
    TopicKind.MAVLINK_RAW: mavlink_pb2.MavlinkRaw,
}
"""The protobuf message class (hence schema) of each topic kind."""

DOMAIN_TYPES: dict[TopicKind, type] = {
    TopicKind.UAV_STATE: UavState,
    TopicKind.UAV_FIX: GeoFix,
    TopicKind.DETECTIONS: DetectionSet,
    TopicKind.TRUTH: TruthSet,
    TopicKind.TRACKS: TrackSet,
    TopicKind.GRID: ProbabilityGrid,
    TopicKind.GRID_FOXGLOVE: ProbabilityGrid,
    TopicKind.NVP: NvpSet,
    TopicKind.PLAN: Plan,
    TopicKind.EVENTS: Event,
    TopicKind.MAVLINK_RAW: MavlinkRaw,
}
"""The domain type written to and read from each topic kind."""

_LOG_LEVELS = {
    "debug": FoxLog.DEBUG,
    "info": FoxLog.INFO,
    "warning": FoxLog.WARNING,
    "warn": FoxLog.WARNING,
    "error": FoxLog.ERROR,
    "fatal": FoxLog.FATAL,
}


def time_ns(t_s: float) -> int:
    """Mission time in seconds -> integer nanoseconds since mission start (the MCAP log time)."""
    return round(t_s * NS_PER_S)


def _set_stamp(stamp: Any, t_s: float) -> None:
    """Set a google.protobuf.Timestamp to t_s rounded to the ns, when it can hold that time
    (the writer only logs times in [0, 1.8e10) s; other values keep their exact t_s only in
    the Trailer)."""
    t_ns = wire.stamp_ns(t_s)
    if t_ns is not None:
        stamp.seconds, stamp.nanos = divmod(t_ns, NS_PER_S)


class Encoder:
    """Serializes domain objects into the protobuf bytes of their topics.

    Raises ValueError (from protobuf) for an integer outside its field's range, e.g. a negative
    ``uav_id``.
    """

    def __init__(self) -> None:
        self._trailer = trailer_pb2.Trailer()

    def encode(self, kind: TopicKind, obj: Any) -> bytes:
        """The bytes of ``obj`` on a topic of ``kind`` (type checked by the caller)."""
        return _ENCODERS[kind](self, obj)

    # Frequent messages go through sat_replay.log.wire (the wire format built with struct).

    def uav_state(self, s: UavState) -> bytes:
        return wire.uav_state(
            s.uav_id, s.t_s, s.x_m, s.y_m, s.heading_rad, s.speed_mps, s.turn_rate_rps
        )

    def fix(self, f: GeoFix) -> bytes:
        return wire.location_fix(
            f.t_s,
            FRAME_ID,
            f.latitude_deg,
            f.longitude_deg,
            f.altitude_m,
            f.bearing_rad,
            f.velocity_east_mps,
            f.velocity_north_mps,
            fix_colour(f.uav_id),
        )

    def fix_of_state(self, s: UavState, projection: LocalProjection) -> bytes:
        """The fix of a UAV state (what :func:`~sat_replay.log.fix.fix_from_state` gives),
        encoded without building the GeoFix."""
        latitude_deg, longitude_deg, altitude_m, bearing, east, north = fix_fields(s, projection)
        return wire.location_fix(
            s.t_s,
            FRAME_ID,
            latitude_deg,
            longitude_deg,
            altitude_m,
            bearing,
            east,
            north,
            fix_colour(s.uav_id),
        )

    def detections(self, d: DetectionSet) -> bytes:
        return wire.detection_set(d.t_s, d.uav_id, d.detections)

    def truth(self, t: TruthSet) -> bytes:
        return wire.truth_set(t.t_s, t.targets)

    def tracks(self, t: TrackSet) -> bytes:
        return wire.track_set(t.t_s, t.tracks, t.tentative)

    def grid(self, g: ProbabilityGrid) -> bytes:
        return wire.probability_grid(
            g.t_s, g.origin_x_m, g.origin_y_m, g.cell_size_m, g.nx, g.ny, g.values
        )

    def grid_foxglove(self, g: ProbabilityGrid) -> bytes:
        """A foxglove.Grid of float64 cells named ``probability``, row-major from (0, 0)."""
        return wire.foxglove_grid(g.t_s, g.origin_x_m, g.origin_y_m, g.cell_size_m, g.nx, g.values)

    def nvp(self, n: NvpSet) -> bytes:
        return wire.nvp_set(n.t_s, n.windows)

    def mavlink_raw(self, r: MavlinkRaw) -> bytes:
        return wire.mavlink_raw(
            r.t_s, r.system_id, r.component_id, r.message_id, r.data, r.bad, r.sent
        )

    def plan(self, p: Plan) -> bytes:
        m = plan_pb2.Plan(t_s=p.t_s, planner=p.planner, version=p.version)
        _stats_to_pb(p.stats, m.stats)
        for u in p.uavs:
            mu = m.uavs.add(uav_id=u.uav_id, order=u.order)
            for w in u.waypoints:
                mu.waypoints.add(x_m=w.x_m, y_m=w.y_m, loiter_s=w.loiter_s, target_id=w.target_id)
            _path_to_pb(u.path, mu.path)
        for s in p.stages:
            ms = m.stages.add(name=s.name, nodes=s.nodes)
            _path_to_pb(s.path, ms.path)
            _stats_to_pb(s.stats, ms.stats)
        for name, value in p.terms:
            m.terms.add(name=name, value=value)
        return m.SerializeToString()

    def event(self, e: Event) -> bytes:
        m = FoxLog(
            level=_LOG_LEVELS.get(e.level.lower(), FoxLog.UNKNOWN),
            message=e.message,
            name=e.name,
        )
        _set_stamp(m.timestamp, e.t_s)
        return m.SerializeToString() + self._trailer_bytes(e.t_s, e.level)

    def _trailer_bytes(self, t_s: float, level: str | None = None) -> bytes:
        trailer = self._trailer
        trailer.t_s = t_s
        if level is None:
            trailer.ClearField("level")
        else:
            trailer.level = level
        return trailer.SerializeToString()


def _stats_to_pb(s: SolverStats, m: plan_pb2.SolverStats) -> None:
    m.status = s.status
    m.objective = s.objective
    m.wall_s = s.wall_s
    m.iterations = s.iterations
    m.gap = s.gap
    m.message = s.message


def _path_to_pb(path: tuple[tuple[float, float], ...], out: Any) -> None:
    add = out.add
    for x_m, y_m in path:
        add(x_m=x_m, y_m=y_m)


_ENCODERS: dict[TopicKind, Callable[[Encoder, Any], bytes]] = {
    TopicKind.UAV_STATE: Encoder.uav_state,
    TopicKind.UAV_FIX: Encoder.fix,
    TopicKind.DETECTIONS: Encoder.detections,
    TopicKind.TRUTH: Encoder.truth,
    TopicKind.TRACKS: Encoder.tracks,
    TopicKind.GRID: Encoder.grid,
    TopicKind.GRID_FOXGLOVE: Encoder.grid_foxglove,
    TopicKind.NVP: Encoder.nvp,
    TopicKind.PLAN: Encoder.plan,
    TopicKind.EVENTS: Encoder.event,
    TopicKind.MAVLINK_RAW: Encoder.mavlink_raw,
}
