"""Each track's necessary visitation period against the plan: the time left until its
visitation deadline (Theorem 1, ``NvpWindow.nvp_s``) as a line, and the time until the latest
plan visits it (:mod:`sat_replay.views.visits`) as crosses, both in seconds from now. A cross
above its line is a visit planned after the deadline: the window will be missed.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sat_replay.views import style
from sat_replay.views.context import LogContext, last_at_or_before


def nvp_series(
    ctx: LogContext,
) -> tuple[dict[int, list[tuple[float, float]]], dict[int, list[tuple[float, float]]]]:
    """Per target id: (t, time left to the deadline) at every NVP set, and (t, time to the
    planned visit) at every NVP set where the latest plan visits it later than t."""
    deadline: dict[int, list[tuple[float, float]]] = {}
    visit: dict[int, list[tuple[float, float]]] = {}
    sets = ctx.data.nvp
    plan_t = np.fromiter((p.t_s for p in ctx.data.plans), float, len(ctx.data.plans))
    plan_rows = last_at_or_before(plan_t, [n.t_s for n in sets])
    visits = ctx.plan_visits
    for nvp, k in zip(sets, plan_rows, strict=True):
        planned = visits[k] if k >= 0 else {}
        for w in nvp.windows:
            deadline.setdefault(w.target_id, []).append((nvp.t_s, w.nvp_s))
            t_visit = planned.get(w.target_id)
            if t_visit is not None and t_visit >= nvp.t_s:
                visit.setdefault(w.target_id, []).append((nvp.t_s, t_visit - nvp.t_s))
    return deadline, visit


def log_nvp(ctx: LogContext) -> None:
    if not ctx.data.nvp:
        return
    deadline, visit = nvp_series(ctx)
    for target_id, rows in deadline.items():
        path = ctx.paths.nvp_deadline(target_id)
        ctx.static(
            path,
            rr.SeriesLines(
                colors=[style.target_colour(target_id)],
                names=[ctx.name(f"T{target_id} deadline in")],
                widths=2.0,
            ),
        )
        a = np.asarray(rows, dtype=float)
        ctx.columns(path, a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
    for target_id, rows in visit.items():
        path = ctx.paths.nvp_visit(target_id)
        ctx.static(
            path,
            rr.SeriesPoints(
                colors=[style.target_colour(target_id)],
                names=[ctx.name(f"T{target_id} planned visit in")],
                markers=["cross"],
                marker_sizes=3.0,
            ),
        )
        a = np.asarray(rows, dtype=float)
        ctx.columns(path, a[:, 0], rr.Scalars.columns(scalars=a[:, 1]))
