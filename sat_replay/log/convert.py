"""Domain types <-> protobuf bytes, and MissionConfig <-> the JSON of the mission metadata.

Writing: an :class:`Encoder` (one per writer; it reuses its protobuf messages, so it is not
thread-safe) turns a domain object into the serialized message of its topic. Reading:
:func:`decoder_for` gives, per topic kind, a function from message bytes to a domain object.
Values cross exactly: every float is a protobuf ``double``, so what is read compares equal to
what was written (NaN objectives and gaps included, -0.0 keeps its sign).

Foxglove messages (``LocationFix``, ``Grid``, ``Log``) carry the exact ``t_s`` (and an event's
free-form level) in a :class:`~sat_replay.log.pb.trailer_pb2.Trailer` appended to their bytes;
see ``schemas/trailer.proto``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
from collections.abc import Callable, Mapping
from typing import Any

from foxglove_schemas_protobuf.Grid_pb2 import Grid as FoxGrid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix as FoxLocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log as FoxLog
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from google.protobuf.message import DecodeError, Message

from sat_replay.log import wire
from sat_replay.log.geodesy import GeoFix, LocalTangentPlane, bearing_from_heading, velocity_en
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
    Detection,
    DetectionSet,
    Event,
    GeoOrigin,
    MavlinkRaw,
    MissionConfig,
    NvpSet,
    NvpWindow,
    Plan,
    PlanStage,
    ProbabilityGrid,
    SolverStats,
    TargetTruth,
    TrackEstimate,
    TrackSet,
    TruthSet,
    UavPlan,
    UavState,
    Waypoint,
)

FRAME_ID = wire.GRID_FRAME_ID
"""Foxglove frame of the local planar frame (x east, y north): "map"."""
NS_PER_S = 1_000_000_000
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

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
_LEVEL_NAMES = {FoxLog.DEBUG: "debug", FoxLog.INFO: "info", FoxLog.WARNING: "warning"}
_LEVEL_NAMES |= {FoxLog.ERROR: "error", FoxLog.FATAL: "fatal"}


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

    # Frequent messages go through sat_replay.log.wire (struct-built wire format, 2-5x faster).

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
        )

    def fix_of_state(self, s: UavState, plane: LocalTangentPlane) -> bytes:
        """The fix of a UAV state (what :func:`~sat_replay.log.geodesy.fix_from_state` gives),
        encoded without building the GeoFix."""
        latitude_deg, longitude_deg, altitude_m = plane.to_geodetic(s.x_m, s.y_m)
        heading, speed = s.heading_rad, s.speed_mps
        if -_TWO_PI < heading < _TWO_PI:  # geodesy.velocity_en / bearing_from_heading inlined
            east, north = speed * math.cos(heading), speed * math.sin(heading)
            bearing = (_HALF_PI - heading) % _TWO_PI
            bearing = 0.0 if bearing == _TWO_PI else bearing
        else:
            east, north = velocity_en(speed, heading)
            bearing = bearing_from_heading(heading)
        return wire.location_fix(
            s.t_s, FRAME_ID, latitude_deg, longitude_deg, altitude_m, bearing, east, north
        )

    def detections(self, d: DetectionSet) -> bytes:
        return wire.detection_set(d.t_s, d.uav_id, d.detections)

    def truth(self, t: TruthSet) -> bytes:
        return wire.truth_set(t.t_s, t.targets)

    def tracks(self, t: TrackSet) -> bytes:
        return wire.track_set(t.t_s, t.tracks)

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


# --- decoding ------------------------------------------------------------------------------

MessageDecodeError = (DecodeError, ValueError, TypeError, struct.error, OverflowError)
"""What a decoder raises on bytes that are not a valid message of its topic."""


# Reading builds ~300 000 small frozen dataclasses a mission; their generated __init__ (one
# object.__setattr__ per field) is half the cost of a read. The domain types read most are
# built here by filling the instance __dict__ directly: the same objects (same class, fields,
# equality, hash), made in about half the time. Only for dataclasses without __post_init__,
# __slots__ or non-init fields, and the field names are checked at import, so a change of
# sat_replay/types.py fails loudly here instead of building wrong objects.

_new = object.__new__


def _check_fields(cls: type, names: tuple[str, ...]) -> None:
    actual = tuple(f.name for f in dataclasses.fields(cls))
    if (
        actual != names
        or hasattr(cls, "__post_init__")
        or "__slots__" in vars(cls)
        or not all(f.init for f in dataclasses.fields(cls))
    ):
        raise RuntimeError(f"{cls.__name__} changed; update sat_replay/log/convert.py")


_check_fields(
    UavState, ("uav_id", "t_s", "x_m", "y_m", "heading_rad", "speed_mps", "turn_rate_rps")
)
_check_fields(Detection, ("target_id", "x_m", "y_m"))
_check_fields(TargetTruth, ("target_id", "x_m", "y_m", "vx_mps", "vy_mps"))
_check_fields(NvpWindow, ("target_id", "nvp_s", "deadline_s", "probability"))
_check_fields(DetectionSet, ("t_s", "uav_id", "detections"))
_check_fields(TruthSet, ("t_s", "targets"))
_check_fields(
    GeoFix,
    (
        "uav_id",
        "t_s",
        "latitude_deg",
        "longitude_deg",
        "altitude_m",
        "bearing_rad",
        "velocity_east_mps",
        "velocity_north_mps",
    ),
)


def _detection(target_id: int, x_m: float, y_m: float) -> Detection:
    obj = _new(Detection)
    obj.__dict__.update(target_id=target_id, x_m=x_m, y_m=y_m)
    return obj


def _target_truth(target_id: int, x_m: float, y_m: float, vx_mps: float, vy_mps: float) -> Any:
    obj = _new(TargetTruth)
    obj.__dict__.update(target_id=target_id, x_m=x_m, y_m=y_m, vx_mps=vx_mps, vy_mps=vy_mps)
    return obj


def _nvp_window(target_id: int, nvp_s: float, deadline_s: float, probability: float) -> Any:
    obj = _new(NvpWindow)
    obj.__dict__.update(
        target_id=target_id, nvp_s=nvp_s, deadline_s=deadline_s, probability=probability
    )
    return obj


def decode_uav_state(data: bytes) -> UavState:
    m = uav_pb2.UavState.FromString(data)
    obj = _new(UavState)
    obj.__dict__.update(
        uav_id=m.uav_id,
        t_s=m.t_s,
        x_m=m.x_m,
        y_m=m.y_m,
        heading_rad=m.heading_rad,
        speed_mps=m.speed_mps,
        turn_rate_rps=m.turn_rate_rps,
    )
    return obj


def _trailer(data: bytes) -> trailer_pb2.Trailer:
    return trailer_pb2.Trailer.FromString(data)


def _stamp_s(stamp: Any) -> float:
    return stamp.seconds + stamp.nanos / NS_PER_S


def decode_fix(data: bytes, uav_id: int) -> GeoFix:
    m = FoxLocationFix.FromString(data)
    trailer = _trailer(data)
    t_s = trailer.t_s if trailer.HasField("t_s") else _stamp_s(m.timestamp)
    v = m.velocity
    obj = _new(GeoFix)
    obj.__dict__.update(
        uav_id=uav_id,
        t_s=t_s,
        latitude_deg=m.latitude,
        longitude_deg=m.longitude,
        altitude_m=m.altitude,
        bearing_rad=m.heading,
        velocity_east_mps=v.x,
        velocity_north_mps=v.y,
    )
    return obj


def decode_detections(data: bytes) -> DetectionSet:
    m = detections_pb2.DetectionSet.FromString(data)
    obj = _new(DetectionSet)
    obj.__dict__.update(
        t_s=m.t_s,
        uav_id=m.uav_id,
        detections=tuple([_detection(d.target_id, d.x_m, d.y_m) for d in m.detections]),
    )
    return obj


def decode_truth(data: bytes) -> TruthSet:
    m = truth_pb2.TruthSet.FromString(data)
    obj = _new(TruthSet)
    obj.__dict__.update(
        t_s=m.t_s,
        targets=tuple(
            [_target_truth(g.target_id, g.x_m, g.y_m, g.vx_mps, g.vy_mps) for g in m.targets]
        ),
    )
    return obj


def decode_tracks(data: bytes) -> TrackSet:
    m = estimate_pb2.TrackSet.FromString(data)
    return TrackSet(
        m.t_s,
        tuple(
            [
                TrackEstimate(t.target_id, tuple(t.mean), tuple(t.covariance), t.age_s)
                for t in m.tracks
            ]
        ),
    )


def decode_grid(data: bytes) -> ProbabilityGrid:
    m = estimate_pb2.ProbabilityGrid.FromString(data)
    return ProbabilityGrid(
        m.t_s, m.origin_x_m, m.origin_y_m, m.cell_size_m, m.nx, m.ny, tuple(m.values)
    )


def decode_grid_foxglove(data: bytes) -> ProbabilityGrid:
    """A foxglove.Grid written by :meth:`Encoder.grid_foxglove` back into a ProbabilityGrid."""
    m = FoxGrid.FromString(data)
    trailer = _trailer(data)
    t_s = trailer.t_s if trailer.HasField("t_s") else _stamp_s(m.timestamp)
    fields = list(m.fields)
    if (
        m.cell_stride != 8
        or m.column_count <= 0
        or m.row_stride != 8 * m.column_count
        or len(fields) != 1
        or fields[0].type != PackedElementField.FLOAT64
        or fields[0].offset != 0
        or len(m.data) % m.row_stride
    ):
        raise ValueError("foxglove.Grid is not a grid of float64 probabilities")
    nx = m.column_count
    values = struct.unpack(f"<{len(m.data) // 8}d", m.data)
    position = m.pose.position
    return ProbabilityGrid(
        t_s, position.x, position.y, m.cell_size.x, nx, len(values) // nx, values
    )


def decode_nvp(data: bytes) -> NvpSet:
    m = estimate_pb2.NvpSet.FromString(data)
    return NvpSet(
        m.t_s,
        tuple([NvpWindow(w.target_id, w.nvp_s, w.deadline_s, w.probability) for w in m.windows]),
    )


def _stats_from_pb(m: plan_pb2.SolverStats) -> SolverStats:
    return SolverStats(m.status, m.objective, m.wall_s, m.iterations, m.gap, m.message)


def _path_from_pb(path: Any) -> tuple[tuple[float, float], ...]:
    return tuple([(p.x_m, p.y_m) for p in path])


def decode_plan(data: bytes) -> Plan:
    m = plan_pb2.Plan.FromString(data)
    uavs = tuple(
        UavPlan(
            u.uav_id,
            tuple(Waypoint(w.x_m, w.y_m, w.loiter_s, w.target_id) for w in u.waypoints),
            _path_from_pb(u.path),
            tuple(u.order),
        )
        for u in m.uavs
    )
    stages = tuple(
        PlanStage(s.name, _path_from_pb(s.path), tuple(s.nodes), _stats_from_pb(s.stats))
        for s in m.stages
    )
    terms = tuple((t.name, t.value) for t in m.terms)
    return Plan(m.t_s, m.planner, m.version, uavs, _stats_from_pb(m.stats), stages, terms)


def decode_event(data: bytes) -> Event:
    m = FoxLog.FromString(data)
    trailer = _trailer(data)
    t_s = trailer.t_s if trailer.HasField("t_s") else _stamp_s(m.timestamp)
    level = trailer.level if trailer.HasField("level") else _LEVEL_NAMES.get(m.level, "info")
    return Event(t_s, m.name, m.message, level)


def decode_mavlink_raw(data: bytes) -> MavlinkRaw:
    m = mavlink_pb2.MavlinkRaw.FromString(data)
    return MavlinkRaw(m.t_s, m.system_id, m.component_id, m.message_id, m.data, m.bad, m.sent)


_DECODERS: dict[TopicKind, Callable[[bytes], Any]] = {
    TopicKind.UAV_STATE: decode_uav_state,
    TopicKind.DETECTIONS: decode_detections,
    TopicKind.TRUTH: decode_truth,
    TopicKind.TRACKS: decode_tracks,
    TopicKind.GRID: decode_grid,
    TopicKind.GRID_FOXGLOVE: decode_grid_foxglove,
    TopicKind.NVP: decode_nvp,
    TopicKind.PLAN: decode_plan,
    TopicKind.EVENTS: decode_event,
    TopicKind.MAVLINK_RAW: decode_mavlink_raw,
}


def decoder_for(kind: TopicKind, uav_id: int | None = None) -> Callable[[bytes], Any]:
    """The bytes -> domain object function of a topic kind (``uav_id`` for fix topics).

    The function raises one of :data:`MessageDecodeError` on bytes it cannot decode.
    """
    if kind is TopicKind.UAV_FIX:
        fix_uav_id = 0 if uav_id is None else uav_id
        return lambda data: decode_fix(data, fix_uav_id)
    return _DECODERS[kind]


# --- mission configuration <-> metadata JSON -------------------------------------------------

MISSION_METADATA_NAME = "sat_replay.mission"
"""Name of the MCAP metadata record that holds the mission configuration."""
MISSION_METADATA_KEY = "mission_json"
"""The record's one key; its value is the JSON text of the configuration."""
MISSION_FORMAT = "sat_replay.mission"
MISSION_FORMAT_VERSION = 1


