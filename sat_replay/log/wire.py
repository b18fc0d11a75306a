"""Fast protobuf encoders for the 10 Hz messages (UAV state and fix, detections, truth).

Building these through the protobuf API costs 2-17 µs a message here (``add()`` of a repeated
sub-message alone ~1.7 µs); at 10 Hz per topic that would exceed the writer's budget of 5 % of a
simulation. These functions write the same messages straight in the protobuf wire format with
``struct``: every field present (proto3 parsers accept explicit default values; the decoded
message equals the one the API would build; doubles keep their exact bits, -0.0 included). The
field numbers and types come from the generated descriptors at import time, and an
import-time check refuses a schema whose field types changed, so these cannot silently drift
from the ``.proto`` files. tests/test_log_convert.py checks each against the protobuf API.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from google.protobuf import timestamp_pb2
from google.protobuf.descriptor import FieldDescriptor

from sat_replay.log.pb import detections_pb2, trailer_pb2, truth_pb2, uav_pb2

_WIRE_VARINT, _WIRE_FIXED64, _WIRE_LENGTH = 0, 1, 2
_WIRE_TYPES = {
    FieldDescriptor.TYPE_DOUBLE: _WIRE_FIXED64,
    FieldDescriptor.TYPE_UINT32: _WIRE_VARINT,
    FieldDescriptor.TYPE_SINT64: _WIRE_VARINT,
    FieldDescriptor.TYPE_INT64: _WIRE_VARINT,
    FieldDescriptor.TYPE_INT32: _WIRE_VARINT,
    FieldDescriptor.TYPE_MESSAGE: _WIRE_LENGTH,
    FieldDescriptor.TYPE_STRING: _WIRE_LENGTH,
}
_SMALL_VARINTS = [bytes((i,)) for i in range(128)]
_U64_LIMIT = 1 << 64
_I64_MIN, _I64_LIMIT = -(1 << 63), 1 << 63


def varint(value: int) -> bytes:
    """Base-128 varint of 0 <= value < 2**64."""
    if 0 <= value < 128:
        return _SMALL_VARINTS[value]
    if not 0 <= value < _U64_LIMIT:
        raise ValueError(f"value {value} out of range for a 64-bit varint")
    out = bytearray()
    while value >= 128:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def sint64(value: int) -> bytes:
    """Zig-zag varint of a signed 64-bit integer (protobuf ``sint64``)."""
    if not _I64_MIN <= value < _I64_LIMIT:
        raise ValueError(f"value {value} out of range for sint64")
    return varint((value << 1) ^ (value >> 63))


def uint32(value: int) -> bytes:
    if not 0 <= value < 1 << 32:
        raise ValueError(f"value {value} out of range for uint32")
    return varint(value)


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
_FIX_GEO, _FIX_GEO_KEYS = _with_keys(LocationFix, ("latitude", "longitude", "altitude", "heading"))
_FIX_VELOCITY = _key(LocationFix, "velocity", FieldDescriptor.TYPE_MESSAGE)
_VECTOR3 = LocationFix.DESCRIPTOR.fields_by_name["velocity"].message_type._concrete_class
_VEL, _VEL_KEYS = _with_keys(_VECTOR3, ("x", "y", "z"))
_TRAILER_T, _TRAILER_T_KEYS = _with_keys(trailer_pb2.Trailer, ("t_s",))
_NS_PER_S = 1_000_000_000
_STAMP_MAX_S = 9.2e9
"""Timestamps hold int64 ns; times beyond ~292 years (or not finite) get none."""


def stamp_ns(t_s: float) -> int | None:
    """round(t_s * 1e9) when a timestamp can hold it (|t_s| < 9.2e9 s), else None."""
    return round(t_s * _NS_PER_S) if -_STAMP_MAX_S < t_s < _STAMP_MAX_S else None


def location_fix(
    t_s: float,
    frame_id: str,
    latitude_deg: float,
    longitude_deg: float,
    altitude_m: float,
    bearing_rad: float,
    velocity_east_mps: float,
    velocity_north_mps: float,
) -> bytes:
    """``foxglove.LocationFix`` bytes (timestamp = round(t_s * 1e9) ns) and a Trailer t_s."""
    t_ns = stamp_ns(t_s)
    if t_ns is None:
        stamp = b""
    else:
        seconds, nanos = divmod(t_ns, _NS_PER_S)
        stamp = _length_delimited(
            _FIX_STAMP, _STAMP_SECONDS + int64(seconds) + _STAMP_NANOS + varint(nanos)
        )
    ka, kb, kc, kd = _FIX_GEO_KEYS
    vx, vy, vz = _VEL_KEYS
    return b"".join(
        (
            stamp,
            _length_delimited(_FIX_FRAME, frame_id.encode()),
            _FIX_GEO.pack(ka, latitude_deg, kb, longitude_deg, kc, altitude_m, kd, bearing_rad),
            _length_delimited(
                _FIX_VELOCITY,
                _VEL.pack(vx, velocity_east_mps, vy, velocity_north_mps, vz, 0.0),
            ),
            _TRAILER_T.pack(_TRAILER_T_KEYS[0], t_s),
        )
    )
