"""The default layout of a mission recording, built in one place.

One mission: the area view (2D, north up) large on the left, with the map (GPS fix) and a
short description in tabs behind it; on the right the time series (NVP deadlines against
planned visits, score H, uncertainty, planner wall time) in tabs above the text log.

Several missions: their area views side by side on top (each with its own map tab), and below
them the time series with every mission's series in the same plot (so the curves compare
directly), each mission's NVP plot in its own tab, and one text log for all.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import rerun as rr
import rerun.blueprint as rrb

from sat_replay.types import Area
from sat_replay.views import entities as ent
from sat_replay.views import style
from sat_replay.views.entities import TIMELINE, MissionPaths

AREA_MARGIN = 0.05
"""Margin around the area in the 2D view, as a fraction of its larger side."""
MAP_ZOOM = 13.0


@dataclass(frozen=True)
class MissionLayout:
    """What the layout needs to know about one mission of the recording."""

    paths: MissionPaths
    area: Area
    uav_ids: tuple[int, ...]
    has_geo: bool
    label: str


def _window(seconds: float) -> rrb.VisibleTimeRanges:
    """Show the last ``seconds`` of an entity's data instead of only its latest value."""
    return rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rr.TimeRangeBoundary.cursor_relative(seconds=-seconds),
        end=rr.TimeRangeBoundary.cursor_relative(),
    )


def _bounds(area: Area) -> rrb.VisualBounds2D:
    """The area plus a margin, in the view's frame (y flipped by ``world``'s transform)."""
    m = AREA_MARGIN * max(area.width_m, area.height_m)
    return rrb.VisualBounds2D(
        x_range=[area.x_min_m - m, area.x_max_m + m],
        y_range=[-(area.y_max_m + m), -(area.y_min_m - m)],
    )


def area_view(m: MissionLayout, name: str | None = None) -> rrb.Spatial2DView:
    p = m.paths
    # keyed by entity path (Any: the SDK's Mapping is invariant in its key type)
    overrides: dict[Any, rrb.VisibleTimeRanges] = {p.truth_trails: _window(style.TRAIL_WINDOW_S)}
    for uav_id in m.uav_ids:
        overrides[p.uav(uav_id, "trail")] = _window(style.TRAIL_WINDOW_S)
        overrides[p.uav(uav_id, "detections")] = _window(style.DETECTION_WINDOW_S)
    return rrb.Spatial2DView(
        name=name or f"{m.label} area",
        origin=p.view_origin,
        contents=[f"{p.world}/**"],
        visual_bounds=_bounds(m.area),
        overrides=overrides,
    )


def map_view(m: MissionLayout) -> rrb.MapView:
    p = m.paths
    return rrb.MapView(
        name=f"{m.label} map",
        origin=p.geo,
        zoom=MAP_ZOOM,
        overrides={p.geo_uav(u): _window(style.TRAIL_WINDOW_S) for u in m.uav_ids},
    )


def _space_tabs(m: MissionLayout) -> rrb.Tabs:
    views: list[rrb.View] = [area_view(m)]
    if m.has_geo:
        views.append(map_view(m))
    views.append(rrb.TextDocumentView(name=f"{m.label} about", origin=m.paths.about))
    return rrb.Tabs(*views, active_tab=0)


WHOLE_MISSION = rrb.TimeAxis(
    view_range=rr.TimeRange(
        start=rr.TimeRangeBoundary.infinite(), end=rr.TimeRangeBoundary.infinite()
    )
)


def _series(name: str, paths: Sequence[str]) -> rrb.TimeSeriesView:
    """A time series over the whole mission (the cursor marks now)."""
    return rrb.TimeSeriesView(name=name, origin="/", contents=list(paths), axis_x=WHOLE_MISSION)


def _time_series_tabs(missions: Sequence[MissionLayout]) -> rrb.Tabs:
    ps = [m.paths for m in missions]
    views: list[rrb.View] = []
    for m in missions:
        title = "NVP: deadline vs planned visit, s" + (f" ({m.label})" if len(ps) > 1 else "")
        views.append(_series(title, [f"{m.paths.nvp}/**"]))
    views += [
        _series("score H so far", [p.metric(ent.H_SO_FAR) for p in ps]),
        _series("targets observed", [p.metric(ent.OBSERVED) for p in ps]),
        _series("mean uncertainty, m2", [p.metric(ent.MEAN_UNCERTAINTY) for p in ps]),
        _series("probability map level", [f"{p.metrics}/grid/**" for p in ps]),
        _series("planner wall time, s", [f"{p.metrics}/planner/**" for p in ps]),
        _series("plan objective terms", [f"{p.metrics}/plan/**" for p in ps]),
    ]
    return rrb.Tabs(*views, active_tab=0)


def build_blueprint(missions: Sequence[MissionLayout]) -> rrb.Blueprint:
    """The default blueprint for one mission, or several side by side."""
    if not missions:
        raise ValueError("a blueprint needs at least one mission")
    log = rrb.TextLogView(
        name="events and plans", origin="/", contents=[f"{m.paths.log}/**" for m in missions]
    )
    series = _time_series_tabs(missions)
    if len(missions) == 1:
        layout: rrb.Container = rrb.Horizontal(
            _space_tabs(missions[0]),
            rrb.Vertical(series, log, row_shares=[3, 2]),
            column_shares=[3, 2],
        )
    else:
        layout = rrb.Vertical(
            rrb.Horizontal(*[_space_tabs(m) for m in missions]),
            rrb.Horizontal(series, log, column_shares=[3, 2]),
            row_shares=[3, 2],
        )
    return rrb.Blueprint(
        layout,
        rrb.TimePanel(timeline=TIMELINE, state="expanded"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_layout=False,
        auto_views=False,
    )
