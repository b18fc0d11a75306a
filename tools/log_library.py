"""The mcap library's reader and writer and protobuf's own encoder, used the way
``sat_replay.log`` would use them, for ``tools/bench_log.py --library`` to compare against the
project's scanner (``log/scan.py``), writer (``log/mcapfile.py``) and wire encoder
(``log/wire.py``) on the same messages.

Each function here gives what the project's code gives (the same domain objects in the same
order, the same messages in the file, bytes that parse to the same protobuf message);
``bench_log`` checks that before it times them.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory

from sat_replay.geodesy import LocalProjection
from sat_replay.log import topics as mtopics
from sat_replay.log.decode import decoder_for
from sat_replay.log.encode import FRAME_ID, NS_PER_S, Encoder, time_ns
from sat_replay.log.fix import fix_colour, fix_from_state
from sat_replay.log.mcapfile import McapFileWriter
from sat_replay.log.pb import detections_pb2, estimate_pb2, trailer_pb2, truth_pb2, uav_pb2
from sat_replay.log.topics import TopicKind
from sat_replay.log.writer import DEFAULT_CHUNK_SIZE_BYTES, DEFAULT_CHUNK_SPAN_S

RawRecord = tuple[str, str, bytes, int, bytes]
"""(topic, schema name, schema data, log_ns, message data) of one message of a log."""


# --- reading -------------------------------------------------------------------------------


def primary_topics(path: Path) -> list[str]:
    """The topics ``MissionReader.messages()`` reads by default (all but the views)."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return [
        c.topic
        for c in summary.channels.values()
        if (kind := mtopics.kind_of(c.topic)) is not None and not kind.is_view
    ]


def read_with_library(
    path: Path, topic_names: list[str], *, decode: bool = True, log_time_order: bool = True
) -> Iterator[tuple[str, float, Any]]:
    """``(topic, t_s, obj)`` as ``MissionReader.messages(topic_names)`` yields them, through
    ``mcap.reader.make_reader(...).iter_messages`` and the project's decoders (obj is the raw
    bytes when not ``decode``)."""
    decoders: dict[int, Callable[[bytes], Any]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _, channel, message in reader.iter_messages(
            topics=topic_names, log_time_order=log_time_order
        ):
            data: Any = message.data
            if decode:
                decode_fn = decoders.get(channel.id)
                if decode_fn is None:
                    kind = mtopics.kind_of(channel.topic)
                    assert kind is not None
                    decode_fn = decoders[channel.id] = decoder_for(
                        kind, mtopics.uav_id_of(channel.topic)
                    )
                data = decode_fn(data)
            yield channel.topic, message.log_time / NS_PER_S, data


def read_protobuf_with_library(path: Path, topic_names: list[str]) -> int:
    """The messages read into protobuf objects by mcap-protobuf-support's decoder (one step
    short of domain objects); returns their count."""
    count = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _ in reader.iter_decoded_messages(topics=topic_names):
            count += 1
    return count


def raw_records(path: Path) -> list[RawRecord]:
    """Every message of a log in file order, with its channel's schema."""
    out: list[RawRecord] = []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert schema is not None
            out.append((channel.topic, schema.name, schema.data, message.log_time, message.data))
    return out


# --- writing -------------------------------------------------------------------------------


def write_with_library(
    path: Path, records: list[RawRecord], *, chunk_size: int, compressed: bool
) -> int:
    """The messages written by ``mcap.writer.Writer`` (zstd at its own level, or none);
    returns the file's size."""
    compression = CompressionType.ZSTD if compressed else CompressionType.NONE
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=chunk_size, compression=compression)
        writer.start(profile="", library="mcap-python")
        add_records(records, writer.register_schema, writer.register_channel, writer.add_message)
        writer.finish()
    return path.stat().st_size


def write_with_project(path: Path, records: list[RawRecord], *, compressed: bool) -> int:
    """The messages written by the project's ``McapFileWriter`` with MissionWriter's chunking;
    returns the file's size."""
    writer = McapFileWriter(
        path,
        chunk_size_bytes=DEFAULT_CHUNK_SIZE_BYTES,
        chunk_span_ns=time_ns(DEFAULT_CHUNK_SPAN_S),
        compression="zstd" if compressed else "none",
    )
    add_records(
        records,
        writer.add_schema,
        lambda topic, encoding, schema_id: writer.add_channel(topic, encoding, schema_id, None),
        writer.add_message,
    )
    writer.close(sync=False)
    return path.stat().st_size


def add_records(
    records: list[RawRecord],
    add_schema: Callable[[str, str, bytes], int],
    add_channel: Callable[[str, str, int], int],
    add_message: Callable[[int, int, bytes, int], None],
) -> None:
    """Give a writer the messages, each schema and channel before its first message."""
    schema_ids: dict[str, int] = {}
    channel_ids: dict[str, int] = {}
    for topic, schema_name, schema_data, log_ns, data in records:
        channel_id = channel_ids.get(topic)
        if channel_id is None:
            if schema_name not in schema_ids:
                schema_ids[schema_name] = add_schema(schema_name, "protobuf", schema_data)
            channel_id = channel_ids[topic] = add_channel(
                topic, "protobuf", schema_ids[schema_name]
            )
        add_message(channel_id, log_ns, data, log_ns)


