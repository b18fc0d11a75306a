"""``sat-replay`` with two probes, to signal a command at a known point and measure what it lost.

    python -m tests.support.solve_probe PROGRESS_FILE sat-replay-arguments...

runs the CLI as the program would (``main()`` on ``sys.argv``) after wrapping the ``sat``
planner's two solvers (the mPCTSP's branch-and-cut and the OCP's IPOPT) to print
``SOLVE <stage> <time>`` on stderr when each starts and ``SOLVED <stage> <time>`` when it returns
(``time.monotonic()``, the same clock in every process of the machine), and writing the mission
time of every simulated step to PROGRESS_FILE (8 bytes, a little-endian double, rewritten in
place): after any signal, even SIGKILL, that file holds the mission time the simulation reached.
"""

from __future__ import annotations

import functools
import os
import struct
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

_TIME = struct.Struct("<d")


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
    from sat_replay.sim.simulator import SimulatedSource

    sat_planner.solve_prize_cycle = _announced("mpctsp", sat_planner.solve_prize_cycle)
    sat_planner.refine = _announced("ocp", sat_planner.refine)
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
