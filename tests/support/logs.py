"""Shared test helpers: read a log's messages, compare them with solver wall times left out."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from sat_replay.log.reader import MissionReader
from sat_replay.types import Plan

DIVERGENCE_SUFFIXES = (
    ".first_waypoint_m",
    ".order_agreement",
    ".path_distance_m",
    ".flight_deviation_m",
)


def without_wall_time(plan: Plan) -> Plan:
    """The plan as a replay should reproduce it: wall time zeroed, divergence terms dropped."""
    terms = tuple((k, v) for k, v in plan.terms if not k.endswith(DIVERGENCE_SUFFIXES))
    return replace(plan, stats=replace(plan.stats, wall_s=0.0), terms=terms)


def messages(path: Path, topics: list[str] | None = None) -> list[tuple[str, float, Any]]:
    with MissionReader(path) as reader:
        out = []
        for topic, t, obj in reader.messages(topics):
            if isinstance(obj, Plan):
                obj = without_wall_time(obj)
            out.append((topic, t, obj))
        return out
