"""A real ``sat-replay simulate`` (the ``sat`` planner, Table 5.1) signalled while one of its
solves runs (tests/support/solve_probe.py says when): each stop signal, to the process or to
its process group, ends it with 128 + the signal number and a finished log that says it was cut
short, when, and why; SIGKILL leaves the recorder to finish the log from what it received
(at most 10 s of mission behind); SIGKILL of every process leaves NAME.partial, which reads as
cut short. Timings are safety bounds only (tools/bench_stop.py measures them)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from sat_replay.log import topics
from sat_replay.log.reader import MissionReader
from sat_replay.log.recovery import NO_SUMMARY, inspect
from sat_replay.mission.recorder_process import PARENT_LOST
from sat_replay.outputs import partial_path
from tests.support.solve_probe import ProbedRun, read_progress

pytestmark = pytest.mark.slow

MISSION = ["simulate", "sat", "--planner", "sat", "--duration", "600", "--seed", "1", "--json"]
BOUND_S = 60.0
"""How long a signalled command may take to end before the test fails (a safety net)."""


class Flight:
    """A probed mission writing ``out``, stopped by the test."""

    def __init__(self, tmp_path: Path) -> None:
        self.out = tmp_path / "mission.mcap"
        self.run = ProbedRun.start(tmp_path / "progress", [*MISSION, "--out", str(self.out)])

    def signal_during_solve(self, sig: int, target: str = "process", index: int = 3) -> None:
        """Signal the command while its solve number ``index`` runs (3: the OCP of the replan
        at 40 s, once a first batch of records has gone to the recorder)."""
        started = self.run.wait_solve(index, 300.0)
        assert started is not None, f"no solve started: {''.join(self.run.stderr)}"
        time.sleep(0.02)
        t = self.run.send(sig, target)
        self.run.proc.wait(timeout=BOUND_S)
        time.sleep(0.05)  # the stopped solve's SOLVED line
        assert self.run.in_solve_at(t), "the signal came between two solves"

    def published_log(self) -> Path:
        """The log under its name, once the recorder has renamed it into place."""
        deadline = time.monotonic() + BOUND_S
        while not self.out.exists():
            assert time.monotonic() < deadline, "the log was never published"
            time.sleep(0.05)
        assert not partial_path(self.out).exists()
        return self.out

    @property
    def reached_s(self) -> float:
        return read_progress(self.run.progress)


@pytest.fixture
def flight(tmp_path: Path) -> Iterator[Flight]:
    f = Flight(tmp_path)
    yield f
    f.run.kill()


def _events(path: Path) -> list[str]:
    with MissionReader(path) as reader:
        assert sum(1 for _ in reader.messages(include_views=True)) == reader.summary.messages
        return [e.name for _, _, e in reader.messages([topics.EVENTS])]


def _info_line(path: Path) -> str:
    result = subprocess.run(
        [sys.executable, "-m", "sat_replay", "info", str(path)],
        capture_output=True,
        text=True,
        timeout=BOUND_S,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.splitlines()[0]


@pytest.mark.parametrize("target", ["process", "group"])
@pytest.mark.parametrize("name", ["SIGINT", "SIGTERM", "SIGHUP"])
def test_a_stop_signal_during_a_solve_ends_simulate_with_a_finished_cut_short_log(
    flight: Flight, name: str, target: str
) -> None:
    sig = getattr(signal, name)
    flight.signal_during_solve(sig, target)
    assert flight.run.proc.returncode == 128 + sig  # 130, 143, 129
    assert f"sat-replay: stopped by {name}\n" in flight.run.stderr
    assert flight.run.proc.stdout is not None
    assert json.loads(flight.run.proc.stdout.read())["cut_short"] is True
    log = flight.published_log()
    info = inspect(log)
    assert info.has_summary and not info.complete and info.cut_reason == name
    assert info.cut_short_at_s == pytest.approx(flight.reached_s)  # nothing lost
    assert info.end_s == pytest.approx(flight.reached_s)
    assert _events(log)[-1] == "mission_cut_short"
    assert f"cut short at {round(flight.reached_s, 1):g} s of 600 s (stopped by {name})" in (
        _info_line(log)
    )


def test_sigkill_to_the_process_group_leaves_the_recorder_to_finish_the_log(
    flight: Flight,
) -> None:
    flight.signal_during_solve(signal.SIGKILL, "group")
    assert flight.run.proc.returncode == -signal.SIGKILL
    log = flight.published_log()
    info = inspect(log)
    assert info.has_summary and not info.complete and info.cut_reason == PARENT_LOST
    assert info.end_s is not None and flight.reached_s - 10.5 <= info.end_s <= flight.reached_s
    assert "cut short at" in _info_line(log)


def test_sigkill_of_every_process_leaves_a_partial_log_that_reads_cut_short(
    flight: Flight,
) -> None:
    flight.signal_during_solve(signal.SIGKILL, "all")
    time.sleep(0.5)
    assert not flight.out.exists()
    partial = partial_path(flight.out)
    info = inspect(partial)
    assert not info.has_summary and not info.complete and info.cut_reason == NO_SUMMARY
    assert info.end_s is not None and flight.reached_s - 20.5 <= info.end_s <= flight.reached_s
    assert "incomplete: cut short at" in _info_line(partial)


def _catches(pid: int, sig: int) -> bool | None:
    """Whether process ``pid`` has a handler for ``sig`` (its SigCgt mask); None once gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    mask = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(mask, 16) >> (sig - 1) & 1)


def test_a_second_signal_ends_simulate_at_once_and_the_recorder_finishes_the_log(
    flight: Flight,
) -> None:
    assert flight.run.wait_solve(3, 300.0) is not None
    flight.run.send(signal.SIGTERM)
    while _catches(flight.run.proc.pid, signal.SIGINT):  # until the first one is handled
        time.sleep(0.0005)
    flight.run.send(signal.SIGINT)
    flight.run.proc.wait(timeout=BOUND_S)
    assert flight.run.proc.returncode == -signal.SIGINT  # the default action: killed by it
    info = inspect(flight.published_log())
    assert info.has_summary and not info.complete and info.cut_reason == PARENT_LOST
