"""Protobuf bytes of a topic -> domain objects: :func:`decoder_for` gives, per topic kind, a
function from message bytes to the domain object that :class:`~sat_replay.log.encode.Encoder`
wrote (the same values, bit for bit)."""

from __future__ import annotations

import dataclasses
import struct
from collections.abc import Callable
from typing import Any

from foxglove_schemas_protobuf.Grid_pb2 import Grid as FoxGrid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix as FoxLocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log as FoxLog
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from google.protobuf.message import DecodeError

from sat_replay.log.encode import NS_PER_S
from sat_replay.log.fix import GeoFix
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
    MavlinkRaw,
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
    new_detection,
)

_LEVEL_NAMES = {FoxLog.DEBUG: "debug", FoxLog.INFO: "info", FoxLog.WARNING: "warning"}
_LEVEL_NAMES |= {FoxLog.ERROR: "error", FoxLog.FATAL: "fatal"}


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
        raise RuntimeError(f"{cls.__name__} changed; update sat_replay/log/decode.py")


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
        detections=tuple([new_detection(d.target_id, d.x_m, d.y_m) for d in m.detections]),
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
    return TrackSet(m.t_s, _track_estimates(m.tracks), _track_estimates(m.tentative))


def _track_estimates(items: Any) -> tuple[TrackEstimate, ...]:
    return tuple(
        [TrackEstimate(t.target_id, tuple(t.mean), tuple(t.covariance), t.age_s) for t in items]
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
