"""The regression gate: replay every log of a baseline folder with a candidate planner and fail
when the candidate scores worse than the recorded planner by more than a tolerance."""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sat_replay.metrics import score_h
from sat_replay.replay.compare import read_mission
from sat_replay.replay.engine import replay


@dataclass(frozen=True)
class CheckRow:
    log: str
    recorded_planner: str
    recorded_h: float
    candidate_h: float
    mode: str
    passed: bool
    note: str = ""


def check_baseline(
    baseline: Path, candidate: str, tolerance: float = 0.02, mode: str = "closed"
) -> list[CheckRow]:
    """One row per ``*.mcap`` in ``baseline``; a log without truth cannot be scored and passes
    with a note. ``tolerance`` is in units of H (0..1)."""
    rows = []
    logs = sorted(baseline.glob("*.mcap"))
    with tempfile.TemporaryDirectory(prefix="sat-replay-check-") as tmp:
        for log in logs:
            run = read_mission(log)
            config, recorded_h = run.config, score_h(run.samples)
            if math.isnan(recorded_h) or config.source != "simulation":
                rows.append(
                    CheckRow(
                        log.name,
                        config.planner,
                        recorded_h,
                        math.nan,
                        "-",
                        True,
                        "no truth to score (not a simulated log)",
                    )
                )
                continue
            result = replay(log, candidate, Path(tmp) / log.name, mode=mode)
            candidate_h = result.mission.score_h
            passed = candidate_h >= recorded_h - tolerance
            note = "; ".join(result.notes)
            rows.append(
                CheckRow(
                    log.name, config.planner, recorded_h, candidate_h, result.mode, passed, note
                )
            )
    return rows
