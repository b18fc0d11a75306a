"""What every layer of a mission recording shares: the stream, the mission, its paths and area,
and the columnar helpers (times, flattened truth) computed once."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache, cached_property
from itertools import chain
from operator import attrgetter

import numpy as np
import pyarrow as pa
import rerun as rr
from numpy.typing import ArrayLike

from sat_replay.types import Area, TrackEstimate, TrackSet
from sat_replay.views.entities import TIMELINE, MissionPaths
from sat_replay.views.mission_data import MissionData, fov_radius_m, uav_speed_mps
from sat_replay.views.visits import planned_visits

TRUTH_MATCH_S = 0.5
"""A track set is compared with the last truth at most this long before it (s)."""


def time_column(t_s: np.ndarray) -> rr.TimeColumn:
    """The ``mission_time`` column of times ``t_s`` (s), exact to the nanosecond (the log's own
    resolution: rounded, where Rerun would truncate t * 1e9)."""
    ns = np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


@cache
def _strip_type() -> pa.DataType:
    """Arrow type of a batch of LineStrip2D, as the SDK builds it."""
    return rr.components.LineStrip2DBatch([np.zeros((2, 2))]).as_arrow_array().type


def strips_array(points_m: np.ndarray) -> pa.Array:
    """Equal-length line strips (n, k, 2) as one Arrow LineStrip2D array, built in one go (the
    SDK accepts an array of its own type as is; its numpy path loops over the strips)."""
    points = np.asarray(points_m, dtype=np.float32).reshape(-1, np.shape(points_m)[-2], 2)
    n, k = points.shape[0], points.shape[1]
    strip_type = _strip_type()
    point_type = strip_type.value_type
    flat = pa.array(points.reshape(-1), type=point_type.value_type)
    values = pa.FixedSizeListArray.from_arrays(flat, type=point_type)
    offsets = pa.array(np.arange(n + 1, dtype=np.int32) * k)
    return pa.ListArray.from_arrays(offsets, values, type=strip_type)


_TRUTH_FIELDS = attrgetter("x_m", "y_m", "vx_mps", "vy_mps")
_TRACK_FIELDS = attrgetter("mean", "covariance")
_ID = attrgetter("target_id")


def last_at_or_before(times_s: np.ndarray, t_s: ArrayLike) -> np.ndarray:
    """Index of the last entry of the sorted ``times_s`` at or before each ``t_s`` (-1: none);
    1 ns of tolerance for times that went through float seconds."""
    return np.searchsorted(times_s, np.asarray(t_s, dtype=float) + 1e-9, side="right") - 1


@dataclass(frozen=True)
class FlatSets:
    """Sets of objects over time, flattened: row k holds ``counts[k]`` objects."""

    t_s: np.ndarray
    counts: np.ndarray
    rows: np.ndarray
    ids: np.ndarray
    values: np.ndarray


def _flat_tracks(
    sets: list[TrackSet], group: Callable[[TrackSet], tuple[TrackEstimate, ...]]
) -> FlatSets:
    """One group of every track set (confirmed or tentative), flattened; ``values`` (m, 20)."""
    counts = np.fromiter((len(group(s)) for s in sets), np.int64, len(sets))
    tracks = [t for s in sets for t in group(s)]
    values = np.array([m + c for m, c in map(_TRACK_FIELDS, tracks)], dtype=float)
    return FlatSets(
        np.fromiter((s.t_s for s in sets), float, len(sets)),
        counts,
        np.repeat(np.arange(len(sets)), counts),
        np.fromiter(map(_ID, tracks), np.int64, len(tracks)),
        values.reshape(-1, 20),
    )


@dataclass
class LogContext:
    """One mission being logged: the stream, the mission's data, its entity paths and the area
    shown. Layers log through :meth:`static` and :meth:`columns`; shared columns are cached."""

    rec: rr.RecordingStream
    data: MissionData
    paths: MissionPaths
    area: Area
    fov_radius_m: float | None = field(init=False)

    def __post_init__(self) -> None:
        self.fov_radius_m = fov_radius_m(self.data)

    @property
    def max_jump_m(self) -> tuple[float, float] | None:
        """Steps longer than half the area in x or y are wraps over a periodic edge."""
        a = self.area
        return (a.width_m / 2, a.height_m / 2) if a.wrap else None

    # --- logging ------------------------------------------------------------------------------

    def static(self, path: str, *archetypes: rr.AsComponents) -> None:
        self.rec.log(path, *archetypes, static=True)

    def columns(self, path: str, t_s: np.ndarray, columns: rr.ComponentColumnList) -> None:
        """One ``send_columns`` over the timeline (nothing for no rows)."""
        if len(t_s):
            self.rec.send_columns(path, indexes=[time_column(t_s)], columns=columns)

    def at(self, t_s: float) -> None:
        self.rec.set_time(TIMELINE, duration=np.timedelta64(round(t_s * 1e9), "ns"))

    def name(self, series: str) -> str:
        """A series name, prefixed with the mission's root in a comparison."""
        root = self.paths.root.lstrip("/")
        return f"{root}: {series}" if root else series

    # --- shared columns -----------------------------------------------------------------------

    @cached_property
    def truth(self) -> FlatSets:
        """Truth positions, ``values`` (m, 4): x, y, vx, vy."""
        sets = self.data.truth
        counts = np.fromiter((len(s.targets) for s in sets), np.int64, len(sets))
        targets = [t for s in sets for t in s.targets]
        values = np.array(list(map(_TRUTH_FIELDS, targets)), dtype=float)
        return FlatSets(
            np.fromiter((s.t_s for s in sets), float, len(sets)),
            counts,
            np.repeat(np.arange(len(sets)), counts),
            np.fromiter(map(_ID, targets), np.int64, len(targets)),
            values.reshape(-1, 4),
        )

    @cached_property
    def tracks(self) -> FlatSets:
        """Confirmed track estimates, ``values`` (m, 20): the mean (4) then the covariance (16)."""
        return _flat_tracks(self.data.tracks, attrgetter("tracks"))

    @cached_property
    def tentative(self) -> FlatSets:
        """Tentative track estimates, as :attr:`tracks`."""
        return _flat_tracks(self.data.tracks, attrgetter("tentative"))

    @cached_property
    def target_ids(self) -> list[int]:
        """Every target id in truth, tracks, detections or NVP windows, sorted."""
        ids = set(np.unique(self.truth.ids).tolist()) | set(np.unique(self.tracks.ids).tolist())
        ids.update(map(_ID, chain.from_iterable(s.detections for s in self.data.detections)))
        ids.update(map(_ID, chain.from_iterable(n.windows for n in self.data.nvp)))
        return sorted(i for i in ids if i >= 0)  # NO_TARGET (-1): a detection without identity

    def truth_rows_at(self, t_s: np.ndarray) -> np.ndarray:
        """For each time, the truth row to compare with (-1: no truth within TRUTH_MATCH_S)."""
        t = np.asarray(t_s, dtype=float)
        k = last_at_or_before(self.truth.t_s, t)
        ok = k >= 0
        ok[ok] = t[ok] - self.truth.t_s[k[ok]] <= TRUTH_MATCH_S
        return np.where(ok, k, -1)

    def truth_xy_for(self, truth_rows: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """Truth position (m, 2) of target ``ids[i]`` in truth row ``truth_rows[i]``; NaN where
        the row is -1 or lacks the target."""
        flat = self.truth
        out = np.full((len(ids), 2), np.nan)
        if not len(flat.ids) or not len(ids):
            return out
        span = int(max(flat.ids.max(), ids.max())) + 1
        keys = flat.rows * span + flat.ids
        order = np.argsort(keys, kind="stable")
        wanted = truth_rows * span + ids
        pos = np.clip(np.searchsorted(keys[order], wanted), 0, len(keys) - 1)
        hit = (truth_rows >= 0) & (ids >= 0) & (keys[order][pos] == wanted)
        out[hit] = flat.values[order[pos[hit]], :2]
        return out

    @cached_property
    def plan_visits(self) -> list[dict[int, float]]:
        """For each plan, the mission time (s) it visits each target it names
        (:func:`visits.planned_visits`, from the UAVs' states and the tracks at the plan time)."""
        d = self.data
        track_rows = last_at_or_before(self.tracks.t_s, [plan.t_s for plan in d.plans])
        out = []
        for plan, j in zip(d.plans, track_rows, strict=True):
            xy, speed = {}, {}
            for uav_id, series in d.uavs.items():
                k = series.at(plan.t_s)
                v = uav_speed_mps(d, uav_id, plan.t_s)
                if k is not None and v is not None:
                    xy[uav_id] = (float(series.x_m[k]), float(series.y_m[k]))
                    speed[uav_id] = v
            tracks: dict[int, TrackEstimate] = (
                {t.target_id: t for t in d.tracks[j].tracks} if j >= 0 else {}
            )
            out.append(planned_visits(plan, xy, speed, tracks))
        return out
