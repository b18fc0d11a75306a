"""The UAVs: position, heading arrow, FOV circle, recent path, detections, false alarms (from the
truth side of a simulation), and the geodetic fix on the map. One ``send_columns`` per entity
over all of a UAV's states."""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.types import NO_TARGET, DetectionSet
from sat_replay.views import geometry as geo
from sat_replay.views import style
from sat_replay.views.context import LogContext, strips_array
from sat_replay.views.mission_data import UavSeries, geodetic_projection

UNLABELLED_CLASS = 65535
"""The class id of a detection without identity: none of the targets' annotation classes."""


def log_uavs(ctx: LogContext) -> None:
    projection = geodetic_projection(ctx.data)
    for series in ctx.data.uavs.values():
        _log_pose(ctx, series)
        _log_fov(ctx, series)
        _log_trail(ctx, series)
        if projection is not None:
            path = ctx.paths.geo_uav(series.uav_id)
            ctx.static(
                path,
                rr.GeoPoints.from_fields(colors=[style.uav_colour(series.uav_id)], radii=-4.0),
            )
            lat, lon = projection.to_geodetic(series.xy_m[:, 0], series.xy_m[:, 1])
            positions = np.column_stack([lat, lon])
            ctx.columns(path, series.t_s, rr.GeoPoints.columns(positions=positions))
    _log_detections(ctx)
    _log_false_alarms(ctx)


def _log_pose(ctx: LogContext, s: UavSeries) -> None:
    colour = [style.uav_colour(s.uav_id)]
    position = ctx.paths.uav(s.uav_id, "position")
    ctx.static(
        position,
        rr.Points2D.from_fields(
            radii=style.UAV_RADIUS_M,
            colors=colour,
            labels=[f"UAV {s.uav_id}"],
            draw_order=style.DRAW_UAV,
        ),
    )
    ctx.columns(position, s.t_s, rr.Points2D.columns(positions=s.xy_m))
    heading = ctx.paths.uav(s.uav_id, "heading")
    ctx.static(
        heading,
        rr.Arrows2D.from_fields(colors=colour, radii=style.LINE_M, draw_order=style.DRAW_UAV),
    )
    arrow = style.ARROW_LENGTH_M * np.column_stack([np.cos(s.heading_rad), np.sin(s.heading_rad)])
    ctx.columns(heading, s.t_s, rr.Arrows2D.columns(origins=s.xy_m, vectors=arrow))


def _log_fov(ctx: LogContext, s: UavSeries) -> None:
    """The FOV circle, repeated across the edges of a periodic area (geometry.fov_centres)."""
    radius = ctx.fov_radius_m
    if radius is None:
        return
    path = ctx.paths.uav(s.uav_id, "fov")
    centres, counts = geo.fov_centres(s.xy_m, radius, ctx.area)
    ctx.static(
        path,
        rr.Ellipses2D.from_fields(
            half_sizes=[[radius, radius]],
            colors=[style.FOV_COLOUR],
            line_radii=style.THIN_LINE_M,
            draw_order=style.DRAW_UAV - 1,
        ),
    )
    ctx.columns(path, s.t_s, rr.Ellipses2D.columns(centers=centres).partition(counts))


def _log_trail(ctx: LogContext, s: UavSeries) -> None:
    """One segment per step; the blueprint shows the recent ones as the path flown."""
    n = len(s.t_s)
    segments, _, counts = geo.trail_segments(
        np.arange(n), np.zeros(n, dtype=np.int64), s.xy_m, n, ctx.max_jump_m
    )
    path = ctx.paths.uav(s.uav_id, "trail")
    ctx.static(
        path,
        rr.LineStrips2D.from_fields(
            colors=[style.uav_colour(s.uav_id)],
            radii=style.THIN_LINE_M,
            draw_order=style.DRAW_TRAILS,
        ),
    )
    ctx.columns(
        path, s.t_s, rr.LineStrips2D.columns(strips=strips_array(segments)).partition(counts)
    )


def _log_detections(ctx: LogContext) -> None:
    """Each scan's detections (possibly none), coloured by target id, per UAV."""
    by_uav: dict[int, list[DetectionSet]] = {}
    for scan in ctx.data.detections:
        by_uav.setdefault(scan.uav_id, []).append(scan)
    for uav_id, scans in by_uav.items():
        path = ctx.paths.uav(uav_id, "detections")
        found = [d for s in scans for d in s.detections]
        counts = np.fromiter((len(s.detections) for s in scans), np.int64, len(scans))
        ids = np.fromiter((d.target_id for d in found), np.int64, len(found))
        ids[ids < 0] = UNLABELLED_CLASS  # no identity: no annotation class, the default colour
        xy = np.array([(d.x_m, d.y_m) for d in found], dtype=float).reshape(-1, 2)
        ctx.static(
            path,
            rr.Points2D.from_fields(
                radii=style.DETECTION_RADIUS_M,
                show_labels=False,
                draw_order=style.DRAW_DETECTIONS,
            ),
        )
        t_s = np.fromiter((s.t_s for s in scans), float, len(scans))
        ctx.columns(path, t_s, rr.Points2D.columns(positions=xy, class_ids=ids).partition(counts))


def _log_false_alarms(ctx: LogContext) -> None:
    """The scans' false alarms (origin NO_TARGET on /truth/detections, a simulated sensor
    with clutter), red points per UAV; the observers never see this topic."""
    by_uav: dict[int, list[DetectionSet]] = {}
    for scan in ctx.data.truth_detections:
        by_uav.setdefault(scan.uav_id, []).append(scan)
    for uav_id, scans in by_uav.items():
        false = [[d for d in s.detections if d.target_id == NO_TARGET] for s in scans]
        if not any(false):
            continue
        path = ctx.paths.uav(uav_id, "false_alarms")
        counts = np.fromiter(map(len, false), np.int64, len(false))
        xy = np.array([(d.x_m, d.y_m) for f in false for d in f], dtype=float).reshape(-1, 2)
        ctx.static(
            path,
            rr.Points2D.from_fields(
                radii=style.FALSE_ALARM_RADIUS_M,
                colors=style.FALSE_ALARM_COLOUR,
                show_labels=False,
                draw_order=style.DRAW_DETECTIONS,
            ),
        )
        t_s = np.fromiter((s.t_s for s in scans), float, len(scans))
        ctx.columns(path, t_s, rr.Points2D.columns(positions=xy).partition(counts))