class MissionConfigFormatError(ValueError):
    """The mission metadata JSON is malformed or of an unsupported version."""


def config_to_json(config: MissionConfig) -> str:
    """The JSON text of a configuration (Python's json: non-finite floats as NaN/Infinity)."""
    doc = {
        "format": MISSION_FORMAT,
        "format_version": MISSION_FORMAT_VERSION,
        "scenario": config.scenario,
        "seed": config.seed,
        "duration_s": config.duration_s,
        "planner": config.planner,
        "planner_version": config.planner_version,
        "origin": {
            "latitude_deg": config.origin.latitude_deg,
            "longitude_deg": config.origin.longitude_deg,
            "altitude_m": config.origin.altitude_m,
        },
        "params": dict(config.params),
        "planner_params": dict(config.planner_params),
        "software": dict(config.software),
        "source": config.source,
        "provenance": dict(config.provenance),
    }
    return json.dumps(doc, separators=(",", ":"))


def config_from_json(text: str) -> MissionConfig:
    """Parse and check the JSON written by :func:`config_to_json` (json only, no eval).

    Raises MissionConfigFormatError naming the field at fault.
    """
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise MissionConfigFormatError(f"mission metadata is not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise MissionConfigFormatError("mission metadata JSON is not an object")
    version = doc.get("format_version")
    if doc.get("format") != MISSION_FORMAT or not _is_int(version):
        raise MissionConfigFormatError(
            f"mission metadata lacks format {MISSION_FORMAT!r} with an integer format_version"
        )
    if version != MISSION_FORMAT_VERSION:
        raise MissionConfigFormatError(
            f"mission metadata has format_version {version}; this sat_replay reads version "
            f"{MISSION_FORMAT_VERSION} (upgrade sat_replay to read newer logs)"
        )
    origin = _field(doc, "origin", dict)
    return MissionConfig(
        scenario=_field(doc, "scenario", str),
        seed=_int_field(doc, "seed"),
        duration_s=_number_field(doc, "duration_s"),
        planner=_field(doc, "planner", str),
        planner_version=_field(doc, "planner_version", str),
        origin=GeoOrigin(
            _number_field(origin, "latitude_deg", "origin."),
            _number_field(origin, "longitude_deg", "origin."),
            _number_field(origin, "altitude_m", "origin."),
        ),
        params=_params_field(doc, "params"),
        planner_params=_params_field(doc, "planner_params"),
        software=_str_map_field(doc, "software"),
        source=_field(doc, "source", str),
        provenance=_str_map_field(doc, "provenance"),
    )


_JSON_NAMES: dict[type, str] = {dict: "object", str: "string"}


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _field(doc: Mapping[str, Any], key: str, kind: type, prefix: str = "") -> Any:
    value = doc.get(key)
    if not isinstance(value, kind):
        raise MissionConfigFormatError(
            f"mission metadata field {prefix}{key!r} must be a JSON {_JSON_NAMES[kind]}, "
            f"got {type(value).__name__}"
        )
    return value


def _int_field(doc: Mapping[str, Any], key: str) -> int:
    value = doc.get(key)
    if not _is_int(value):
        raise MissionConfigFormatError(f"mission metadata field {key!r} must be an integer")
    return int(value)  # type: ignore[arg-type]


def _number_field(doc: Mapping[str, Any], key: str, prefix: str = "") -> float:
    value = doc.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionConfigFormatError(f"mission metadata field {prefix}{key!r} must be a number")
    return value


def _params_field(doc: Mapping[str, Any], key: str) -> dict[str, float | int | str | bool]:
    params = _field(doc, key, dict)
    for name, value in params.items():
        if not isinstance(value, int | float | str | bool):
            raise MissionConfigFormatError(
                f"mission metadata {key}[{name!r}] must be a number, string or boolean"
            )
    return dict(params)


def _str_map_field(doc: Mapping[str, Any], key: str) -> dict[str, str]:
    values = _field(doc, key, dict)
    if not all(isinstance(v, str) for v in values.values()):
        raise MissionConfigFormatError(f"mission metadata {key} values must be strings")
    return dict(values)
