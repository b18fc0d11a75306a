"""Side-by-side metrics of mission logs, and the per-replan differences of logs that fly the same
mission (a replay and its original, or two replays of one log)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from sat_replay.errors import ParameterError
from sat_replay.log import topics
from sat_replay.log.errors import LogContentError
from sat_replay.log.reader import MissionReader
from sat_replay.log.recovery import inspect
from sat_replay.metrics import (
    accumulate,
    gospa_summary,
    mean_uncertainty,
    quantile,
    score_h,
)
from sat_replay.replay.contents import ContentFilter
from sat_replay.replay.divergence import first_point, order_agreement
from sat_replay.replay.flight_world import flight_params
from sat_replay.replay.world_of import is_imported, log_bounds, log_world
from sat_replay.types import MissionConfig, Plan, TrackSet, TruthSet


@dataclass(frozen=True)
class RecordedRun:
    """What ``compare`` and ``check`` read of a log: its configuration, its plans, its
    per-sample metrics (5.35), and the messages skipped as not physical."""

    config: MissionConfig
    plans: list[Plan]
    samples: pl.DataFrame
    skipped: int = 0
    tracking: dict[str, float | int] = field(default_factory=dict)
    note: str = ""
    """The one-line note on what was skipped ("" when nothing was)."""


def read_mission(path: Path) -> RecordedRun:
    """The log's configuration, its plans, and its per-sample metrics from the truth and
    tracks it holds (empty when it has no truth); a configuration out of its ranges raises
    LogContentError, a message that is not physical is skipped."""
    truth: dict[int, TruthSet] = {}
    tracks: list[TrackSet] = []
    plans: list[Plan] = []
    with MissionReader(path) as reader:
        config = reader.config
        contents = ContentFilter(log_bounds(path, config))
        for topic, t_s, obj in reader.messages([topics.TRUTH, topics.TRACKS, topics.PLAN]):
            if not contents.keep(topic, t_s, obj):
                continue
            if topic == topics.TRUTH:
                truth[round(obj.t_s * 1e6)] = obj
            elif topic == topics.TRACKS:
                tracks.append(obj)
            else:
                plans.append(obj)
    pairs = [(truth[k], t) for t in tracks if (k := round(t.t_s * 1e6)) in truth]
    fov, area = _fov_and_area(path, config)
    labelled = str(config.params.get("labelled", True)).lower() not in ("false", "0")
    acc = accumulate(pairs, fov, area, labelled)
    note = f"{path.name}: {contents.note()}" if contents.skipped else ""
    return RecordedRun(
        config, plans, acc.frame(), contents.skipped_count, tracking=acc.tracking(), note=note
    )


def _fov_and_area(path: Path, config: MissionConfig) -> tuple[float, Any]:
    if not is_imported(config):
        world = log_world(path, config)
        return world.fov_radius_m, world.area
    try:  # an imported flight: its parameters say the FOV, the area is open
        return flight_params(config)[0].fov_radius_m, None
    except ParameterError as exc:
        raise LogContentError(path, f"mission configuration: {exc}") from None


def mission_row(path: Path, notes: list[str] | None = None) -> dict[str, Any]:
    """The log's row of ``compare``; the note on skipped messages goes to ``notes``."""
    run = read_mission(path)
    config, plans, samples = run.config, run.plans, run.samples
    if run.note and notes is not None:
        notes.append(run.note)
    walls = [p.stats.wall_s for p in plans]
    deviations = [v for p in plans for k, v in p.terms if k.endswith(".path_distance_m")]
    return {
        "log": path.name,
        "source": config.source,
        "scenario": config.scenario,
        "seed": config.seed,
        "planner": f"{config.planner}@{config.planner_version}",
        "score_H": score_h(samples),
        "mean_position_uncertainty_m2": mean_uncertainty(samples),
        "replans": len(plans),
        "fallbacks": sum(1 for p in plans if p.stats.status == "fallback"),
        "planner_wall_s_median": quantile(walls, 0.5),
        "planner_wall_s_p95": quantile(walls, 0.95),
        "plan_divergence_m_mean": float(np.nanmean(deviations)) if deviations else math.nan,
        "skipped_messages": run.skipped,
        **gospa_summary(samples),
        **run.tracking,
    }


def compare_missions(paths: list[Path], notes: list[str] | None = None) -> pl.DataFrame:
    """One row per log (:func:`mission_row`); notes on skipped messages go to ``notes``."""
    return pl.DataFrame([mission_row(p, notes) for p in paths])


LENGTH_TOLERANCE_S = 1.0
"""Logs whose missions end within this of each other count as equally long."""


def length_warnings(paths: list[Path]) -> list[str]:
    """One line per log whose mission is shorter than the longest of ``paths`` (cut short, or
    planned shorter): metrics over missions of unequal length do not compare."""
    infos = [inspect(p) for p in paths]
    ends = [info.end_s or 0.0 for info in infos]
    longest = max(ends, default=0.0)
    lines = []
    for path, info, end_s in zip(paths, infos, ends, strict=True):
        if end_s >= longest - LENGTH_TOLERANCE_S:
            continue
        why = "" if info.complete else f", cut short ({info.cut_reason})"
        lines.append(
            f"{path.name} covers {end_s:g} s of mission{why}, the longest log {longest:g} s: "
            "its metrics are over a shorter mission"
        )
    return lines


def same_mission(a: MissionConfig, b: MissionConfig) -> bool:
    return (a.scenario, a.seed, dict(a.params)) == (b.scenario, b.seed, dict(b.params))


def per_replan_differences(paths: list[Path]) -> pl.DataFrame | None:
    """For logs of one mission: at every replanning time of the first log, each other log's
    plan in force then, its first-waypoint distance and order agreement to the first log's."""
    missions = [(run.config, run.plans) for run in map(read_mission, paths)]
    base_config, base_plans = missions[0]
    if len(missions) < 2 or not all(same_mission(base_config, c) for c, _ in missions[1:]):
        return None
    rows = []
    for plan in base_plans:
        for path, (_, other_plans) in zip(paths[1:], missions[1:], strict=True):
            other = _in_force(other_plans, plan.t_s)
            for uav_plan in plan.uavs:
                theirs = other.for_uav(uav_plan.uav_id) if other is not None else None
                a = first_point(uav_plan)
                b = first_point(theirs) if theirs is not None else None
                rows.append(
                    {
                        "t_s": plan.t_s,
                        "uav": uav_plan.uav_id,
                        "against": path.name,
                        "first_waypoint_m": math.dist(a, b) if a and b else math.nan,
                        "order_agreement": order_agreement(uav_plan.order, theirs.order)
                        if theirs is not None
                        else math.nan,
                    }
                )
    return pl.DataFrame(rows) if rows else None


def _in_force(plans: list[Plan], t_s: float) -> Plan | None:
    before = [p for p in plans if p.t_s <= t_s + 1e-9]
    return before[-1] if before else None
