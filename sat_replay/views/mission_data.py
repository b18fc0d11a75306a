"""A mission log read once into memory, in the shapes the recording needs.

UAV states become numpy columns per UAV (they are the bulk of a log); the sparser messages stay
domain objects. Also what the log does not state directly: the area shown and the FOV radius.

Only physical messages are read (:class:`~sat_replay.replay.contents.ContentFilter`: finite,
inside the mission's bounds), so no NaN or 1e300 reaches Rerun; the configuration's values are
used only when it passes its checks (a log whose configuration does not is still shown, its
area from its data and without FOV circles).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sat_replay.geodesy import LocalProjection
from sat_replay.log import topics as mtopics
from sat_replay.log.reader import LogSummary, MissionReader
from sat_replay.replay.contents import ContentFilter
from sat_replay.replay.world_of import view_bounds
from sat_replay.types import (
    Area,
    DetectionSet,
    Event,
    MissionConfig,
    NvpSet,
    ParamValue,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)


@dataclass(frozen=True)
class UavSeries:
    """One UAV's states as columns: times (s), position (m), heading (rad), speed (m/s)."""

    uav_id: int
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    speed_mps: np.ndarray

    @property
    def xy_m(self) -> np.ndarray:
        return np.column_stack([self.x_m, self.y_m])

    def at(self, t_s: float) -> int | None:
        """Index of the last state at or before ``t_s`` (None if there is none)."""
        k = int(np.searchsorted(self.t_s, t_s, side="right")) - 1
        return k if k >= 0 else None


@dataclass
class MissionData:
    """Everything the recording draws from one log (times in s of mission time)."""

    path: Path
    config: MissionConfig
    summary: LogSummary
    uavs: dict[int, UavSeries] = field(default_factory=dict)
    truth: list[TruthSet] = field(default_factory=list)
    detections: list[DetectionSet] = field(default_factory=list)
    truth_detections: list[DetectionSet] = field(default_factory=list)
    """The scans' true origins (a simulated sensor with errors): false alarms have NO_TARGET."""
    tracks: list[TrackSet] = field(default_factory=list)
    grids: list[ProbabilityGrid] = field(default_factory=list)
    nvp: list[NvpSet] = field(default_factory=list)
    plans: list[Plan] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    config_checked: bool = True
    """Whether the configuration passed its checks (its values are used only then)."""
    notes: list[str] = field(default_factory=list)
    """What was not shown, and why (a configuration out of its ranges, skipped messages)."""
    skipped_messages: int = 0
    """Messages left out because their channel's record is lost (a damaged log)."""

    @property
    def params(self) -> Mapping[str, ParamValue]:
        return self.config.params if self.config_checked else {}


def load_mission(path: str | Path) -> MissionData:
    """Read every topic of a mission log (SatReplayError on a log that cannot be read)."""
    columns: dict[int, list[tuple[float, float, float, float, float]]] = defaultdict(list)
    with MissionReader(path) as reader:
        data = MissionData(Path(path), reader.config, reader.summary)
        bounds, why = view_bounds(Path(path), reader.config)
        contents = ContentFilter(bounds)
        data.config_checked = not why
        data.notes += [why] if why else []
        lists: dict[str, list] = {
            mtopics.TRUTH: data.truth,
            mtopics.DETECTIONS: data.detections,
            mtopics.TRUTH_DETECTIONS: data.truth_detections,
            mtopics.TRACKS: data.tracks,
            mtopics.GRID: data.grids,
            mtopics.NVP: data.nvp,
            mtopics.PLAN: data.plans,
            mtopics.EVENTS: data.events,
        }
        for topic, t_s, obj in reader.messages():
            if not contents.keep(topic, t_s, obj):
                continue
            if isinstance(obj, UavState):
                columns[obj.uav_id].append(
                    (obj.t_s, obj.x_m, obj.y_m, obj.heading_rad, obj.speed_mps)
                )
                continue
            target = lists.get(topic)
            if target is not None:
                target.append(obj)
        data.skipped_messages = reader.unknown_channel_messages
    if contents.skipped:
        data.notes.append(f"{Path(path).name}: {contents.note()}")
    if data.skipped_messages:
        lost = f"{data.skipped_messages} messages skipped (their channel's record is lost)"
        data.notes.append(f"{Path(path).name}: {lost}")
    for uav_id, rows in sorted(columns.items()):
        a = np.asarray(rows, dtype=float)
        data.uavs[uav_id] = UavSeries(uav_id, a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4])
    return data


def geodetic_projection(data: MissionData) -> LocalProjection | None:
    """The local projection about the mission's geodetic origin (None for an origin it refuses,
    e.g. within 1 degree of a pole)."""
    try:
        return LocalProjection(data.config.origin)
    except ValueError:
        return None


def _param(params: Mapping[str, ParamValue], *names: str) -> float | None:
    for name in names:
        value = params.get(name)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if number and math.isfinite(value):  # type: ignore[arg-type]
            return float(value)  # type: ignore[arg-type]
    return None


def fov_radius_m(data: MissionData) -> float | None:
    """The sensor's FOV radius (params ``fov_radius_m``, else the planner's), None if unknown."""
    planner_params = data.config.planner_params if data.config_checked else {}
    radius = _param(data.params, "fov_radius_m") or _param(planner_params, "fov_radius_m")
    return radius if radius is not None and radius > 0 else None


def uav_speed_mps(data: MissionData, uav_id: int, t_s: float) -> float | None:
    """The UAV's logged speed at ``t_s`` (last state before), else params ``speed_mps``."""
    series = data.uavs.get(uav_id)
    if series is not None:
        k = series.at(t_s)
        if k is not None and series.speed_mps[k] > 0:
            return float(series.speed_mps[k])
    speed = _param(data.params, "speed_mps")
    return speed if speed is not None and speed > 0 else None


def mission_area(data: MissionData) -> Area:
    """The area shown: the probability grid's extent when the log has one; else the ``sat``
    scenario's [0, area_x] x [0, area_y]; else the extent of the positions in the log plus 5 %.
    ``wrap`` from params ``wrap`` (the periodic boundary of 5.7.1)."""
    wrap = bool(data.params.get("wrap", False))
    if data.grids:
        g = data.grids[0]
        return Area(
            g.origin_x_m,
            g.origin_y_m,
            g.origin_x_m + g.nx * g.cell_size_m,
            g.origin_y_m + g.ny * g.cell_size_m,
            wrap,
        )
    area_x, area_y = _param(data.params, "area_x"), _param(data.params, "area_y")
    if area_x and area_y and area_x > 0 and area_y > 0:
        return Area(0.0, 0.0, area_x, area_y, wrap)
    return Area(*_data_extent(data), wrap=False)


def _data_extent(data: MissionData) -> tuple[float, float, float, float]:
    chunks = [s.xy_m for s in data.uavs.values()]
    chunks += [np.array([(t.x_m, t.y_m) for t in s.targets]) for s in data.truth[::10]]
    chunks += [np.array([t.mean[:2] for t in s.tracks]) for s in data.tracks]
    chunks = [c.reshape(-1, 2) for c in chunks if len(c)]
    if not chunks:
        return (0.0, 0.0, 1.0, 1.0)
    xy = np.concatenate(chunks)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    margin = 0.05 * max(float(np.max(hi - lo)), 1.0)
    return (lo[0] - margin, lo[1] - margin, hi[0] + margin, hi[1] + margin)
