"""The MCAP sink: records everything the loop sees on the topics of the mission log format."""

from __future__ import annotations

from pathlib import Path

from sat_replay.log import topics
from sat_replay.log.fix import GeoFix
from sat_replay.log.writer import MissionWriter
from sat_replay.types import (
    DetectionSet,
    Event,
    MavlinkRaw,
    MissionConfig,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)


class McapSink:
    """``write_fix=False``: the source gives the autopilots' own fixes (``geo_fix``), so none
    is derived from the states."""

    def __init__(self, path: Path, config: MissionConfig, write_fix: bool = True) -> None:
        self.writer = MissionWriter(path, config, write_fix=write_fix)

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

    def close(self) -> None:
        self.writer.close()
