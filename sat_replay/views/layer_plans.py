"""The plans: each UAV's planned path and waypoints, every stage's path (the mPCTSP cycle, the
chosen traversal, the trail, the OCP path, ...), replaced at each replan; one text line per plan
(status, stage timings, visiting order, visits planned after a deadline); the planner's wall
time and objective terms as scalars.

Each entity gets one row per plan (empty where that plan has no such UAV or stage, which clears
the previous plan's), sent as columns.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.types import Plan
from sat_replay.views import entities as ent
from sat_replay.views import style
from sat_replay.views.context import LogContext, last_at_or_before

Points = list[tuple[float, float]]


def log_plans(ctx: LogContext) -> None:
    plans = ctx.data.plans
    if not plans:
        return
    t_s = np.fromiter((plan.t_s for plan in plans), float, len(plans))
    for uav_id in sorted({u.uav_id for plan in plans for u in plan.uavs}):
        _log_uav_paths(ctx, t_s, uav_id)
        _log_waypoints(ctx, t_s, uav_id)
    stage_names = list(dict.fromkeys(s.name for plan in plans for s in plan.stages))
    for name in stage_names:
        _log_stage(ctx, t_s, name)
    _log_plan_texts(ctx, t_s)
    _log_planner_scalars(ctx, t_s, stage_names)


def _strip_column(strips: list[np.ndarray | None]) -> tuple[list[np.ndarray], np.ndarray]:
    """One optional strip per row -> (the strips, counts 0/1 per row)."""
    present = [s for s in strips if s is not None]
    return present, np.array([0 if s is None else 1 for s in strips], dtype=np.int64)


def _planned_strip(ctx: LogContext, plan: Plan, uav_id: int) -> np.ndarray | None:
    """The UAV's planned path, else its waypoints from where it was at the plan time."""
    up = plan.for_uav(uav_id)
    points: Points = []
    if up is not None and up.path:
        points = list(up.path)
    elif up is not None and up.waypoints:
        series = ctx.data.uavs.get(uav_id)
        k = series.at(plan.t_s) if series is not None else None
        if series is not None and k is not None:
            points.append((float(series.x_m[k]), float(series.y_m[k])))
        points += [(w.x_m, w.y_m) for w in up.waypoints]
    return np.asarray(points, dtype=float) if len(points) >= 2 else None


def _log_uav_paths(ctx: LogContext, t_s: np.ndarray, uav_id: int) -> None:
    path = ctx.paths.plan_path(uav_id)
    strips, counts = _strip_column([_planned_strip(ctx, p, uav_id) for p in ctx.data.plans])
    ctx.static(
        path,
        rr.LineStrips2D.from_fields(
            colors=[(*style.uav_colour(uav_id), style.PLAN_ALPHA)],
            radii=style.LINE_M,
            draw_order=style.DRAW_PLAN,
        ),
    )
    ctx.columns(path, t_s, rr.LineStrips2D.columns(strips=strips).partition(counts))


def _log_waypoints(ctx: LogContext, t_s: np.ndarray, uav_id: int) -> None:
    """Numbered in flying order; a waypoint that visits a target has its colour and name."""
    xy, colours, labels, counts = [], [], [], []
    for plan in ctx.data.plans:
        up = plan.for_uav(uav_id)
        waypoints = up.waypoints if up is not None else ()
        counts.append(len(waypoints))
        for i, w in enumerate(waypoints):
            xy.append((w.x_m, w.y_m))
            visits = w.target_id >= 0
            colours.append(style.target_colour(w.target_id) if visits else style.WAYPOINT_COLOUR)
            labels.append(f"{i + 1}: T{w.target_id}" if visits else f"{i + 1}")
    path = ctx.paths.plan_waypoints(uav_id)
    ctx.static(
        path,
        rr.Points2D.from_fields(radii=style.WAYPOINT_RADIUS_M, draw_order=style.DRAW_PLAN),
    )
    ctx.columns(
        path,
        t_s,
        rr.Points2D.columns(
            positions=np.asarray(xy, dtype=float).reshape(-1, 2), colors=colours, labels=labels
        ).partition(np.asarray(counts, dtype=np.int64)),
    )