# --- encoding ------------------------------------------------------------------------------


def _trailer(t_s: float) -> bytes:
    return trailer_pb2.Trailer(t_s=t_s).SerializeToString()


def _stamp(stamp: Any, t_s: float) -> None:
    stamp.seconds, stamp.nanos = divmod(round(t_s * NS_PER_S), NS_PER_S)


def api_uav_state(s: Any) -> bytes:
    return uav_pb2.UavState(
        uav_id=s.uav_id,
        t_s=s.t_s,
        x_m=s.x_m,
        y_m=s.y_m,
        heading_rad=s.heading_rad,
        speed_mps=s.speed_mps,
        turn_rate_rps=s.turn_rate_rps,
    ).SerializeToString()


def api_fix_of_state(s: Any, plane: LocalProjection) -> bytes:
    fix = fix_from_state(s, plane)
    m = LocationFix(
        frame_id=FRAME_ID,
        latitude=fix.latitude_deg,
        longitude=fix.longitude_deg,
        altitude=fix.altitude_m,
        heading=fix.bearing_rad,
    )
    _stamp(m.timestamp, fix.t_s)
    m.velocity.x, m.velocity.y = fix.velocity_east_mps, fix.velocity_north_mps
    m.color.r, m.color.g, m.color.b, m.color.a = fix_colour(fix.uav_id)
    return m.SerializeToString() + _trailer(fix.t_s)


def api_detections(d: Any) -> bytes:
    m = detections_pb2.DetectionSet(t_s=d.t_s, uav_id=d.uav_id)
    for x in d.detections:
        m.detections.add(target_id=x.target_id, x_m=x.x_m, y_m=x.y_m)
    return m.SerializeToString()


def api_truth(t: Any) -> bytes:
    m = truth_pb2.TruthSet(t_s=t.t_s)
    for g in t.targets:
        m.targets.add(target_id=g.target_id, x_m=g.x_m, y_m=g.y_m, vx_mps=g.vx_mps, vy_mps=g.vy_mps)
    return m.SerializeToString()


def api_tracks(t: Any) -> bytes:
    m = estimate_pb2.TrackSet(t_s=t.t_s)
    for e in t.tracks:
        m.tracks.add(target_id=e.target_id, mean=e.mean, covariance=e.covariance, age_s=e.age_s)
    return m.SerializeToString()


def api_grid(g: Any) -> bytes:
    return estimate_pb2.ProbabilityGrid(
        t_s=g.t_s,
        origin_x_m=g.origin_x_m,
        origin_y_m=g.origin_y_m,
        cell_size_m=g.cell_size_m,
        nx=g.nx,
        ny=g.ny,
        values=g.values,
    ).SerializeToString()


def api_grid_foxglove(g: Any) -> bytes:
    m = Grid(
        frame_id=FRAME_ID,
        column_count=g.nx,
        row_stride=8 * g.nx,
        cell_stride=8,
        data=struct.pack(f"<{len(g.values)}d", *g.values),
    )
    _stamp(m.timestamp, g.t_s)
    m.pose.position.x, m.pose.position.y = g.origin_x_m, g.origin_y_m
    m.pose.orientation.w = 1.0
    m.cell_size.x = m.cell_size.y = g.cell_size_m
    m.fields.add(name="probability", offset=0, type=PackedElementField.FLOAT64)
    return m.SerializeToString() + _trailer(g.t_s)


def api_nvp(n: Any) -> bytes:
    m = estimate_pb2.NvpSet(t_s=n.t_s)
    for w in n.windows:
        m.windows.add(
            target_id=w.target_id, nvp_s=w.nvp_s, deadline_s=w.deadline_s, probability=w.probability
        )
    return m.SerializeToString()


def encoders(plane: LocalProjection) -> dict[TopicKind, tuple[Callable[[Any], bytes], ...]]:
    """Per topic kind that ``log/wire.py`` writes: (the project's encoder, protobuf's)."""
    ours = Encoder()
    return {
        TopicKind.UAV_STATE: (ours.uav_state, api_uav_state),
        TopicKind.UAV_FIX: (
            lambda s: ours.fix_of_state(s, plane),
            lambda s: api_fix_of_state(s, plane),
        ),
        TopicKind.DETECTIONS: (ours.detections, api_detections),
        TopicKind.TRUTH: (ours.truth, api_truth),
        TopicKind.TRACKS: (ours.tracks, api_tracks),
        TopicKind.GRID: (ours.grid, api_grid),
        TopicKind.GRID_FOXGLOVE: (ours.grid_foxglove, api_grid_foxglove),
        TopicKind.NVP: (ours.nvp, api_nvp),
    }
