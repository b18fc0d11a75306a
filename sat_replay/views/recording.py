"""Mission logs -> one Rerun recording (.rrd), on the ``mission_time`` duration timeline.

:func:`write_recording` is the entry point (``sat-replay view``, and ``--rrd`` of simulate and
replay). Bulk data (UAV states, truth, detections, tracks, the grid, scalars, NVP series) is
sent with ``send_columns``: one call per entity over the whole timeline; the sparse plans are
logged one by one. Entity paths are in :mod:`sat_replay.views.entities`, the layout in
:mod:`sat_replay.views.blueprint`.

Choices:

* North up: a 2D view draws y down (image convention, not configurable in Rerun 0.41), so
  ``world`` carries a static Transform3D with scale (1, -1, 1). Values stay in the project's
  frame (x east, y north); only the display is flipped.
* The probability map is an RGB image (viridis, scale 0 to the largest p of the mission, so
  colours compare over time) placed over the area by a Transform3D (translation = grid origin,
  scale = cell size), drawn below everything else with nearest-neighbour filtering. One small
  texture per second renders crisply and costs 3 bytes a cell; Boxes2D are outlines only in
  a 2D view (no fill) and would cost a box per cell.
* Recent paths are one segment per step (UAV, targets) shown over the last
  ``style.TRAIL_WINDOW_S`` by the blueprint's visible time range; a segment across a periodic
  edge is left out.
* The line from a track to its truth goes to the truth's nearest periodic copy (5.7.1), the
  distance the score H measures.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr

from sat_replay.errors import SatReplayError
from sat_replay.log.geodesy import LocalTangentPlane
from sat_replay.metrics import mean_position_uncertainty_m2, observed_flags
from sat_replay.types import Area, Event, Plan, TrackEstimate, TruthSet
from sat_replay.views import entities as ent
from sat_replay.views import geometry as geo
from sat_replay.views import style
from sat_replay.views.blueprint import MissionLayout, build_blueprint
from sat_replay.views.compare import mission_roots
from sat_replay.views.entities import TIMELINE, MissionPaths
from sat_replay.views.mission_data import (
    MissionData,
    fov_radius_m,
    load_mission,
    mission_area,
    uav_speed_mps,
)
from sat_replay.views.visits import planned_visits

APPLICATION_ID = "sat_replay"
VIEWER_ENV = {"RERUN_ANALYTICS": "0", "CI": "1"}
"""Environment for a spawned viewer. Rerun 0.41's viewer reads no RERUN_ANALYTICS variable: its
analytics pipeline is off when its config says so (``rerun analytics disable``) or when ``CI``
is set, so the viewer is started with ``CI=1``. Writing an .rrd sends nothing."""

TRUTH_MATCH_S = 0.5
"""A track set is compared with the last truth at most this long before it."""


class RecordingError(SatReplayError):
    """The recording cannot be written (bad arguments, unwritable output)."""


@dataclass(frozen=True)
class MissionCounts:
    """How many time points each layer of one mission got (for reports and tests)."""

    root: str
    log: str
    uav_states: dict[int, int]
    truth: int
    detections: int
    tracks: int
    grids: int
    nvp: int
    plans: int
    events: int


@dataclass(frozen=True)
class RecordingResult:
    rrd_path: Path
    missions: tuple[MissionCounts, ...]
    seconds: float


def time_column(t_s: np.ndarray | Sequence[float]) -> rr.TimeColumn:
    """The ``mission_time`` column of times ``t_s`` (s), exact to the nanosecond (the log's own
    resolution; rounding instead of Rerun's truncation of t * 1e9)."""
    ns = np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def write_recording(
    logs: Sequence[str | Path],
    rrd_path: str | Path,
    names: Sequence[str] | None = None,
    *,
    spawn: bool = False,
) -> RecordingResult:
    """Convert mission logs into one .rrd recording with its default blueprint.

    One log: its entities sit at the root (``/world/...``) unless ``names`` gives it one. Two or
    more: each under ``/a``, ``/b``, ... or ``/<name>`` (see :func:`compare.mission_roots`), on
    the shared ``mission_time`` timeline, shown side by side. ``spawn`` opens the file in a
    Rerun viewer afterwards. Raises SatReplayError for an unreadable log or output path.
    """
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    started = time.perf_counter()
    if not logs:
        raise RecordingError("no mission log given")
    rrd = Path(rrd_path)
    if rrd.suffix != ".rrd":
        raise RecordingError(f"{rrd}: the output must be an .rrd file")
    if not rrd.parent.exists():
        raise RecordingError(f"{rrd}: directory {rrd.parent} does not exist")
    roots = mission_roots(len(logs), names)
    missions = [load_mission(path) for path in logs]
    paths = [MissionPaths(root) for root in roots]
    areas = [mission_area(m) for m in missions]
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.set_log_tick_enabled(False)
    rec.set_log_time_enabled(False)
    layouts = [
        MissionLayout(p, a, tuple(m.uavs), _has_geo(m), p.root.lstrip("/") or Path(m.path).stem)
        for m, p, a in zip(missions, paths, areas, strict=True)
    ]
    blueprint = build_blueprint(layouts)
    rec.save(rrd, default_blueprint=blueprint)
    rec.send_recording_name(" vs ".join(Path(p).stem for p in logs))
    counts = tuple(
        MissionLogger(rec, m, p, a).log_all()
        for m, p, a in zip(missions, paths, areas, strict=True)
    )
    rec.flush()
    rec.disconnect()
    if spawn:
        spawn_viewer(rrd)
    return RecordingResult(rrd, counts, time.perf_counter() - started)


def spawn_viewer(rrd_path: Path) -> subprocess.Popen[bytes]:
    """Open ``rrd_path`` in a Rerun viewer (a detached process; analytics off)."""
    env = {**os.environ, **VIEWER_ENV}
    return subprocess.Popen(
        [sys.executable, "-m", "rerun", str(rrd_path)], env=env, start_new_session=True
    )


def _has_geo(data: MissionData) -> bool:
    try:
        LocalTangentPlane(data.config.origin)
    except ValueError:
        return False
    return bool(data.uavs)


class MissionLogger:
    """Logs one mission's layers under its :class:`MissionPaths`."""

    def __init__(self, rec: rr.RecordingStream, data: MissionData, paths: MissionPaths, area: Area):
        self.rec = rec
        self.data = data
        self.paths = paths
        self.area = area
        self.fov_radius_m = fov_radius_m(data)
        self.truth_t_s = np.array([s.t_s for s in data.truth], dtype=float)
        half = (area.width_m / 2, area.height_m / 2) if area.wrap else None
        self.max_jump_m = half

    def log_all(self) -> MissionCounts:
        self.log_static()
        self.log_uavs()
        self.log_truth()
        self.log_detections()
        self.log_tracks()
        self.log_grid()
        self.log_nvp()
        self.log_plans()
        self.log_metrics()
        self.log_events()
        d = self.data
        return MissionCounts(
            root=self.paths.root,
            log=str(d.path),
            uav_states={i: len(s.t_s) for i, s in d.uavs.items()},
            truth=len(d.truth),
            detections=len(d.detections),
            tracks=len(d.tracks),
            grids=len(d.grids),
            nvp=len(d.nvp),
            plans=len(d.plans),
            events=len(d.events),
        )

    # --- helpers ----------------------------------------------------------------------------

    def _static(self, path: str, *archetypes: rr.AsComponents) -> None:
        self.rec.log(path, *archetypes, static=True)

    def _columns(self, path: str, t_s: np.ndarray, columns: rr.ComponentColumnList) -> None:
        if len(t_s):
            self.rec.send_columns(path, indexes=[time_column(t_s)], columns=columns)

    def _name(self, series: str) -> str:
        """A series name, prefixed with the mission's root in a comparison."""
        return f"{self.paths.root.lstrip('/')}: {series}" if self.paths.root else series

    def _at(self, t_s: float) -> None:
        self.rec.set_time(TIMELINE, duration=np.timedelta64(round(t_s * 1e9), "ns"))

    # --- static layers ----------------------------------------------------------------------

    def log_static(self) -> None:
        p, d = self.paths, self.data
        ids = d.target_ids()
        self._static(
            p.world,
            rr.Transform3D(scale=[1.0, -1.0, 1.0]),  # north up in the y-down 2D view
            rr.AnnotationContext([(i, f"T{i}", style.target_colour(i)) for i in ids]),
        )
        self._static(
            p.area,
            rr.LineStrips2D(
                [geo.rectangle_strip(self.area)],
                colors=[style.AREA_COLOUR],
                radii=style.LINE_M,
                draw_order=style.DRAW_AREA,
            ),
        )
        if d.grids:
            g = d.grids[0]
            lines = geo.cell_lines(g.origin_x_m, g.origin_y_m, g.cell_size_m, g.nx, g.ny)
            self._static(
                p.cells,
                rr.LineStrips2D(
                    lines,
                    colors=[style.CELL_COLOUR],
                    radii=style.THIN_LINE_M / 2,
                    draw_order=style.DRAW_CELLS,
                ),
            )
        self._static(p.about, rr.TextDocument(self._about(), media_type="text/markdown"))
        if _has_geo(d):
            plane = LocalTangentPlane(d.config.origin)
            corners = [plane.to_geodetic(x, y)[:2] for x, y in geo.rectangle_strip(self.area)]
            self._static(
                p.geo_area, rr.GeoLineStrings(lat_lon=[corners], colors=[style.AREA_COLOUR])
            )

    def _about(self) -> str:
        d, a = self.data, self.area
        c = d.config
        vmax = self._grid_vmax()
        lines = [
            f"# {d.path.name}",
            f"- scenario **{c.scenario}**, planner **{c.planner}** {c.planner_version}, "
            f"seed {c.seed}, source {c.source}",
            f"- area x {a.x_min_m:g}..{a.x_max_m:g} m, y {a.y_min_m:g}..{a.y_max_m:g} m"
            + (" (periodic)" if a.wrap else ""),
            f"- FOV radius {self.fov_radius_m:g} m" if self.fov_radius_m else "- FOV unknown",
            f"- probability map: viridis from 0 (dark) to {vmax:.3g} (yellow), the largest "
            "p of the mission",
            "- track ellipses: 95 % (chi2_2 = 5.991) of the position covariance",
            f"- recent paths: last {style.TRAIL_WINDOW_S:g} s",
        ]
        return "\n".join(lines)

    # --- UAVs -------------------------------------------------------------------------------

    def log_uavs(self) -> None:
        p = self.paths
        plane = LocalTangentPlane(self.data.config.origin) if _has_geo(self.data) else None
        for uav_id, s in self.data.uavs.items():
            colour = [style.uav_colour(uav_id)]
            xy = s.xy_m
            n = len(xy)
            self._static(
                p.uav(uav_id, "position"),
                rr.Points2D.from_fields(
                    radii=style.UAV_RADIUS_M,
                    colors=colour,
                    labels=[f"UAV {uav_id}"],
                    draw_order=style.DRAW_UAV,
                ),
            )
            self._columns(p.uav(uav_id, "position"), s.t_s, rr.Points2D.columns(positions=xy))
            heading = style.ARROW_LENGTH_M * np.column_stack(
                [np.cos(s.heading_rad), np.sin(s.heading_rad)]
            )
            self._static(
                p.uav(uav_id, "heading"),
                rr.Arrows2D.from_fields(
                    colors=colour, radii=style.LINE_M, draw_order=style.DRAW_UAV
                ),
            )
            self._columns(
                p.uav(uav_id, "heading"), s.t_s, rr.Arrows2D.columns(origins=xy, vectors=heading)
            )
            if self.fov_radius_m:
                r = self.fov_radius_m
                centres, counts = geo.fov_centres(xy, r, self.area)
                self._static(
                    p.uav(uav_id, "fov"),
                    rr.Ellipses2D.from_fields(
                        half_sizes=[[r, r]],
                        colors=[style.FOV_COLOUR],
                        line_radii=style.THIN_LINE_M,
                        draw_order=style.DRAW_UAV - 1,
                    ),
                )
                self._columns(
                    p.uav(uav_id, "fov"),
                    s.t_s,
                    rr.Ellipses2D.columns(centers=centres).partition(counts),
                )
            segments, _, counts = geo.trail_segments(
                np.arange(n), np.zeros(n, dtype=np.int64), xy, n, self.max_jump_m
            )
            self._static(
                p.uav(uav_id, "trail"),
                rr.LineStrips2D.from_fields(
                    colors=colour, radii=style.THIN_LINE_M, draw_order=style.DRAW_TRAILS
                ),
            )
            self._columns(
                p.uav(uav_id, "trail"),
                s.t_s,
                rr.LineStrips2D.columns(strips=segments).partition(counts),
            )
            if plane is not None:
                lat_lon = np.array([plane.to_geodetic(x, y)[:2] for x, y in xy])
                self._static(p.geo_uav(uav_id), rr.GeoPoints.from_fields(colors=colour, radii=-4.0))
                self._columns(p.geo_uav(uav_id), s.t_s, rr.GeoPoints.columns(positions=lat_lon))

    # --- truth and detections ---------------------------------------------------------------

    def log_truth(self) -> None:
        sets = self.data.truth
        if not sets:
            return
        p = self.paths
        t_s = np.array([s.t_s for s in sets])
        counts = np.array([len(s.targets) for s in sets], dtype=np.int64)
        ids = np.array([t.target_id for s in sets for t in s.targets], dtype=np.int64)
        xy = np.array([(t.x_m, t.y_m) for s in sets for t in s.targets], dtype=float)
        xy = xy.reshape(-1, 2)
        self._static(
            p.truth_targets,
            rr.Points2D.from_fields(radii=style.TARGET_RADIUS_M, draw_order=style.DRAW_TRUTH),
        )
        self._columns(
            p.truth_targets,
            t_s,
            rr.Points2D.columns(positions=xy, class_ids=ids).partition(counts),
        )
        rows = np.repeat(np.arange(len(sets)), counts)
        segments, seg_ids, seg_counts = geo.trail_segments(
            rows, ids, xy, len(sets), self.max_jump_m
        )
        self._static(
            p.truth_trails,
            rr.LineStrips2D.from_fields(
                radii=style.THIN_LINE_M, show_labels=False, draw_order=style.DRAW_TRAILS
            ),
        )
        self._columns(
            p.truth_trails,
            t_s,
            rr.LineStrips2D.columns(strips=segments, class_ids=seg_ids).partition(seg_counts),
        )

    def log_detections(self) -> None:
        by_uav: dict[int, list] = {}
        for scan in self.data.detections:
            by_uav.setdefault(scan.uav_id, []).append(scan)
        for uav_id, scans in by_uav.items():
            path = self.paths.uav(uav_id, "detections")
            t_s = np.array([s.t_s for s in scans])
            counts = np.array([len(s.detections) for s in scans], dtype=np.int64)
            ids = np.array([d.target_id for s in scans for d in s.detections], dtype=np.int64)
            xy = np.array([(d.x_m, d.y_m) for s in scans for d in s.detections], dtype=float)
            self._static(
                path,
                rr.Points2D.from_fields(
                    radii=style.DETECTION_RADIUS_M,
                    show_labels=False,
                    draw_order=style.DRAW_DETECTIONS,
                ),
            )
            self._columns(
                path,
                t_s,
                rr.Points2D.columns(positions=xy.reshape(-1, 2), class_ids=ids).partition(counts),
            )

    # --- tracks -----------------------------------------------------------------------------

    def truth_at(self, t_s: float) -> TruthSet | None:
        """The last truth at or before ``t_s``, if within TRUTH_MATCH_S."""
        k = int(np.searchsorted(self.truth_t_s, t_s + 1e-9, side="right")) - 1
        if k < 0 or t_s - self.truth_t_s[k] > TRUTH_MATCH_S:
            return None
        return self.data.truth[k]

    def log_tracks(self) -> None:
        sets = self.data.tracks
        if not sets:
            return
        p = self.paths
        t_s = np.array([s.t_s for s in sets])
        counts = np.array([len(s.tracks) for s in sets], dtype=np.int64)
        tracks = [t for s in sets for t in s.tracks]
        ids = np.array([t.target_id for t in tracks], dtype=np.int64)
        mean = np.array([t.mean for t in tracks], dtype=float).reshape(-1, 4)
        cov = np.array([t.covariance for t in tracks], dtype=float).reshape(-1, 4, 4)
        ellipses = geo.covariance_ellipses(mean[:, :2], cov[:, :2, :2])
        self._static(
            p.track_estimates,
            rr.Points2D.from_fields(radii=style.TRACK_RADIUS_M, draw_order=style.DRAW_TRACKS),
        )
        self._columns(
            p.track_estimates,
            t_s,
            rr.Points2D.columns(positions=mean[:, :2], class_ids=ids).partition(counts),
        )
        self._static(
            p.track_ellipses,
            rr.LineStrips2D.from_fields(
                radii=style.THIN_LINE_M, show_labels=False, draw_order=style.DRAW_TRACKS
            ),
        )
        self._columns(
            p.track_ellipses,
            t_s,
            rr.LineStrips2D.columns(strips=ellipses, class_ids=ids).partition(counts),
        )
        self._static(
            p.track_velocity,
            rr.Arrows2D.from_fields(
                radii=style.THIN_LINE_M, show_labels=False, draw_order=style.DRAW_TRACKS
            ),
        )
        self._columns(
            p.track_velocity,
            t_s,
            rr.Arrows2D.columns(
                origins=mean[:, :2], vectors=mean[:, 2:] * 60.0, class_ids=ids
            ).partition(counts),
        )
        self._log_track_errors(t_s, counts, ids, mean)

    def _log_track_errors(
        self, t_s: np.ndarray, counts: np.ndarray, ids: np.ndarray, mean: np.ndarray
    ) -> None:
        """Line from each track's estimate to its truth where the truth is known."""
        if not self.data.truth:
            return
        rows = np.repeat(np.arange(len(t_s)), counts)
        truth_xy = np.full((len(ids), 2), np.nan)
        for k, t in enumerate(t_s):
            truth = self.truth_at(float(t))
            if truth is None:
                continue
            where = {tt.target_id: (tt.x_m, tt.y_m) for tt in truth.targets}
            for j in np.flatnonzero(rows == k):
                truth_xy[j] = where.get(int(ids[j]), (np.nan, np.nan))
        known = np.isfinite(truth_xy[:, 0])
        start = mean[known, :2]
        end = geo.nearest_image(start, truth_xy[known], self.area)
        segments = np.stack([start, end], axis=1)
        seg_counts = np.bincount(rows[known], minlength=len(t_s))
        self._static(
            self.paths.track_error,
            rr.LineStrips2D.from_fields(
                radii=style.THIN_LINE_M / 2, show_labels=False, draw_order=style.DRAW_TRACKS
            ),
        )
        self._columns(
            self.paths.track_error,
            t_s,
            rr.LineStrips2D.columns(strips=segments, class_ids=ids[known]).partition(seg_counts),
        )

    # --- probability grid -------------------------------------------------------------------

    def _grid_vmax(self) -> float:
        vmax = max((max(g.values) for g in self.data.grids), default=1.0)
        return vmax if vmax > 0 else 1.0

    def log_grid(self) -> None:
        grids = self.data.grids
        if not grids:
            return
        path = self.paths.grid_image
        vmax = self._grid_vmax()
        start = 0
        for k in range(1, len(grids) + 1):  # runs of grids with the same geometry
            g0 = grids[start]
            if k < len(grids) and _same_geometry(grids[k], g0):
                continue
            run = grids[start:k]
            self._at(g0.t_s)
            self.rec.log(
                path,
                rr.Transform3D(
                    translation=[g0.origin_x_m, g0.origin_y_m, 0.0],
                    scale=[g0.cell_size_m, g0.cell_size_m, 1.0],
                ),
                rr.Image.from_fields(
                    format=rr.components.ImageFormat(
                        width=g0.nx, height=g0.ny, color_model="RGB", channel_datatype="U8"
                    ),
                    opacity=style.HEATMAP_OPACITY,
                    draw_order=style.DRAW_GRID,
                    magnification_filter="Nearest",
                ),
            )
            # row iy of the image is cell row iy (y up from the origin): the world's y-flip
            # puts it the right way up
            values = np.array([g.values for g in run], dtype=float).reshape(-1, g0.ny, g0.nx)
            rgb = style.viridis(values, 0.0, vmax)
            self._columns(
                path,
                np.array([g.t_s for g in run]),
                rr.Image.columns(buffer=rgb.reshape(len(run), -1)),
            )
            start = k

    # --- NVP against the planned visits -----------------------------------------------------

    def plan_visits(self) -> list[dict[int, float]]:
        """For each plan, the mission time it visits each target (see :mod:`visits`)."""
        out = []
        tracks_t = np.array([s.t_s for s in self.data.tracks])
        for plan in self.data.plans:
            xy, speed = {}, {}
            for uav_id, series in self.data.uavs.items():
                k = series.at(plan.t_s)
                v = uav_speed_mps(self.data, uav_id, plan.t_s)
                if k is not None and v is not None:
                    xy[uav_id] = (float(series.x_m[k]), float(series.y_m[k]))
                    speed[uav_id] = v
            j = int(np.searchsorted(tracks_t, plan.t_s + 1e-9, side="right")) - 1
            tracks: dict[int, TrackEstimate] = (
                {t.target_id: t for t in self.data.tracks[j].tracks} if j >= 0 else {}
            )
            out.append(planned_visits(plan, xy, speed, tracks))
        return out

    def log_nvp(self) -> None:
        sets = self.data.nvp
        if not sets:
            return
        p = self.paths
        visits = self.plan_visits()
        plan_t = np.array([plan.t_s for plan in self.data.plans])
        deadline: dict[int, list[tuple[float, float]]] = {}
        visit: dict[int, list[tuple[float, float]]] = {}
        for nvp in sets:
            k = int(np.searchsorted(plan_t, nvp.t_s + 1e-9, side="right")) - 1
            planned = visits[k] if k >= 0 else {}
            for w in nvp.windows:
                deadline.setdefault(w.target_id, []).append((nvp.t_s, w.nvp_s))
                t_visit = planned.get(w.target_id)
                if t_visit is not None and t_visit >= nvp.t_s:
                    visit.setdefault(w.target_id, []).append((nvp.t_s, t_visit - nvp.t_s))
        for target_id, rows in deadline.items():
            colour = [style.target_colour(target_id)]
            a = np.asarray(rows)
            self._static(
                p.nvp_deadline(target_id),
                rr.SeriesLines(
                    colors=colour, names=[self._name(f"T{target_id} deadline in")], widths=2.0
                ),
            )
            self._columns(p.nvp_deadline(target_id), a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
        for target_id, rows in visit.items():
            a = np.asarray(rows)
            self._static(
                p.nvp_visit(target_id),
                rr.SeriesPoints(
                    colors=[style.target_colour(target_id)],
                    names=[self._name(f"T{target_id} planned visit in")],
                    markers=["cross"],
                    marker_sizes=3.0,
                ),
            )
            self._columns(p.nvp_visit(target_id), a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))

    # --- plans ------------------------------------------------------------------------------

    def log_plans(self) -> None:
        plans = self.data.plans
        if not plans:
            return
        p = self.paths
        stage_names = list(dict.fromkeys(s.name for plan in plans for s in plan.stages))
        uav_ids = sorted({u.uav_id for plan in plans for u in plan.uavs})
        for plan in plans:
            self._at(plan.t_s)
            for uav_id in uav_ids:
                self._log_uav_plan(plan, uav_id)
            present = {s.name: s for s in plan.stages}
            for name in stage_names:
                stage = present.get(name)
                strips = [np.asarray(stage.path)] if stage is not None and stage.path else []
                self.rec.log(
                    p.plan_stage(name),
                    rr.LineStrips2D(
                        strips,
                        colors=[style.stage_colour(name)],
                        labels=[name] if strips else None,
                        radii=style.LINE_M if name == "ocp" else style.THIN_LINE_M,
                        draw_order=style.DRAW_STAGES,
                    ),
                )
        self._log_plan_texts()
        self._log_plan_scalars(stage_names)

    def _uav_xy(self, uav_id: int, t_s: float) -> tuple[float, float] | None:
        series = self.data.uavs.get(uav_id)
        k = series.at(t_s) if series is not None else None
        if series is None or k is None:
            return None
        return (float(series.x_m[k]), float(series.y_m[k]))

    def _log_uav_plan(self, plan: Plan, uav_id: int) -> None:
        p = self.paths
        up = plan.for_uav(uav_id)
        colour = [style.uav_colour(uav_id)]
        strip: list[tuple[float, float]] = []
        if up is not None and up.path:
            strip = list(up.path)
        elif up is not None and up.waypoints:
            start = self._uav_xy(uav_id, plan.t_s)
            strip = ([start] if start else []) + [(w.x_m, w.y_m) for w in up.waypoints]
        self.rec.log(
            p.plan_path(uav_id),
            rr.LineStrips2D(
                [np.asarray(strip)] if len(strip) >= 2 else [],
                colors=colour,
                radii=style.THIN_LINE_M,
                draw_order=style.DRAW_PLAN,
            ),
        )
        waypoints = up.waypoints if up is not None else ()
        self.rec.log(
            p.plan_waypoints(uav_id),
            rr.Points2D(
                np.array([(w.x_m, w.y_m) for w in waypoints], dtype=float).reshape(-1, 2),
                colors=[
                    style.target_colour(w.target_id) if w.target_id >= 0 else style.WAYPOINT_COLOUR
                    for w in waypoints
                ],
                labels=[
                    f"{i + 1}: T{w.target_id}" if w.target_id >= 0 else f"{i + 1}"
                    for i, w in enumerate(waypoints)
                ],
                radii=style.WAYPOINT_RADIUS_M,
                draw_order=style.DRAW_PLAN,
            ),
        )

    def _log_plan_texts(self) -> None:
        texts, levels = [], []
        visits = self.plan_visits()
        nvp_t = np.array([s.t_s for s in self.data.nvp])
        for plan, planned in zip(self.data.plans, visits, strict=True):
            parts = [
                f"{plan.planner} {plan.version}: {plan.stats.status}, "
                f"{plan.stats.wall_s * 1e3:.0f} ms"
            ]
            parts += [
                f"{s.name} {s.stats.status} {s.stats.wall_s * 1e3:.0f} ms"
                + (f" nodes {list(s.nodes)}" if s.nodes else "")
                for s in plan.stages
            ]
            parts += [f"UAV {u.uav_id} order {list(u.order)}" for u in plan.uavs if u.order]
            late = []
            k = int(np.searchsorted(nvp_t, plan.t_s + 1e-9, side="right")) - 1
            if k >= 0:
                for w in self.data.nvp[k].windows:
                    t_visit = planned.get(w.target_id)
                    if t_visit is not None and t_visit > w.deadline_s:
                        late.append(
                            f"T{w.target_id} visit at {t_visit:.0f} s after deadline "
                            f"{w.deadline_s:.0f} s"
                        )
            texts.append("; ".join(parts + late))
            levels.append(_plan_level(plan, bool(late)))
        t_s = np.array([plan.t_s for plan in self.data.plans])
        self._columns(self.paths.plan_log, t_s, rr.TextLog.columns(text=texts, level=levels))

    def _log_plan_scalars(self, stage_names: list[str]) -> None:
        plans = self.data.plans
        p = self.paths
        t_s = np.array([plan.t_s for plan in plans])
        walls = np.array([plan.stats.wall_s for plan in plans])
        self._columns(p.metric(ent.PLANNER_WALL), t_s, rr.Scalars.columns(scalars=walls))
        self._static(
            p.metric(ent.PLANNER_WALL), rr.SeriesPoints(names=[self._name("planner wall s")])
        )
        for name in stage_names:
            rows = [
                (plan.t_s, s.stats.wall_s) for plan in plans for s in plan.stages if s.name == name
            ]
            a = np.asarray(rows)
            path = p.metric(ent.stage_wall_metric(name))
            self._static(
                path,
                rr.SeriesPoints(
                    names=[self._name(f"{name} wall s")], colors=[style.stage_colour(name)]
                ),
            )
            self._columns(path, a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
        terms = list(dict.fromkeys(k for plan in plans for k, _ in plan.terms))
        for term in terms:
            rows = [(plan.t_s, v) for plan in plans for k, v in plan.terms if k == term]
            a = np.asarray(rows)
            self._columns(
                p.metric(ent.plan_term_metric(term)), a[:, 0], rr.Scalars.columns(scalars=a[:, 1])
            )

    # --- score and uncertainty ----------------------------------------------------------------

    def log_metrics(self) -> None:
        sets = self.data.tracks
        if not sets:
            return
        p = self.paths
        t_s = np.array([s.t_s for s in sets])
        unc = np.array([mean_position_uncertainty_m2(s) for s in sets])
        ok = np.isfinite(unc)
        self._static(
            p.metric(ent.MEAN_UNCERTAINTY), rr.SeriesLines(names=[self._name("mean tr(P_pos) m2")])
        )
        self._columns(p.metric(ent.MEAN_UNCERTAINTY), t_s[ok], rr.Scalars.columns(scalars=unc[ok]))
        if self.fov_radius_m is None or not self.data.truth:
            return
        rows = []
        for s in sets:
            truth = self.truth_at(s.t_s)
            if truth is not None:
                flags = observed_flags(truth, s, self.fov_radius_m, self.area)  # (5.35b)
                rows.append((s.t_s, int(flags.sum()), len(truth.targets)))
        if not rows:
            return
        a = np.asarray(rows, dtype=float)
        objects = np.cumsum(a[:, 2])
        # (5.35a) over the samples so far: H(t) = sum_k sum_i h_i(k) / (n_object n_samples)
        h = np.divide(np.cumsum(a[:, 1]), objects, out=np.full(len(a), np.nan), where=objects > 0)
        good = np.isfinite(h)
        self._static(
            p.metric(ent.H_SO_FAR), rr.SeriesLines(names=[self._name("H so far")], widths=2.0)
        )
        self._columns(p.metric(ent.H_SO_FAR), a[good, 0], rr.Scalars.columns(scalars=h[good]))
        self._static(p.metric(ent.OBSERVED), rr.SeriesLines(names=[self._name("observed now")]))
        self._columns(p.metric(ent.OBSERVED), a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))

    # --- events -------------------------------------------------------------------------------

    def log_events(self) -> None:
        events = self.data.events
        if not events:
            return
        t_s = np.array([e.t_s for e in events])
        self._columns(
            self.paths.events,
            t_s,
            rr.TextLog.columns(
                text=[f"{e.name}: {e.message}" if e.message else e.name for e in events],
                level=[_text_level(e) for e in events],
            ),
        )


def _same_geometry(a: object, b: object) -> bool:
    keys = ("origin_x_m", "origin_y_m", "cell_size_m", "nx", "ny")
    return all(getattr(a, k) == getattr(b, k) for k in keys)


_LEVELS = {
    "trace": "TRACE",
    "debug": "DEBUG",
    "info": "INFO",
    "warn": "WARN",
    "warning": "WARN",
    "error": "ERROR",
    "fatal": "CRITICAL",
    "critical": "CRITICAL",
}


def _text_level(event: Event) -> str:
    return _LEVELS.get(event.level.lower(), event.level.upper() or "INFO")


def _plan_level(plan: Plan, late: bool) -> str:
    if plan.stats.status in ("failed", "infeasible", "fallback"):
        return "WARN"
    return "WARN" if late else "INFO"
