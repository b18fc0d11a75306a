"""The targets: true positions and recent tracks (simulation), and each track's estimate with
its 95 % covariance ellipse, velocity and a line to the truth where the truth is known.

Track sets are batches (one entity, all tracks of a time), so a dropped track disappears at
the next track set; colours and labels come from the annotation class of the target id. The
tentative tracks (unlabelled detections, not yet confirmed) are drawn apart: small grey points
with their ellipses, without labels, under ``tracks/tentative``.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.views import geometry as geo
from sat_replay.views import style
from sat_replay.views.context import LogContext, strips_array

VELOCITY_ARROW_S = 60.0
"""A track's velocity arrow shows where the estimate moves in this long (s)."""


def log_truth(ctx: LogContext) -> None:
    flat = ctx.truth
    if not len(flat.t_s):
        return
    p = ctx.paths
    ctx.static(
        p.truth_targets,
        rr.Points2D.from_fields(radii=style.TARGET_RADIUS_M, draw_order=style.DRAW_TRUTH),
    )
    ctx.columns(
        p.truth_targets,
        flat.t_s,
        rr.Points2D.columns(positions=flat.values[:, :2], class_ids=flat.ids).partition(
            flat.counts
        ),
    )
    segments, seg_ids, seg_counts = geo.trail_segments(
        flat.rows, flat.ids, flat.values[:, :2], len(flat.t_s), ctx.max_jump_m
    )
    ctx.static(
        p.truth_trails,
        rr.LineStrips2D.from_fields(
            radii=style.THIN_LINE_M, show_labels=False, draw_order=style.DRAW_TRAILS
        ),
    )
    ctx.columns(
        p.truth_trails,
        flat.t_s,
        rr.LineStrips2D.columns(strips=strips_array(segments), class_ids=seg_ids).partition(
            seg_counts
        ),
    )


def log_tracks(ctx: LogContext) -> None:
    flat = ctx.tracks
    if not len(flat.t_s):
        return
    p = ctx.paths
    mean = flat.values[:, :4]
    cov = flat.values[:, 4:].reshape(-1, 4, 4)
    xy = mean[:, :2]
    ctx.static(
        p.track_estimates,
        rr.Points2D.from_fields(
            radii=style.TRACK_RADIUS_M,
            show_labels=not len(ctx.truth.t_s),  # the truth carries the labels when known
            draw_order=style.DRAW_TRACKS,
        ),
    )
    ctx.columns(
        p.track_estimates,
        flat.t_s,
        rr.Points2D.columns(positions=xy, class_ids=flat.ids).partition(flat.counts),
    )
    ellipses = geo.covariance_ellipses(xy, cov[:, :2, :2])  # 95 %, chi2_2(0.95) = 5.991
    _static_lines(ctx, p.track_ellipses, style.THIN_LINE_M)
    ctx.columns(
        p.track_ellipses,
        flat.t_s,
        rr.LineStrips2D.columns(strips=strips_array(ellipses), class_ids=flat.ids).partition(
            flat.counts
        ),
    )
    ctx.static(
        p.track_velocity,
        rr.Arrows2D.from_fields(
            radii=style.THIN_LINE_M, show_labels=False, draw_order=style.DRAW_TRACKS
        ),
    )
    ctx.columns(
        p.track_velocity,
        flat.t_s,
        rr.Arrows2D.columns(
            origins=xy, vectors=mean[:, 2:] * VELOCITY_ARROW_S, class_ids=flat.ids
        ).partition(flat.counts),
    )
    _log_errors(ctx)
    _log_tentative(ctx)


def _log_tentative(ctx: LogContext) -> None:
    flat = ctx.tentative
    if not len(flat.ids):
        return
    path = ctx.paths.track_tentative
    xy = flat.values[:, :2]
    ctx.static(
        f"{path}/points",
        rr.Points2D.from_fields(
            radii=style.TENTATIVE_RADIUS_M,
            colors=style.TENTATIVE_COLOUR,
            show_labels=False,
            draw_order=style.DRAW_TRACKS,
        ),
    )
    ctx.columns(
        f"{path}/points", flat.t_s, rr.Points2D.columns(positions=xy).partition(flat.counts)
    )
    ellipses = geo.covariance_ellipses(xy, flat.values[:, 4:].reshape(-1, 4, 4)[:, :2, :2])
    ctx.static(
        f"{path}/ellipses",
        rr.LineStrips2D.from_fields(
            radii=style.THIN_LINE_M / 2,
            colors=style.TENTATIVE_COLOUR,
            show_labels=False,
            draw_order=style.DRAW_TRACKS,
        ),
    )
    ctx.columns(
        f"{path}/ellipses",
        flat.t_s,
        rr.LineStrips2D.columns(strips=strips_array(ellipses)).partition(flat.counts),
    )


def _static_lines(ctx: LogContext, path: str, radius_m: float) -> None:
    ctx.static(
        path,
        rr.LineStrips2D.from_fields(
            radii=radius_m, show_labels=False, draw_order=style.DRAW_TRACKS
        ),
    )


def _log_errors(ctx: LogContext) -> None:
    """Estimate -> truth, to the truth's nearest periodic copy (the error H measures, 5.35)."""
    if not len(ctx.truth.t_s):
        return
    flat = ctx.tracks
    truth_rows = ctx.truth_rows_at(flat.t_s)[flat.rows]
    truth_xy = ctx.truth_xy_for(truth_rows, flat.ids)
    known = np.isfinite(truth_xy[:, 0])
    start = flat.values[known, :2]
    end = geo.nearest_image(start, truth_xy[known], ctx.area)
    counts = np.bincount(flat.rows[known], minlength=len(flat.t_s))
    _static_lines(ctx, ctx.paths.track_error, style.THIN_LINE_M / 2)
    ctx.columns(
        ctx.paths.track_error,
        flat.t_s,
        rr.LineStrips2D.columns(
            strips=strips_array(np.stack([start, end], axis=1)), class_ids=flat.ids[known]
        ).partition(counts),
    )
