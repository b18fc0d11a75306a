"""Running ``sat-replay import`` in this process and checking what it promises on any input:
exit 0 with a valid mission log, or exit 2 with one line on stderr; never a traceback, never a
hang, never a partial log under the output's name, an existing output untouched on failure, and
with ``--json`` nothing on stdout but the JSON."""

from __future__ import annotations

import contextlib
import json
import math
import signal
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

import pytest

import sat_replay.cli.import_commands  # noqa: F401  (registers the command)
from sat_replay.cli.app import main
from sat_replay.log.reader import MissionReader
from sat_replay.outputs import partial_path

SENTINEL = b"an older mission log that a failed import must leave as it was\n"
IMPORT_DEADLINE_S = 60.0
"""An import of a test input that runs longer than this hangs (the real inputs take < 2 s)."""


class Hang(Exception):
    """The import ran past its deadline."""


@contextlib.contextmanager
def deadline(seconds: float) -> Iterator[None]:
    """Raise :class:`Hang` in the block once ``seconds`` of wall time have passed."""

    def expire(signum: int, frame: FrameType | None) -> None:
        raise Hang(f"still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


@dataclass(frozen=True)
class Outcome:
    code: int
    out: str
    err: str


def run_import(argv: list[str], capfd: pytest.CaptureFixture[str]) -> Outcome:
    """``sat-replay ARGV`` in this process; stdout and stderr read at the file descriptors, so
    what a C library prints is seen too."""
    capfd.readouterr()
    code = 0
    with deadline(IMPORT_DEADLINE_S):
        try:
            main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
    captured = capfd.readouterr()
    return Outcome(code, captured.out, captured.err)


def import_argv(kind: str, source: Path, out: Path, *options: str) -> list[str]:
    return ["import", kind, str(source), "--out", str(out), "--json", *options]


def assert_kept_promise(outcome: Outcome, out: Path) -> dict[str, Any] | None:
    """Check the promise of the module docstring for a run that wrote (or failed to write) to
    ``out``, which held :data:`SENTINEL` before; the JSON summary of a run that succeeded."""
    assert not partial_path(out).exists(), "a partial log was left beside the output"
    if outcome.code == 2:
        assert outcome.out == "", f"stdout of a failed --json import: {outcome.out[:300]!r}"
        assert outcome.err.startswith("sat-replay: error: "), outcome.err[:500]
        assert outcome.err.count("\n") == 1, f"more than one line: {outcome.err[:500]!r}"
        assert out.read_bytes() == SENTINEL, "a failed import touched the existing output"
        return None
    assert outcome.code == 0, f"exit {outcome.code}: {outcome.err[:500]!r}"
    summary = json.loads(outcome.out)  # the JSON and nothing else
    assert isinstance(summary, dict)
    assert_valid_log(out, summary)
    return summary


def assert_valid_log(out: Path, summary: dict[str, Any]) -> None:
    """The written log reads back as the summary says: every state finite, in the mission's
    duration, and as many as the fixes kept; every fix physical."""
    assert summary["fixes_read"] == summary["fixes_kept"] + summary["fixes_dropped"]
    with MissionReader(out) as reader:
        duration_s = reader.config.duration_s
        assert math.isfinite(duration_s) and duration_s >= 0.0
        assert reader.summary.topics["/uav/0/state"] == summary["fixes_kept"]
        count = 0
        for topic, t_s, obj in reader.messages(include_views=True):
            count += 1
            assert 0.0 <= t_s <= duration_s + 1e-6, f"{topic} at {t_s} s of {duration_s} s"
            if topic == "/uav/0/state":
                values = (obj.x_m, obj.y_m, obj.heading_rad, obj.speed_mps, obj.turn_rate_rps)
                assert all(math.isfinite(v) for v in values), obj
            elif topic == "/uav/0/fix":
                assert -90.0 <= obj.latitude_deg <= 90.0, obj
                assert -180.0 <= obj.longitude_deg <= 180.0, obj
                assert -500.0 <= obj.altitude_m <= 10_000.0, obj
        assert count == summary["messages"]


def with_sentinel(out: Path) -> Path:
    """``out`` holding :data:`SENTINEL`: the older file an import is about to replace."""
    out.write_bytes(SENTINEL)
    return out
