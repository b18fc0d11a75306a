"""The digest of a mission log's deterministic content: what two runs of one mission (same
scenario, parameters, seed and planner) share exactly, whatever the machine's speed.

SHA-256 over the configuration, then every message of every topic in log order. The
configuration is its JSON with sorted keys and without ``software`` (versions of the packages
that ran it). Each message counts by its topic, its log time (ns) and the ``repr`` of its decoded
domain object (frozen dataclasses of plain values: floats print exactly), with the wall-clock
figures of :data:`WALL_CLOCK_FIELDS` zeroed: they measure the machine, not the mission.
docs/log-format.md says which planners' answers themselves depend on wall-clock time limits.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from sat_replay.log.config_json import config_to_json
from sat_replay.log.encode import time_ns
from sat_replay.log.reader import MissionReader
from sat_replay.types import MissionConfig, Plan, SolverStats

WALL_CLOCK_FIELDS = (
    "Plan.stats.wall_s",
    "Plan.stages[].stats.wall_s",
    "Plan.terms wall.<stage>",
)
"""The figures of a log that are wall-clock times (on ``/plan`` and ``/replay/recorded_plan``):
the solver's time of the plan and of each stage, and the terms named ``wall.*``."""
WALL_TERM_PREFIX = "wall."


def content_digest(path: str | Path) -> str:
    """The hex SHA-256 of the log's deterministic content (see the module docstring).
    Raises the reader's LogError for a log that cannot be read."""
    digest = hashlib.sha256()
    with MissionReader(path) as reader:
        digest.update(_config_text(reader.config).encode())
        for topic, t_s, obj in reader.messages(include_views=True):
            line = f"\n{topic} {time_ns(t_s)} {without_wall_clock(obj)!r}"
            digest.update(line.encode())
    return digest.hexdigest()


def _config_text(config: MissionConfig) -> str:
    doc = json.loads(config_to_json(config))
    doc.pop("software", None)
    return json.dumps(doc, sort_keys=True, separators=(",", ":"))


def without_wall_clock(obj: Any) -> Any:
    """``obj`` with its wall-clock figures zeroed (only a plan has any)."""
    if not isinstance(obj, Plan):
        return obj
    stages = tuple(replace(s, stats=_zeroed(s.stats)) for s in obj.stages)
    terms = tuple((k, 0.0 if k.startswith(WALL_TERM_PREFIX) else v) for k, v in obj.terms)
    return replace(obj, stats=_zeroed(obj.stats), stages=stages, terms=terms)


def _zeroed(stats: SolverStats) -> SolverStats:
    return replace(stats, wall_s=0.0)
