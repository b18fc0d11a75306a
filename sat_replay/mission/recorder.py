"""The MCAP sink: records everything the loop sees on the topics of the mission log format."""

from __future__ import annotations

import contextlib
from pathlib import Path

from sat_replay.log import topics
from sat_replay.log.errors import LogWriteError
from sat_replay.log.fix import GeoFix
from sat_replay.log.writer import MissionWriter
from sat_replay.outputs import publish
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


class McapSink:
    """Writes ``path`` in this process; with ``publish_to``, :meth:`close` renames the finished
    log there (:func:`sat_replay.outputs.publish`). ``write_fix=False``: the source gives the
    autopilots' own fixes (``geo_fix``), so none is derived from the states."""

    def __init__(
        self,
        path: Path,
        config: MissionConfig,
        write_fix: bool = True,
        publish_to: Path | None = None,
    ) -> None:
        self.writer = MissionWriter(path, config, write_fix=write_fix)
        self.path = Path(path)
        self.publish_to = publish_to
        self._published = False

    def uav_state(self, state: UavState) -> None:
        self.writer.write_uav_state(state)

    def scan(self, scan: DetectionSet) -> None:
        self.writer.write_detections(scan)

    def truth_scan(self, scan: DetectionSet) -> None:
        self.writer.write_detections(scan, topics.TRUTH_DETECTIONS)

    def truth(self, truth: TruthSet) -> None:
        self.writer.write_truth(truth)

    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None:
        self.writer.write_tracks(tracks)
        if grid is not None:
            self.writer.write_grid(grid)
        self.writer.write_nvp(nvp)

    def plan(self, plan: Plan) -> None:
        self.writer.write_plan(plan)

    def event(self, event: Event) -> None:
        self.writer.write_event(event)

    def geo_fix(self, fix: GeoFix) -> None:
        self.writer.write_geo_fix(fix)

    def mavlink_raw(self, raw: MavlinkRaw) -> None:
        self.writer.write_mavlink_raw(raw)

    def close(self, end: MissionEnd | None = None) -> None:
        """Write ``end`` (the ``sat_replay.mission_end`` record, when given), finish the log,
        and publish it. Idempotent."""
        if self.writer.closed:
            return
        try:
            if end is not None:
                self.writer.write_mission_end(end)
        finally:
            self.writer.close()
        if self.publish_to is not None:
            try:
                publish(self.path, self.publish_to)
            except OSError as exc:
                raise LogWriteError(self.path, f"cannot rename the log ({exc.strerror})") from None
            self._published = True

    def discard(self) -> None:
        """End the recording of a run that failed: finished, not renamed, removed."""
        if not self.writer.closed:
            with contextlib.suppress(LogWriteError, OSError):
                self.writer.close(sync=False)
        if not self._published:
            self.path.unlink(missing_ok=True)
