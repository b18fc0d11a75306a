"""The worker side of a campaign: fly one run and turn it into one result row.

:func:`run_one` is what the Dask workers execute. It never raises for a run that fails: the
failure becomes a row with ``error`` set, so one bad run does not end a campaign.
"""

from __future__ import annotations

import math
import socket
import time
from pathlib import Path
from typing import Any

from sat_replay.campaign.spec import RunTask, setting_label
from sat_replay.mission.run import prepare, run_prepared

METRIC_COLUMNS = (
    "duration_s",
    "score_H",
    "mean_position_uncertainty_m2",
    "replans",
    "fallbacks",
    "planner_wall_s_median",
    "planner_wall_s_p95",
    "gospa_m",
    "gospa_localisation_m2",
    "gospa_missed",
    "gospa_false",
    "track_purity",
    "id_switches",
    "time_to_first_detection_s",
    "targets_never_detected",
)
"""The columns taken from :meth:`MissionResult.summary`."""

COMMON_PARAMS = ("area_x", "objects")
"""Scenario parameters every row carries (resolved, also when they are not a grid axis)."""

TIMING_COLUMNS = ("planner_wall_s_median", "planner_wall_s_p95", "wall_s", "worker")
"""Columns that depend on the machine, not on the seed: left out when comparing runs."""


def run_one(task: RunTask) -> dict[str, Any]:
    """Fly ``task``'s mission and return its row (see :func:`empty_row` for the columns).
    ``wall_s`` is the wall-clock time of preparing and flying the mission, in seconds."""
    row = empty_row(task)
    start = time.perf_counter()
    try:
        mission = prepare(
            task.scenario,
            task.planner,
            task.seed,
            dict(task.setting),
            dict(task.planner_params),
            task.duration_s,
        )
        params = mission.config.params
        for key in COMMON_PARAMS:
            if key in params:
                row[key] = params[key]
        row["planner_version"] = mission.config.planner_version
        log = Path(task.log_path) if task.log_path else None
        if log is not None:
            log.parent.mkdir(parents=True, exist_ok=True)
        result = run_prepared(mission, log)
        summary = result.summary()
        for key in METRIC_COLUMNS:
            row[key] = summary[key]
        row["log"] = task.log_path
    except Exception as exc:  # a failed run is a row, not a crashed campaign
        row["error"] = one_line(exc)
    row["wall_s"] = time.perf_counter() - start
    return row


def empty_row(task: RunTask) -> dict[str, Any]:
    """A row for ``task`` with its key, seed and setting filled and every result unset
    (metrics NaN or None), as a failed run leaves it."""
    row: dict[str, Any] = {
        "planner": task.planner,
        "planner_version": None,
        "setting": setting_label(task.setting),
        "run": task.run,
        "seed": task.seed,
        "area_x": None,
        "objects": None,
    }
    row.update(dict(task.setting))
    for key in METRIC_COLUMNS:
        row[key] = None if key in ("replans", "fallbacks") else math.nan
    row.update(wall_s=math.nan, worker=socket.gethostname(), log=None, error=None)
    return row


def failed_row(task: RunTask, exc: BaseException) -> dict[str, Any]:
    """The row of a run whose worker could not return one (worker lost, cancelled)."""
    row = empty_row(task)
    row["worker"] = None
    row["error"] = one_line(exc)
    return row


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
