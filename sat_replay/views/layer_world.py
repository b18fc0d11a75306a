"""The frame and the map: the y-flip and target classes on ``world``, the area, the cells, the
probability map as a heat map, the area on the geodetic map, a description of the mission.

The probability map is an RGB image, placed over the area by a Transform3D (translation = grid
origin, scale = cell size) and drawn below everything else with nearest-neighbour filtering:
one small texture per grid message (3 bytes a cell) renders crisp cells in a 2D view.
Coloured Boxes2D would cost a box per cell and are outlines only in a 2D view (no fill).

Colour scale: viridis from the smallest (dark) to the largest (yellow) p of each map. The map's
values fall by orders of magnitude over a mission (p_i shrinks wherever the sensor looked,
(5.7)), so a scale fixed over the mission would leave all but the first minutes one colour; the
per-map scale shows where the unknown objects are most likely now. The absolute level is in the
``grid/p_max`` and ``grid/p_mean`` series.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.types import ProbabilityGrid
from sat_replay.views import entities as ent
from sat_replay.views import geometry as geo
from sat_replay.views import style
from sat_replay.views.context import LogContext
from sat_replay.views.mission_data import geodetic_projection


def log_frame(ctx: LogContext) -> None:
    """Static: the y-flip (a 2D view draws y down; the project's y is north), one annotation
    class per target (colour and label ``T<id>``), the area and its cells."""
    p = ctx.paths
    ctx.static(
        p.world,
        rr.Transform3D(scale=[1.0, -1.0, 1.0]),
        rr.AnnotationContext([(i, f"T{i}", style.target_colour(i)) for i in ctx.target_ids]),
    )
    ctx.static(
        p.area,
        rr.LineStrips2D(
            [geo.rectangle_strip(ctx.area)],
            colors=[style.AREA_COLOUR],
            radii=style.LINE_M,
            draw_order=style.DRAW_AREA,
        ),
    )
    if ctx.data.grids:
        g = ctx.data.grids[0]
        ctx.static(
            p.cells,
            rr.LineStrips2D(
                geo.cell_lines(g.origin_x_m, g.origin_y_m, g.cell_size_m, g.nx, g.ny),
                colors=[style.CELL_COLOUR],
                radii=style.THIN_LINE_M / 2,
                draw_order=style.DRAW_CELLS,
            ),
        )
    projection = geodetic_projection(ctx.data)
    if projection is not None:
        strip = geo.rectangle_strip(ctx.area)
        lat, lon = projection.to_geodetic(strip[:, 0], strip[:, 1])
        corners = np.column_stack([lat, lon])
        ctx.static(p.geo_area, rr.GeoLineStrings(lat_lon=[corners], colors=[style.AREA_COLOUR]))
    ctx.static(p.about, rr.TextDocument(about_text(ctx), media_type="text/markdown"))


def about_text(ctx: LogContext) -> str:
    """A short markdown description of the mission and of how it is drawn."""
    d, a = ctx.data, ctx.area
    c = d.config
    fov = f"- FOV radius {ctx.fov_radius_m:g} m" if ctx.fov_radius_m else "- FOV radius unknown"
    lines = [
        f"# {d.path.name}",
        f"- scenario **{c.scenario}**, planner **{c.planner}** {c.planner_version}, "
        f"seed {c.seed}, source {c.source}",
        f"- area x {a.x_min_m:g}..{a.x_max_m:g} m, y {a.y_min_m:g}..{a.y_max_m:g} m"
        + (", periodic (5.7.1)" if a.wrap else ""),
        fov,
        "- probability map (5.6)-(5.7): viridis from the smallest (dark) to the largest "
        "(yellow) p of each map; absolute values in the p_max and p_mean series",
        "- track ellipses: 95 % of the position covariance (chi2_2 = 5.991); thin line to the "
        "truth's nearest periodic copy",
        f"- recent paths: the last {style.TRAIL_WINDOW_S:g} s; detections: the last "
        f"{style.DETECTION_WINDOW_S:g} s",
        "- NVP plot: time left to each track's deadline (Theorem 1, lines) and time to its "
        "planned visit (crosses); a cross above its line is a visit planned too late",
    ]
    return "\n".join(lines)


def _same_geometry(a: ProbabilityGrid, b: ProbabilityGrid) -> bool:
    return (a.origin_x_m, a.origin_y_m, a.cell_size_m, a.nx, a.ny) == (
        b.origin_x_m,
        b.origin_y_m,
        b.cell_size_m,
        b.nx,
        b.ny,
    )


def log_grid(ctx: LogContext) -> None:
    """The probability map over time; its placement is logged again if the geometry changes."""
    grids = ctx.data.grids
    if not grids:
        return
    start = 0
    for end in range(1, len(grids) + 1):
        if end < len(grids) and _same_geometry(grids[end], grids[start]):
            continue
        _log_grid_run(ctx, grids[start:end])
        start = end


def _log_grid_run(ctx: LogContext, run: list[ProbabilityGrid]) -> None:
    """Grids of one geometry: placement and format at the first, then the images and levels."""
    first, path = run[0], ctx.paths.grid_image
    ctx.at(first.t_s)
    ctx.rec.log(
        path,
        rr.Transform3D(
            translation=[first.origin_x_m, first.origin_y_m, 0.0],
            scale=[first.cell_size_m, first.cell_size_m, 1.0],
        ),
        rr.Image.from_fields(
            format=rr.components.ImageFormat(
                width=first.nx, height=first.ny, color_model="RGB", channel_datatype="U8"
            ),
            opacity=style.HEATMAP_OPACITY,
            draw_order=style.DRAW_GRID,
            magnification_filter="Nearest",
        ),
    )
    # image row iy = cell row iy (values are row-major over (ny, nx)); the y-flip of ``world``
    # puts row 0 at the bottom, where the grid origin is
    values = np.array([g.values for g in run], dtype=float).reshape(-1, first.ny, first.nx)
    t_s = np.fromiter((g.t_s for g in run), float, len(run))
    ctx.columns(path, t_s, rr.Image.columns(buffer=heat_map_rgb(values).reshape(len(run), -1)))
    for metric, label, level in (
        (ent.GRID_P_MAX, "p max", values.max(axis=(1, 2))),
        (ent.GRID_P_MEAN, "p mean", values.mean(axis=(1, 2))),
    ):
        ctx.static(ctx.paths.metric(metric), rr.SeriesLines(names=[ctx.name(label)]))
        ctx.columns(ctx.paths.metric(metric), t_s, rr.Scalars.columns(scalars=level))


def heat_map_rgb(values: np.ndarray) -> np.ndarray:
    """(n, ny, nx, 3) uint8 colours of n maps, each on its own scale from min to max p."""
    lo = np.nanmin(values, axis=(1, 2), keepdims=True)
    hi = np.nanmax(values, axis=(1, 2), keepdims=True)
    span = np.where(hi > lo, hi - lo, 1.0)
    return style.viridis((values - lo) / span, 0.0, 1.0)
