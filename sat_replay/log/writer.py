"""``MissionWriter``: records a mission into an MCAP mission log.

Time base: every message's MCAP ``log_time`` and ``publish_time`` are the mission time
``round(t_s * 1e9)`` in nanoseconds since the mission start (t_s = 0 is the epoch, log time 0);
the message itself also carries ``t_s`` as a double, exactly.

Chunking and flushing: a chunk is finished when its uncompressed records reach
``chunk_size_bytes`` (256 KiB by default) or its messages span ``chunk_span_s`` of mission time
(10 s by default), whichever comes first, and goes to the OS at once. A field recorder that dies
loses at most the chunk in progress, i.e. at most 10 s of data; 256 KiB keeps zstd at a good
ratio (a mission is ~4 MB compressed) while a chunk stays small to decompress when a viewer
seeks. Chunks are cut on mission time, not wall-clock time, so the same run gives the same file.
``fsync=True`` also forces every chunk to the disk (survives power loss, not just a killed
process), at the cost of a disk flush per chunk.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.well_known import MessageEncoding, SchemaEncoding

import sat_replay
from sat_replay.log import topics, wire
from sat_replay.log.config_json import MISSION_METADATA_KEY, MISSION_METADATA_NAME, config_to_json
from sat_replay.log.encode import DOMAIN_TYPES, MESSAGE_CLASSES, NS_PER_S, Encoder, time_ns
from sat_replay.log.errors import LogWriteError
from sat_replay.log.fix import GeoFix
from sat_replay.log.mcapfile import Compression, McapFileWriter
from sat_replay.log.mission_end import MISSION_END_NAME, mission_end_to_metadata
from sat_replay.log.topics import TopicKind
from sat_replay.types import (
    DetectionSet,
    Event,
    MavlinkRaw,
    MissionConfig,
    MissionEnd,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)

MAX_T_S = 1.8e10
"""Log times are unsigned 64-bit nanoseconds: t_s below 1.8e10 s (570 years) fit."""
DEFAULT_CHUNK_SIZE_BYTES = 256 * 1024
_ENCODE_ERRORS = (ValueError, TypeError, OverflowError)
DEFAULT_CHUNK_SPAN_S = 10.0
LIBRARY = f"sat_replay/{sat_replay.__version__}"


class MissionWriter:
    """Writes one mission log. Use as a context manager; not thread-safe.

    ``write_fix`` adds ``/uav/<id>/fix`` (foxglove.LocationFix) beside every UAV state,
    ``write_foxglove_grid`` adds ``/estimate/grid/foxglove`` (foxglove.Grid) beside every grid.
    Raises LogWriteError for a time, topic or value that cannot be stored; the file is left
    valid up to the last finished chunk and :meth:`close` still finishes it.
    """

    def __init__(
        self,
        path: str | Path,
        config: MissionConfig,
        *,
        chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
        chunk_span_s: float = DEFAULT_CHUNK_SPAN_S,
        compression: Compression = "zstd",
        fsync: bool = False,
        write_fix: bool = True,
        write_foxglove_grid: bool = True,
    ) -> None:
        from sat_replay.geodesy import LocalProjection  # pyproj: for writing, not for reading

        self.path = Path(path)
        self.config = config
        try:
            self._projection = LocalProjection(config.origin)
        except ValueError as exc:
            raise LogWriteError(self.path, f"mission config origin: {exc}") from None
        if not (math.isfinite(chunk_span_s) and chunk_span_s > 0):
            raise LogWriteError(self.path, f"chunk_span_s must be > 0, got {chunk_span_s!r}")
        mission_json = config_to_json(config)
        try:
            self._file = McapFileWriter(
                self.path,
                chunk_size_bytes=chunk_size_bytes,
                chunk_span_ns=time_ns(chunk_span_s),
                compression=compression,
                fsync=fsync,
                library=LIBRARY,
            )
        except OSError as exc:
            raise LogWriteError(self.path, f"cannot create the log ({exc.strerror})") from None
        except ValueError as exc:
            raise LogWriteError(self.path, str(exc)) from None
        self._file.add_metadata(MISSION_METADATA_NAME, {MISSION_METADATA_KEY: mission_json})
        self._add_message: Callable[[int, int, bytes, int], None] = self._file.add_message
        """McapFileWriter.add_message(channel_id, log_ns, data, publish_ns) while open."""
        self._encoder = Encoder()
        self._write_fix = write_fix
        self._write_foxglove_grid = write_foxglove_grid
        self._schema_ids: dict[TopicKind, int] = {}
        self._channels: dict[str, _Channel] = {}
        self._uav_channels: dict[int, tuple[_Channel, _Channel]] = {}

    # --- context manager ------------------------------------------------------------------

    def __enter__(self) -> MissionWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self, sync: bool = True) -> None:
        """Finish the log: last chunk, summary, footer, fsync (unless not ``sync``).
        Idempotent."""
        self._add_message = self._refuse_write
        self._file.close(sync)

    def abandon(self) -> None:
        """Let go of the file in this process, unfinished: another process (a forked child
        holding this writer) finishes it."""
        self._add_message = self._refuse_write
        self._file.abandon()

    @property
    def closed(self) -> bool:
        return self._file.closed

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._file.message_count

    @property
    def pending_messages(self) -> int:
        """Messages of the chunk in progress: what a crash now would lose."""
        return self._file.pending_messages

    # --- writing --------------------------------------------------------------------------

    def write(self, topic: str, t_s: float, obj: Any) -> None:
        """Write ``obj`` on ``topic`` at mission time ``t_s`` (s, >= 0; the MCAP log time).

        Writes exactly the one message: views (fix, foxglove grid) come from the typed methods.
        """
        kind = topics.kind_of(topic)
        if kind is None:
            raise LogWriteError(self.path, f"{topic!r} is not a mission-log topic")
        expected = DOMAIN_TYPES[kind]
        if type(obj) is not expected:
            raise LogWriteError(
                self.path,
                f"topic {topic} carries {expected.__name__}, got {type(obj).__name__}",
            )
        uav_id = getattr(obj, "uav_id", None)
        if kind in (TopicKind.UAV_STATE, TopicKind.UAV_FIX) and uav_id != topics.uav_id_of(topic):
            raise LogWriteError(self.path, f"topic {topic} got a message of UAV {uav_id}")
        self._write(topic, kind, t_s, obj)

    # The three methods below run for every simulation step: each is written out flat (one
    # call into the file writer per message), which halves their cost against _write().

    def write_uav_state(self, state: UavState) -> None:
        """``/uav/<id>/state`` and (unless disabled) its geodetic ``/uav/<id>/fix``."""
        pair = self._uav_channels.get(state.uav_id)
        if pair is None:
            pair = self._uav_channel_pair(state.uav_id)
        t_s = state.t_s
        if not 0.0 <= t_s < MAX_T_S:  # also refuses NaN
            raise self._time_error(pair[0].topic, t_s)
        t_ns = round(t_s * NS_PER_S)
        try:
            data = wire.uav_state(
                state.uav_id,
                t_s,
                state.x_m,
                state.y_m,
                state.heading_rad,
                state.speed_mps,
                state.turn_rate_rps,
            )
        except _ENCODE_ERRORS as exc:
            raise LogWriteError(self.path, f"{pair[0].topic} at t={t_s!r} s: {exc}") from None
        add = self._add_message
        add(pair[0].id, t_ns, data, t_ns)
        if self._write_fix:
            add(pair[1].id, t_ns, self._encoder.fix_of_state(state, self._projection), t_ns)

    def write_detections(self, detections: DetectionSet, topic: str = topics.DETECTIONS) -> None:
        """A scan on ``topic``: /detections, or /truth/detections for its true origins."""
        t_s = detections.t_s
        if not 0.0 <= t_s < MAX_T_S:
            raise self._time_error(topic, t_s)
        try:
            data = wire.detection_set(t_s, detections.uav_id, detections.detections)
        except _ENCODE_ERRORS as exc:
            raise LogWriteError(self.path, f"{topic} at t={t_s!r} s: {exc}") from None
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._add_channel(topic, TopicKind.DETECTIONS)
        t_ns = round(t_s * NS_PER_S)
        self._add_message(channel.id, t_ns, data, t_ns)

    def write_truth(self, truth: TruthSet) -> None:
        t_s = truth.t_s
        if not 0.0 <= t_s < MAX_T_S:
            raise self._time_error(topics.TRUTH, t_s)
        try:
            data = wire.truth_set(t_s, truth.targets)
        except _ENCODE_ERRORS as exc:
            raise LogWriteError(self.path, f"{topics.TRUTH} at t={t_s!r} s: {exc}") from None
        channel = self._channels.get(topics.TRUTH)
        if channel is None:
            channel = self._add_channel(topics.TRUTH, TopicKind.TRUTH)
        t_ns = round(t_s * NS_PER_S)
        self._add_message(channel.id, t_ns, data, t_ns)

    def write_geo_fix(self, fix: GeoFix) -> None:
        """``/uav/<id>/fix`` from a geodetic fix of its own (an importer's or a live link's,
        beside states written with ``write_fix=False``)."""
        try:
            topic = topics.uav_fix_topic(fix.uav_id)
        except ValueError as exc:
            raise LogWriteError(self.path, str(exc)) from None
        self._write(topic, TopicKind.UAV_FIX, fix.t_s, fix)

    def write_mavlink_raw(self, raw: MavlinkRaw) -> None:
        """``/mavlink/raw``: one packet of a live link."""
        t_s = raw.t_s
        if not 0.0 <= t_s < MAX_T_S:
            raise self._time_error(topics.MAVLINK_RAW, t_s)
        try:
            data = wire.mavlink_raw(
                t_s, raw.system_id, raw.component_id, raw.message_id, raw.data, raw.bad, raw.sent
            )
        except _ENCODE_ERRORS as exc:
            raise LogWriteError(self.path, f"{topics.MAVLINK_RAW} at t={t_s!r} s: {exc}") from None
        channel = self._channels.get(topics.MAVLINK_RAW)
        if channel is None:
            channel = self._add_channel(topics.MAVLINK_RAW, TopicKind.MAVLINK_RAW)
        t_ns = round(t_s * NS_PER_S)
        self._add_message(channel.id, t_ns, data, t_ns)

    def write_tracks(self, tracks: TrackSet) -> None:
        self._write(topics.TRACKS, TopicKind.TRACKS, tracks.t_s, tracks)

    def write_grid(self, grid: ProbabilityGrid) -> None:
        """``/estimate/grid`` and (unless disabled) ``/estimate/grid/foxglove``."""
        self._write(topics.GRID, TopicKind.GRID, grid.t_s, grid)
        if self._write_foxglove_grid:
            self._write(topics.GRID_FOXGLOVE, TopicKind.GRID_FOXGLOVE, grid.t_s, grid)

    def write_nvp(self, nvp: NvpSet) -> None:
        self._write(topics.NVP, TopicKind.NVP, nvp.t_s, nvp)

    def write_plan(self, plan: Plan) -> None:
        self._write(topics.PLAN, TopicKind.PLAN, plan.t_s, plan)

    def write_event(self, event: Event) -> None:
        self._write(topics.EVENTS, TopicKind.EVENTS, event.t_s, event)

    def write_mission_end(self, end: MissionEnd) -> None:
        """The ``sat_replay.mission_end`` record (:mod:`sat_replay.log.mission_end`): how the
        mission ended. Written once, after the last message; :meth:`close` follows."""
        if self.closed:
            raise LogWriteError(self.path, "write after close")
        try:
            self._file.add_metadata(MISSION_END_NAME, mission_end_to_metadata(end))
        except OSError as exc:
            reason = f"cannot write the mission end ({exc.strerror})"
            raise LogWriteError(self.path, reason) from None

    def write_all(self, objects: Iterable[Any]) -> None:
        """Write domain objects of any topic type, each with its typed method."""
        for obj in objects:
            method = _TYPED_METHODS.get(type(obj))
            if method is None:
                raise LogWriteError(self.path, f"no topic carries {type(obj).__name__}")
            method(self, obj)

    # --- internals ------------------------------------------------------------------------

    def _write(self, topic: str, kind: TopicKind, t_s: float, obj: Any) -> None:
        if not 0.0 <= t_s < MAX_T_S:  # also refuses NaN
            raise self._time_error(topic, t_s)
        try:
            data = self._encoder.encode(kind, obj)
        except _ENCODE_ERRORS as exc:
            raise LogWriteError(self.path, f"{topic} at t={t_s!r} s: {exc}") from None
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._add_channel(topic, kind)
        t_ns = round(t_s * NS_PER_S)  # the MCAP log time: ns since mission start
        self._add_message(channel.id, t_ns, data, t_ns)

    def _time_error(self, topic: str, t_s: float) -> LogWriteError:
        return LogWriteError(
            self.path,
            f"{topic}: t_s must be finite and >= 0 (log times count ns from mission start), "
            f"got {t_s!r}",
        )

    def _refuse_write(self, channel_id: int, t_ns: int, data: bytes, publish_ns: int) -> None:
        """What ``_add_message`` becomes once the log is closed."""
        raise LogWriteError(self.path, "write after close")

    def _uav_channel_pair(self, uav_id: int) -> tuple[_Channel, _Channel]:
        try:
            state_topic, fix_topic = topics.uav_state_topic(uav_id), topics.uav_fix_topic(uav_id)
        except ValueError as exc:
            raise LogWriteError(self.path, str(exc)) from None
        pair = (
            self._channels.get(state_topic) or self._add_channel(state_topic, TopicKind.UAV_STATE),
            self._channels.get(fix_topic) or self._add_channel(fix_topic, TopicKind.UAV_FIX),
        )
        self._uav_channels[uav_id] = pair
        return pair

    def _add_channel(self, topic: str, kind: TopicKind) -> _Channel:
        if self._file.closed:
            raise LogWriteError(self.path, "write after close")
        schema_id = self._schema_ids.get(kind)
        if schema_id is None:
            # mcap_protobuf loads the mcap library's writer: only a log being written needs it
            from mcap_protobuf.schema import build_file_descriptor_set

            message_class = MESSAGE_CLASSES[kind]
            schema_id = self._file.add_schema(
                message_class.DESCRIPTOR.full_name,
                SchemaEncoding.Protobuf,
                build_file_descriptor_set(message_class).SerializeToString(),
            )
            self._schema_ids[kind] = schema_id
        channel_id = self._file.add_channel(topic, MessageEncoding.Protobuf, schema_id, None)
        channel = self._channels[topic] = _Channel(channel_id, topic)
        return channel


class _Channel:
    """A channel of the log: its id and topic."""

    __slots__ = ("id", "topic")

    def __init__(self, channel_id: int, topic: str) -> None:
        self.id = channel_id
        self.topic = topic


_TYPED_METHODS: dict[type, Any] = {
    UavState: MissionWriter.write_uav_state,
    DetectionSet: MissionWriter.write_detections,
    TruthSet: MissionWriter.write_truth,
    TrackSet: MissionWriter.write_tracks,
    ProbabilityGrid: MissionWriter.write_grid,
    NvpSet: MissionWriter.write_nvp,
    Plan: MissionWriter.write_plan,
    Event: MissionWriter.write_event,
    GeoFix: MissionWriter.write_geo_fix,
    MavlinkRaw: MissionWriter.write_mavlink_raw,
}
