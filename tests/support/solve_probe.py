"""``sat-replay`` with two probes, to signal a command at a known point and measure what it lost.

    python tests/support/solve_probe.py PROGRESS_FILE sat-replay-arguments...

(:meth:`ProbedRun.start`) runs the CLI as the program would (``main()`` on ``sys.argv``),
after wrapping the ``sat`` planner's two solvers (the mPCTSP's branch-and-cut and the OCP's
IPOPT) and the ``tracking-ocp`` planner's IPOPT solve to print ``SOLVE <stage> <time>`` on
stderr when each starts and ``SOLVED <stage> <time>`` when it returns (``time.monotonic()``,
the same clock in every process of the machine), and writing the mission time of every
simulated step to PROGRESS_FILE (8 bytes, a little-endian double, rewritten in place): after
any signal, even SIGKILL, that file holds the mission time the simulation reached.
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_TIME = struct.Struct("<d")


@dataclass
class ProbedRun:
    """A probed ``sat-replay`` command started in a session of its own (so that a signal can
    go to its process group alone), its stderr read by a thread for the probe's lines."""

    proc: subprocess.Popen[bytes]
    progress: Path
    solves: list[tuple[str, str, float]] = field(default_factory=list)
    """(SOLVE or SOLVED, stage, monotonic time) as announced."""
    stderr: list[str] = field(default_factory=list)
    """The other lines of stderr."""

    @classmethod
    def start(cls, progress: Path, args: list[str], env: dict[str, str] | None = None) -> ProbedRun:
        proc = subprocess.Popen(
            [sys.executable, __file__, str(progress), *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
            start_new_session=True,
            preexec_fn=_default_stop_signals,
        )
        run = cls(proc, progress)
        threading.Thread(target=run._read, daemon=True).start()
        return run

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for raw in self.proc.stderr:
            line = raw.decode(errors="replace")
            parts = line.split()
            if len(parts) == 3 and parts[0] in ("SOLVE", "SOLVED"):
                self.solves.append((parts[0], parts[1], float(parts[2])))
            else:
                self.stderr.append(line)

    def wait_solve(self, index: int, timeout_s: float) -> float | None:
        """The start time of solve number ``index`` (0-based), once it has started; None if
        the command ended or ``timeout_s`` passed first."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.proc.poll() is None:
            starts = [t for kind, _, t in self.solves if kind == "SOLVE"]
            if len(starts) > index:
                return starts[index]
            time.sleep(0.002)
        return None

    def wait_mission_time(self, t_s: float, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.proc.poll() is None:
            if read_progress(self.progress) >= t_s:
                return True
            time.sleep(0.005)
        return False

    def in_solve_at(self, t: float) -> bool:
        """Whether a solve had started and not returned at monotonic time ``t``."""
        running = 0
        for kind, _, when in sorted(self.solves, key=lambda s: s[2]):
            if when > t:
                break
            running += 1 if kind == "SOLVE" else -1
        return running > 0

    def recorder_pid(self) -> int | None:
        """The command's first child process (a mission's recorder), while it runs."""
        children = Path(f"/proc/{self.proc.pid}/task/{self.proc.pid}/children")
        try:
            pids = children.read_text().split()
        except OSError:
            return None
        return int(pids[0]) if pids else None

    def send(self, sig: int, target: str = "process") -> float:
        """Send ``sig`` to the process, its process ``group``, or ``all`` (the group and the
        recorder, which has a session of its own); returns the monotonic time it was sent."""
        recorder = self.recorder_pid() if target == "all" else None
        t = time.monotonic()
        if target == "process":
            os.kill(self.proc.pid, sig)
        else:
            os.killpg(self.proc.pid, sig)
            if recorder is not None:
                os.kill(recorder, sig)
        return t

    def kill(self) -> None:
        """End the command and its group (the test's cleanup)."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()


def _default_stop_signals() -> None:
    """As in a terminal: a background job of a script starts with SIGINT ignored, which the
    command would respect (sat_replay.stop)."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def read_progress(path: Path) -> float:
    """The mission time the probed simulation reached (0 before its first step)."""
    data = path.read_bytes() if path.exists() else b""
    return _TIME.unpack(data)[0] if len(data) == _TIME.size else 0.0


def _announced(stage: str, solve: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(solve)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        print(f"SOLVE {stage} {time.monotonic():.6f}", file=sys.stderr, flush=True)
        try:
            return solve(*args, **kwargs)
        finally:
            print(f"SOLVED {stage} {time.monotonic():.6f}", file=sys.stderr, flush=True)

    return wrapper


def _install(progress: Path) -> None:
    import planners.sat.planner as sat_planner
    import planners.tracking.planner as tracking_planner
    from sat_replay.sim.simulator import SimulatedSource

    sat_planner.solve_prize_cycle = _announced("mpctsp", sat_planner.solve_prize_cycle)
    sat_planner.refine = _announced("ocp", sat_planner.refine)
    tracking_planner.solve = _announced("tracking-ocp", tracking_planner.solve)
    fd = os.open(progress, os.O_CREAT | os.O_WRONLY | os.O_TRUNC, 0o644)
    step = SimulatedSource.step

    def recorded_step(self: SimulatedSource) -> Any:
        data = step(self)
        if data is not None:
            os.pwrite(fd, _TIME.pack(data.t_s), 0)
        return data

    SimulatedSource.step = recorded_step  # type: ignore[method-assign]


def main() -> None:
    progress, args = Path(sys.argv[1]), sys.argv[2:]
    _install(progress)
    from sat_replay.cli.app import main as cli_main

    sys.argv = ["sat-replay", *args]
    cli_main()


if __name__ == "__main__":
    main()
