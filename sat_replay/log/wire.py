"""Fast protobuf encoders for the messages written every step or second (UAV state and fix,
detections, truth, tracks, grids, NVP windows).

Building these through the protobuf API (``add()`` of a repeated sub-message per element) costs
about twice the CPU time (docs/benchmarks.md); at 10 Hz per topic that would exceed the writer's
budget of 5 % of a simulation. These functions write the same messages straight in the protobuf wire
format with ``struct``: every field present (proto3 parsers accept explicit default values; the
decoded message equals the one the API would build; doubles keep their exact bits, -0.0 included).
The field numbers and types come from the generated descriptors at import time, and an import-time
check refuses a schema whose field types changed, so these cannot silently drift from the ``.proto``
files. tests/log/test_convert.py checks each against the protobuf API.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.Grid_pb2 import Grid as FoxGrid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from google.protobuf import timestamp_pb2
from google.protobuf.descriptor import FieldDescriptor

from sat_replay.log.pb import (
    detections_pb2,
    estimate_pb2,
    mavlink_pb2,
    trailer_pb2,
    truth_pb2,
    uav_pb2,
)

_WIRE_VARINT, _WIRE_FIXED64, _WIRE_LENGTH = 0, 1, 2
_WIRE_TYPES = {
    FieldDescriptor.TYPE_DOUBLE: _WIRE_FIXED64,
    FieldDescriptor.TYPE_UINT32: _WIRE_VARINT,
    FieldDescriptor.TYPE_SINT64: _WIRE_VARINT,
    FieldDescriptor.TYPE_INT64: _WIRE_VARINT,
    FieldDescriptor.TYPE_INT32: _WIRE_VARINT,
    FieldDescriptor.TYPE_MESSAGE: _WIRE_LENGTH,
    FieldDescriptor.TYPE_STRING: _WIRE_LENGTH,
    FieldDescriptor.TYPE_BYTES: _WIRE_LENGTH,
    FieldDescriptor.TYPE_FIXED32: 5,
    FieldDescriptor.TYPE_BOOL: _WIRE_VARINT,
}
_SMALL_VARINTS = [bytes((i,)) for i in range(128)]
_U64_LIMIT = 1 << 64
_I64_MIN, _I64_LIMIT = -(1 << 63), 1 << 63


def varint(value: int) -> bytes:
    """Base-128 varint of 0 <= value < 2**64."""
    if 0 <= value < 128:
        return _SMALL_VARINTS[value]
    if 0 < value < 16384:
        return bytes((value & 0x7F | 0x80, value >> 7))
    if not 0 <= value < _U64_LIMIT:
        raise ValueError(f"value {value} out of range for a 64-bit varint")
    out = bytearray()
    while value >= 128:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


small_varint = functools.lru_cache(maxsize=16384)(varint)
"""varint() for values that repeat (UAV ids, whole seconds, nanoseconds of a fixed time step):
the cache lookup costs a fifth of the encoding."""


def sint64(value: int) -> bytes:
    """Zig-zag varint of a signed 64-bit integer (protobuf ``sint64``)."""
    if not _I64_MIN <= value < _I64_LIMIT:
        raise ValueError(f"value {value} out of range for sint64")
    return varint((value << 1) ^ (value >> 63))


def uint32(value: int) -> bytes:
    if not 0 <= value < 1 << 32:
        raise ValueError(f"value {value} out of range for uint32")
    return small_varint(value)


def int64(value: int) -> bytes:
    """Varint of a signed 64-bit integer (two's complement for negatives: 10 bytes)."""
    if not _I64_MIN <= value < _I64_LIMIT:
        raise ValueError(f"value {value} out of range for int64")
    return varint(value & (_U64_LIMIT - 1))


def _key(message: Any, name: str, field_type: int) -> bytes:
    """The field key (number and wire type) of ``message.name``, checking its type."""
    field = message.DESCRIPTOR.fields_by_name[name]
    if field.type != field_type:
        raise RuntimeError(
            f"{message.DESCRIPTOR.full_name}.{name} changed type; update sat_replay/log/wire.py"
        )
    return varint((field.number << 3) | _WIRE_TYPES[field_type])


def _packed_key(message: Any, name: str) -> bytes:
    """The key of a packed ``repeated double`` field."""
    field = message.DESCRIPTOR.fields_by_name[name]
    if field.type != FieldDescriptor.TYPE_DOUBLE or not field.is_repeated or not field.is_packed:
        raise RuntimeError(
            f"{message.DESCRIPTOR.full_name}.{name} is no longer a packed repeated double"
        )
    return varint((field.number << 3) | _WIRE_LENGTH)


def _with_keys(message: Any, names: tuple[str, ...]) -> tuple[struct.Struct, list[bytes]]:
    """A Struct packing (key, double) pairs for the named double fields, and their keys."""
    keys = [_key(message, n, FieldDescriptor.TYPE_DOUBLE) for n in names]
    return struct.Struct("<" + "".join(f"{len(k)}sd" for k in keys)), keys


def _length_delimited(key: bytes, body: bytes) -> bytes:
    return key + varint(len(body)) + body


# UavState: uav_id, then six doubles
_UAV_ID = _key(uav_pb2.UavState, "uav_id", FieldDescriptor.TYPE_UINT32)
_UAV_DOUBLES, _UAV_KEYS = _with_keys(
    uav_pb2.UavState, ("t_s", "x_m", "y_m", "heading_rad", "speed_mps", "turn_rate_rps")
)


def uav_state(
    uav_id: int,
    t_s: float,
    x_m: float,
    y_m: float,
    heading_rad: float,
    speed_mps: float,
    turn_rate_rps: float,
) -> bytes:
    """``sat_replay.UavState`` bytes."""
    k = _UAV_KEYS
    return (
        _UAV_ID
        + uint32(uav_id)
        + _UAV_DOUBLES.pack(
            k[0], t_s, k[1], x_m, k[2], y_m, k[3], heading_rad, k[4], speed_mps, k[5], turn_rate_rps
        )
    )


# MavlinkRaw: t_s, system_id, component_id, message_id, data, bad, sent
_RAW_T, _RAW_T_KEYS = _with_keys(mavlink_pb2.MavlinkRaw, ("t_s",))
_RAW_SYSTEM = _key(mavlink_pb2.MavlinkRaw, "system_id", FieldDescriptor.TYPE_UINT32)
_RAW_COMPONENT = _key(mavlink_pb2.MavlinkRaw, "component_id", FieldDescriptor.TYPE_UINT32)
_RAW_MESSAGE = _key(mavlink_pb2.MavlinkRaw, "message_id", FieldDescriptor.TYPE_UINT32)
_RAW_DATA = _key(mavlink_pb2.MavlinkRaw, "data", FieldDescriptor.TYPE_BYTES)
_RAW_BAD = _key(mavlink_pb2.MavlinkRaw, "bad", FieldDescriptor.TYPE_BOOL)
_RAW_SENT = _key(mavlink_pb2.MavlinkRaw, "sent", FieldDescriptor.TYPE_BOOL)
_BOOLS = (b"\x00", b"\x01")


def mavlink_raw(
    t_s: float,
    system_id: int,
    component_id: int,
    message_id: int,
    data: bytes,
    bad: bool,
    sent: bool,
) -> bytes:
    """``sat_replay.MavlinkRaw`` bytes (a live link writes hundreds a second)."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise TypeError(f"MavlinkRaw data must be bytes, got {type(data).__name__}")
    return b"".join(
        (
            _RAW_T.pack(_RAW_T_KEYS[0], t_s),
            _RAW_SYSTEM,
            uint32(system_id),
            _RAW_COMPONENT,
            uint32(component_id),
            _RAW_MESSAGE,
            uint32(message_id),
            _RAW_DATA,
            varint(len(data)),
            data,
            _RAW_BAD,
            _BOOLS[bool(bad)],
            _RAW_SENT,
            _BOOLS[bool(sent)],
        )
    )


# DetectionSet: t_s, uav_id, detections { target_id, x_m, y_m }
_DS_T, _DS_T_KEYS = _with_keys(detections_pb2.DetectionSet, ("t_s",))
_DS_UAV = _key(detections_pb2.DetectionSet, "uav_id", FieldDescriptor.TYPE_UINT32)
_DS_ITEM = _key(detections_pb2.DetectionSet, "detections", FieldDescriptor.TYPE_MESSAGE)
_DET_ID = _key(detections_pb2.Detection, "target_id", FieldDescriptor.TYPE_SINT64)
_DET_XY, _DET_KEYS = _with_keys(detections_pb2.Detection, ("x_m", "y_m"))


@functools.lru_cache(maxsize=4096)
def _detection_head(target_id: int) -> bytes:
    """Key, length and target_id of a Detection item: all but its doubles (which have a fixed
    size), so the bytes before the doubles depend on the id alone and are cached."""
    id_field = _DET_ID + sint64(target_id)
    return _length_delimited(_DS_ITEM, id_field + bytes(_DET_XY.size))[: -_DET_XY.size]


def detection_set(t_s: float, uav_id: int, detections: Any) -> bytes:
    """``sat_replay.DetectionSet`` bytes of (target_id, x_m, y_m) items (objects with those
    attributes)."""
    parts = [_DS_T.pack(_DS_T_KEYS[0], t_s), _DS_UAV, uint32(uav_id)]
    kx, ky = _DET_KEYS
    pack = _DET_XY.pack
    head = _detection_head
    parts += [head(d.target_id) + pack(kx, d.x_m, ky, d.y_m) for d in detections]
    return b"".join(parts)


# TruthSet: t_s, targets { target_id, x_m, y_m, vx_mps, vy_mps }
_TS_T, _TS_T_KEYS = _with_keys(truth_pb2.TruthSet, ("t_s",))
_TS_ITEM = _key(truth_pb2.TruthSet, "targets", FieldDescriptor.TYPE_MESSAGE)
_TT_ID = _key(truth_pb2.TargetTruth, "target_id", FieldDescriptor.TYPE_SINT64)
_TT_VALUES, _TT_KEYS = _with_keys(truth_pb2.TargetTruth, ("x_m", "y_m", "vx_mps", "vy_mps"))


@functools.lru_cache(maxsize=4096)
def _truth_head(target_id: int) -> bytes:
    """Key, length and target_id of a TargetTruth item (see _detection_head)."""
    id_field = _TT_ID + sint64(target_id)
    return _length_delimited(_TS_ITEM, id_field + bytes(_TT_VALUES.size))[: -_TT_VALUES.size]


def truth_set(t_s: float, targets: Any) -> bytes:
    """``sat_replay.TruthSet`` bytes of objects with target_id, x_m, y_m, vx_mps, vy_mps."""
    parts = [_TS_T.pack(_TS_T_KEYS[0], t_s)]
    k0, k1, k2, k3 = _TT_KEYS
    pack = _TT_VALUES.pack
    head = _truth_head
    parts += [
        head(g.target_id) + pack(k0, g.x_m, k1, g.y_m, k2, g.vx_mps, k3, g.vy_mps) for g in targets
    ]
    return b"".join(parts)


# foxglove.LocationFix with a sat_replay.Trailer { t_s }
_FIX_STAMP = _key(LocationFix, "timestamp", FieldDescriptor.TYPE_MESSAGE)
_STAMP_SECONDS = _key(timestamp_pb2.Timestamp, "seconds", FieldDescriptor.TYPE_INT64)
_STAMP_NANOS = _key(timestamp_pb2.Timestamp, "nanos", FieldDescriptor.TYPE_INT32)
_FIX_FRAME = _key(LocationFix, "frame_id", FieldDescriptor.TYPE_STRING)
_FIX_GEO_KEYS = [
    _key(LocationFix, name, FieldDescriptor.TYPE_DOUBLE)
    for name in ("latitude", "longitude", "altitude", "heading")
]
_FIX_VELOCITY = _key(LocationFix, "velocity", FieldDescriptor.TYPE_MESSAGE)
_VECTOR3 = LocationFix.DESCRIPTOR.fields_by_name["velocity"].message_type._concrete_class
_VEL_KEYS = [_key(_VECTOR3, name, FieldDescriptor.TYPE_DOUBLE) for name in ("x", "y", "z")]
_VEL_BYTES = sum(len(k) + 8 for k in _VEL_KEYS)
_VEL_HEAD = _FIX_VELOCITY + varint(_VEL_BYTES)
_FIX_COLOUR = _key(LocationFix, "color", FieldDescriptor.TYPE_MESSAGE)
_COLOUR_DOUBLES, _COLOUR_KEYS = _with_keys(Color, ("r", "g", "b", "a"))
_TRAILER_T_KEY = _key(trailer_pb2.Trailer, "t_s", FieldDescriptor.TYPE_DOUBLE)
_FIX_TAIL = struct.Struct(
    "<"
    + "".join(f"{len(k)}sd" for k in _FIX_GEO_KEYS)
    + f"{len(_VEL_HEAD)}s"
    + "".join(f"{len(k)}sd" for k in _VEL_KEYS)
    + f"{len(_TRAILER_T_KEY)}sd"
)
"""latitude, longitude, altitude, heading, velocity {x, y, z}, then the Trailer's t_s: every
field after the timestamp and frame_id has a fixed size, so one pack writes them all."""
_NS_PER_S = 1_000_000_000
_STAMP_MAX_S = 9.2e9
"""Timestamps hold int64 ns; times beyond ~292 years (or not finite) get none."""


def stamp_ns(t_s: float) -> int | None:
    """round(t_s * 1e9) when a timestamp can hold it (|t_s| < 9.2e9 s), else None."""
    return round(t_s * _NS_PER_S) if -_STAMP_MAX_S < t_s < _STAMP_MAX_S else None


@functools.lru_cache(maxsize=64)
def _colour_field(rgba: tuple[float, float, float, float]) -> bytes:
    """LocationFix.color: every fix carries one (Rerun's MCAP converter writes GeoPoints whose
    colour column an ``.rrd`` check rejects when the fix has none)."""
    k = _COLOUR_KEYS
    body = _COLOUR_DOUBLES.pack(k[0], rgba[0], k[1], rgba[1], k[2], rgba[2], k[3], rgba[3])
    return _length_delimited(_FIX_COLOUR, body)


@functools.lru_cache(maxsize=64)
def _frame_field(frame_id: str) -> bytes:
    return _length_delimited(_FIX_FRAME, frame_id.encode())


GRID_FRAME_ID = "map"
"""The Foxglove frame id of the local planar frame."""
_MAP_FRAME_FIELD = _frame_field(GRID_FRAME_ID)


def _timestamp_field(key: bytes, t_s: float) -> bytes:
    """A google.protobuf.Timestamp field of t_s (empty when it cannot hold t_s)."""
    t_ns = stamp_ns(t_s)
    if t_ns is None:
        return b""
    seconds, nanos = divmod(t_ns, _NS_PER_S)  # nanos in [0, 1e9), as Timestamp requires
    body = _STAMP_SECONDS + (small_varint(seconds) if seconds >= 0 else int64(seconds))
    if nanos:
        body += _STAMP_NANOS + small_varint(nanos)
    return key + _SMALL_VARINTS[len(body)] + body


def location_fix(
    t_s: float,
    frame_id: str,
    latitude_deg: float,
    longitude_deg: float,
    altitude_m: float,
    bearing_rad: float,
    velocity_east_mps: float,
    velocity_north_mps: float,
    colour_rgba: tuple[float, float, float, float],
) -> bytes:
    """``foxglove.LocationFix`` bytes (timestamp = round(t_s * 1e9) ns, colour components in
    [0, 1]) and a Trailer t_s."""
    ka, kb, kc, kd = _FIX_GEO_KEYS
    vx, vy, vz = _VEL_KEYS
    frame = _MAP_FRAME_FIELD if frame_id == GRID_FRAME_ID else _frame_field(frame_id)
    return (
        _timestamp_field(_FIX_STAMP, t_s)
        + frame
        + _colour_field(colour_rgba)
        + _FIX_TAIL.pack(
            ka,
            latitude_deg,
            kb,
            longitude_deg,
            kc,
            altitude_m,
            kd,
            bearing_rad,
            _VEL_HEAD,
            vx,
            velocity_east_mps,
            vy,
            velocity_north_mps,
            vz,
            0.0,
            _TRAILER_T_KEY,
            t_s,
        )
    )


# TrackSet: t_s, tracks { target_id, mean[4] (packed), covariance[16] (packed), age_s },
# tentative { the same }
_TRACKS_T_KEY = _key(estimate_pb2.TrackSet, "t_s", FieldDescriptor.TYPE_DOUBLE)
_TRACKS_ITEM = _key(estimate_pb2.TrackSet, "tracks", FieldDescriptor.TYPE_MESSAGE)
_TENTATIVE_ITEM = _key(estimate_pb2.TrackSet, "tentative", FieldDescriptor.TYPE_MESSAGE)
_TRACK_ID = _key(estimate_pb2.TrackEstimate, "target_id", FieldDescriptor.TYPE_SINT64)
_TRACK_MEAN = _packed_key(estimate_pb2.TrackEstimate, "mean") + varint(4 * 8)
_TRACK_COV = _packed_key(estimate_pb2.TrackEstimate, "covariance") + varint(16 * 8)
_TRACK_AGE = _key(estimate_pb2.TrackEstimate, "age_s", FieldDescriptor.TYPE_DOUBLE)
_TRACK_BODY = struct.Struct(f"<{len(_TRACK_MEAN)}s4d{len(_TRACK_COV)}s16d{len(_TRACK_AGE)}sd")


@functools.lru_cache(maxsize=4096)
def _track_head(target_id: int, item: bytes = _TRACKS_ITEM) -> bytes:
    """Key, length and target_id of a TrackEstimate item (see _detection_head)."""
    id_field = _TRACK_ID + sint64(target_id)
    return _length_delimited(item, id_field + bytes(_TRACK_BODY.size))[: -_TRACK_BODY.size]


def track_set(t_s: float, tracks: Any, tentative: Any = ()) -> bytes:
    """``sat_replay.TrackSet`` bytes of TrackEstimate-like objects (4 means, 16 covariances);
    no tentative tracks write no bytes for them."""
    parts = [_TRACKS_T_KEY + struct.pack("<d", t_s)]
    pack = _TRACK_BODY.pack
    for item, group in ((_TRACKS_ITEM, tracks), (_TENTATIVE_ITEM, tentative)):
        for track in group:
            mean, cov = track.mean, track.covariance
            if len(mean) != 4 or len(cov) != 16:
                raise ValueError(f"track {track.target_id}: mean needs 4 values and covariance 16")
            parts.append(
                _track_head(track.target_id, item)
                + pack(_TRACK_MEAN, *mean, _TRACK_COV, *cov, _TRACK_AGE, track.age_s)
            )
    return b"".join(parts)


# NvpSet: t_s, windows { target_id, nvp_s, deadline_s, probability }
_NVP_T_KEY = _key(estimate_pb2.NvpSet, "t_s", FieldDescriptor.TYPE_DOUBLE)
_NVP_ITEM = _key(estimate_pb2.NvpSet, "windows", FieldDescriptor.TYPE_MESSAGE)
_NVP_ID = _key(estimate_pb2.NvpWindow, "target_id", FieldDescriptor.TYPE_SINT64)
_NVP_VALUES, _NVP_KEYS = _with_keys(estimate_pb2.NvpWindow, ("nvp_s", "deadline_s", "probability"))


@functools.lru_cache(maxsize=4096)
def _nvp_head(target_id: int) -> bytes:
    id_field = _NVP_ID + sint64(target_id)
    return _length_delimited(_NVP_ITEM, id_field + bytes(_NVP_VALUES.size))[: -_NVP_VALUES.size]


def nvp_set(t_s: float, windows: Any) -> bytes:
    """``sat_replay.NvpSet`` bytes of NvpWindow-like objects."""
    k0, k1, k2 = _NVP_KEYS
    pack = _NVP_VALUES.pack
    parts = [_NVP_T_KEY + struct.pack("<d", t_s)]
    parts += [
        _nvp_head(w.target_id) + pack(k0, w.nvp_s, k1, w.deadline_s, k2, w.probability)
        for w in windows
    ]
    return b"".join(parts)


# ProbabilityGrid: t_s, origin_x_m, origin_y_m, cell_size_m, nx, ny, values (packed)
_GRID_DOUBLES, _GRID_KEYS = _with_keys(
    estimate_pb2.ProbabilityGrid, ("t_s", "origin_x_m", "origin_y_m", "cell_size_m")
)
_GRID_NX = _key(estimate_pb2.ProbabilityGrid, "nx", FieldDescriptor.TYPE_UINT32)
_GRID_NY = _key(estimate_pb2.ProbabilityGrid, "ny", FieldDescriptor.TYPE_UINT32)
_GRID_VALUES = _packed_key(estimate_pb2.ProbabilityGrid, "values")


def probability_grid(
    t_s: float,
    origin_x_m: float,
    origin_y_m: float,
    cell_size_m: float,
    nx: int,
    ny: int,
    values: Any,
) -> bytes:
    """``sat_replay.ProbabilityGrid`` bytes."""
    k0, k1, k2, k3 = _GRID_KEYS
    cells = struct.pack(f"<{len(values)}d", *values)
    return b"".join(
        (
            _GRID_DOUBLES.pack(k0, t_s, k1, origin_x_m, k2, origin_y_m, k3, cell_size_m),
            _GRID_NX,
            uint32(nx),
            _GRID_NY,
            uint32(ny),
            _GRID_VALUES,
            varint(len(cells)),
            cells,
        )
    )


# foxglove.Grid of float64 "probability" cells, with a Trailer { t_s }
def _foxglove_grid_constants() -> bytes:
    """The fields every grid shares, serialized once by the protobuf API: frame_id, identity
    orientation, cell_stride 8, one float64 field named probability at offset 0. Protobuf
    merges concatenated messages, so these bytes plus the varying fields make one Grid."""
    from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField

    grid = FoxGrid(
        frame_id=GRID_FRAME_ID,
        cell_stride=8,
        fields=[PackedElementField(name="probability", offset=0, type=PackedElementField.FLOAT64)],
    )
    grid.pose.orientation.w = 1.0
    return grid.SerializeToString()


_FOX_GRID_CONSTANT = _foxglove_grid_constants()
_FOX_GRID_STAMP = _key(FoxGrid, "timestamp", FieldDescriptor.TYPE_MESSAGE)
_FOX_POSE = _key(FoxGrid, "pose", FieldDescriptor.TYPE_MESSAGE)
_POSE_CLASS = FoxGrid.DESCRIPTOR.fields_by_name["pose"].message_type._concrete_class
_POSE_POSITION = _key(_POSE_CLASS, "position", FieldDescriptor.TYPE_MESSAGE)
_POSITION_KEYS = [_key(_VECTOR3, n, FieldDescriptor.TYPE_DOUBLE) for n in ("x", "y")]
_FOX_CELL = _key(FoxGrid, "cell_size", FieldDescriptor.TYPE_MESSAGE)
_VECTOR2 = FoxGrid.DESCRIPTOR.fields_by_name["cell_size"].message_type._concrete_class
_CELL_KEYS = [_key(_VECTOR2, n, FieldDescriptor.TYPE_DOUBLE) for n in ("x", "y")]
_FOX_COLUMNS = _key(FoxGrid, "column_count", FieldDescriptor.TYPE_FIXED32)
_FOX_ROW_STRIDE = _key(FoxGrid, "row_stride", FieldDescriptor.TYPE_FIXED32)
_FOX_DATA = _key(FoxGrid, "data", FieldDescriptor.TYPE_BYTES)
_XY_BYTES = sum(len(k) + 8 for k in _POSITION_KEYS)
_POSITION_HEAD = _POSE_POSITION + varint(_XY_BYTES)
_POSE_HEAD = _FOX_POSE + varint(len(_POSITION_HEAD) + _XY_BYTES)
_CELL_HEAD = _FOX_CELL + varint(sum(len(k) + 8 for k in _CELL_KEYS))
_FOX_GRID_FIXED = struct.Struct(
    f"<{len(_POSE_HEAD) + len(_POSITION_HEAD)}s"
    + "".join(f"{len(k)}sd" for k in _POSITION_KEYS)
    + f"{len(_CELL_HEAD)}s"
    + "".join(f"{len(k)}sd" for k in _CELL_KEYS)
    + f"{len(_FOX_COLUMNS)}sI{len(_FOX_ROW_STRIDE)}sI"
    + f"{len(_TRAILER_T_KEY)}sd"
)


def foxglove_grid(
    t_s: float, origin_x_m: float, origin_y_m: float, cell_size_m: float, nx: int, values: Any
) -> bytes:
    """``foxglove.Grid`` bytes: row-major float64 cells from the corner at the origin."""
    if not 0 < nx < 1 << 29:
        raise ValueError(f"grid column count {nx} out of range")
    px, py = _POSITION_KEYS
    cx, cy = _CELL_KEYS
    cells = struct.pack(f"<{len(values)}d", *values)
    return b"".join(
        (
            _FOX_GRID_CONSTANT,
            _timestamp_field(_FOX_GRID_STAMP, t_s),
            _FOX_GRID_FIXED.pack(
                _POSE_HEAD + _POSITION_HEAD,
                px,
                origin_x_m,
                py,
                origin_y_m,
                _CELL_HEAD,
                cx,
                cell_size_m,
                cy,
                cell_size_m,
                _FOX_COLUMNS,
                nx,
                _FOX_ROW_STRIDE,
                8 * nx,
                _TRAILER_T_KEY,
                t_s,
            ),
            _FOX_DATA,
            varint(len(cells)),
            cells,
        )
    )
