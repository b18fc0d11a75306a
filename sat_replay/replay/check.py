"""The regression gate: replay every log of a baseline folder with a candidate planner and fail
when the candidate scores worse than the recorded planner by more than a tolerance."""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sat_replay.errors import SatReplayError
from sat_replay.metrics import score_h
from sat_replay.replay.compare import read_mission
from sat_replay.replay.engine import replay


class NoBaselineError(SatReplayError):
    """A baseline folder with no mission log in it or under it."""


def baseline_logs(baseline: Path) -> list[Path]:
    """The mission logs (``*.mcap``) in ``baseline`` and its sub-folders, sorted by path (the
    folder ``campaign --logs`` writes nests them by planner and setting)."""
    if not baseline.is_dir():
        raise NoBaselineError(f"--baseline {baseline}: not a folder of mission logs")
    logs = sorted(p for p in baseline.rglob("*.mcap") if p.is_file())
    if not logs:
        raise NoBaselineError(f"--baseline {baseline}: no mission log (*.mcap) in it or under it")
    return logs


def _name(log: Path, baseline: Path) -> str:
    return log.relative_to(baseline).as_posix()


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
    """One row per ``*.mcap`` in ``baseline`` and its sub-folders (named by its path under
    ``baseline``); a log without truth cannot be scored and passes with a note. ``tolerance``
    is in units of H (0..1). No log at all is a :class:`NoBaselineError`."""
    rows = []
    logs = baseline_logs(baseline)
    with tempfile.TemporaryDirectory(prefix="sat-replay-check-") as tmp:
        for log in logs:
            run = read_mission(log)
            config, recorded_h = run.config, score_h(run.samples)
            if math.isnan(recorded_h) or config.source != "simulation":
                rows.append(
                    CheckRow(
                        _name(log, baseline),
                        config.planner,
                        recorded_h,
                        math.nan,
                        "-",
                        True,
                        "no truth to score (not a simulated log)",
                    )
                )
                continue
            result = replay(log, candidate, Path(tmp) / f"{len(rows)}.mcap", mode=mode)
            candidate_h = result.mission.score_h
            passed = candidate_h >= recorded_h - tolerance
            note = "; ".join(result.notes)
            rows.append(
                CheckRow(
                    _name(log, baseline),
                    config.planner,
                    recorded_h,
                    candidate_h,
                    result.mode,
                    passed,
                    note,
                )
            )
    return rows