def _log_stage(ctx: LogContext, t_s: np.ndarray, name: str) -> None:
    rows: list[np.ndarray | None] = []
    for plan in ctx.data.plans:
        stage = next((s for s in plan.stages if s.name == name), None)
        path_ok = stage is not None and len(stage.path) >= 2
        rows.append(np.asarray(stage.path, dtype=float) if path_ok and stage else None)
    strips, counts = _strip_column(rows)
    path = ctx.paths.plan_stage(name)
    ctx.static(
        path,
        rr.LineStrips2D.from_fields(
            colors=[style.stage_colour(name)],
            labels=[name],
            radii=style.LINE_M if name == "ocp" else style.THIN_LINE_M,
            draw_order=style.DRAW_STAGES,
        ),
    )
    ctx.columns(path, t_s, rr.LineStrips2D.columns(strips=strips).partition(counts))


def late_visits(ctx: LogContext) -> list[list[str]]:
    """For each plan, its visits planned after the target's deadline (from the last NVP set
    at or before the plan), as text."""
    nvp = ctx.data.nvp
    nvp_rows = last_at_or_before(
        np.fromiter((n.t_s for n in nvp), float, len(nvp)), [p.t_s for p in ctx.data.plans]
    )
    out = []
    for planned, k in zip(ctx.plan_visits, nvp_rows, strict=True):
        late = []
        for w in nvp[k].windows if k >= 0 else ():
            t_visit = planned.get(w.target_id)
            if t_visit is not None and t_visit > w.deadline_s:
                late.append(
                    f"T{w.target_id} visit at {t_visit:.0f} s is after its deadline "
                    f"{w.deadline_s:.0f} s"
                )
        out.append(late)
    return out


def plan_text(plan: Plan, late: list[str]) -> str:
    parts = [f"{plan.planner} {plan.version}: {plan.stats.status} {plan.stats.wall_s * 1e3:.0f} ms"]
    for s in plan.stages:
        nodes = f" nodes {list(s.nodes)}" if s.nodes else ""
        parts.append(f"{s.name} {s.stats.status} {s.stats.wall_s * 1e3:.0f} ms{nodes}")
    parts += [f"UAV {u.uav_id} order {list(u.order)}" for u in plan.uavs if u.order]
    return "; ".join(parts + late)


def _log_plan_texts(ctx: LogContext, t_s: np.ndarray) -> None:
    texts, levels = [], []
    for plan, late in zip(ctx.data.plans, late_visits(ctx), strict=True):
        texts.append(plan_text(plan, late))
        bad = plan.stats.status in ("failed", "infeasible", "fallback")
        levels.append("WARN" if bad or late else "INFO")
    ctx.columns(ctx.paths.plan_log, t_s, rr.TextLog.columns(text=texts, level=levels))


def _log_planner_scalars(ctx: LogContext, t_s: np.ndarray, stage_names: list[str]) -> None:
    p, plans = ctx.paths, ctx.data.plans
    walls = np.fromiter((plan.stats.wall_s for plan in plans), float, len(plans))
    ctx.static(p.metric(ent.PLANNER_WALL), rr.SeriesPoints(names=[ctx.name("planner wall s")]))
    ctx.columns(p.metric(ent.PLANNER_WALL), t_s, rr.Scalars.columns(scalars=walls))
    for name in stage_names:
        rows = [(plan.t_s, s.stats.wall_s) for plan in plans for s in plan.stages if s.name == name]
        path = p.metric(ent.stage_wall_metric(name))
        ctx.static(
            path,
            rr.SeriesPoints(names=[ctx.name(f"{name} wall s")], colors=[style.stage_colour(name)]),
        )
        a = np.asarray(rows, dtype=float)
        ctx.columns(path, a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
    for term in dict.fromkeys(k for plan in plans for k, _ in plan.terms):
        rows = [(plan.t_s, v) for plan in plans for k, v in plan.terms if k == term]
        path = p.metric(ent.plan_term_metric(term))
        ctx.static(path, rr.SeriesPoints(names=[ctx.name(term)]))
        a = np.asarray(rows, dtype=float)
        ctx.columns(path, a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
