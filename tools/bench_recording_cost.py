"""Benchmark: what recording costs the simulation, in instructions (callgrind), not seconds.

The wall-time benchmark (``tools/bench_sim.py``) pairs runs with and without a log; on this
machine a pair differs by +-1.5 % whatever is run, so a change of a few tenths of a per cent
in the recording overhead cannot be seen in it. Instruction counts can: this runs the ``sat``
mission with ``lawnmower`` once unrecorded and once recorded, each under ``valgrind
--tool=callgrind`` with collection switched on only around :func:`run_prepared` (a tiny C shim
issues callgrind's client requests), and counts the simulation process's instructions; the
recorder child's are not the simulation's. The same code gives nearly the same count from run
to run (hash randomisation differs per process; docs/benchmarks.md gives the spread).
Instructions are a guide, not the cost: a change can cut them and still make the simulation's
CPU time grow (docs/benchmarks.md).
Needs valgrind and a C compiler; a warm-up mission first, so that first-use imports are not
counted. Prints one JSON object.

    .venv/bin/python -m tools.bench_recording_cost [--duration 200]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

_SHIM = """#include <valgrind/callgrind.h>
void cg_start(void) { CALLGRIND_ZERO_STATS; CALLGRIND_TOGGLE_COLLECT; }
void cg_stop(void) { CALLGRIND_TOGGLE_COLLECT; CALLGRIND_DUMP_STATS_AT("run"); }
"""


def worker(recorded: bool, duration_s: float, shim: Path, tmp: Path) -> None:
    """Run inside callgrind: a warm-up mission, then the counted one."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from sat_replay.mission.run import prepare, run_prepared

    lib = ctypes.CDLL(str(shim))
    out = tmp / "run.mcap" if recorded else None
    run_prepared(prepare("sat", "lawnmower", 1, {}, {}, 20.0), out)
    mission = prepare("sat", "lawnmower", 1, {}, {}, duration_s)
    lib.cg_start()
    run_prepared(mission, out)
    lib.cg_stop()


def count(recorded: bool, duration_s: float, shim: Path, tmp: Path) -> int:
    """The instructions the simulation process ran inside ``run_prepared``."""
    run_dir = tmp / ("recorded" if recorded else "unrecorded")
    run_dir.mkdir()
    cmd = [
        "valgrind",
        "--tool=callgrind",
        "--collect-atstart=no",
        f"--callgrind-out-file={run_dir}/cg.%p",
        f"--log-file={run_dir}/valgrind.%p",
        sys.executable,
        __file__,
        "--worker",
        "recorded" if recorded else "unrecorded",
        "--duration",
        str(duration_s),
        "--shim",
        str(shim),
        "--tmp",
        str(run_dir),
    ]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    (dump,) = run_dir.glob("cg.*.1")  # only the process that called cg_stop dumps a part
    for line in dump.read_text().splitlines():
        if line.startswith("summary:"):
            return int(line.split()[1])
    raise RuntimeError(f"no summary line in {dump}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=200.0)
    parser.add_argument("--worker", choices=("recorded", "unrecorded"))
    parser.add_argument("--shim", type=Path)
    parser.add_argument("--tmp", type=Path)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker == "recorded", args.duration, args.shim, args.tmp)
        return
    missing = [tool for tool in ("valgrind", "cc") if shutil.which(tool) is None]
    if missing:
        sys.exit(f"bench_recording_cost: needs {' and '.join(missing)} on PATH")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        (tmp / "shim.c").write_text(_SHIM)
        shim = tmp / "libcgshim.so"
        subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-o", shim, tmp / "shim.c"], check=True)
        with ThreadPoolExecutor(2) as pool:  # the two runs on the two cores
            plain, recorded = pool.map(lambda r: count(r, args.duration, shim, tmp), (False, True))
    print(
        json.dumps(
            {
                "bench": "recording-instructions",
                "scenario": "sat",
                "planner": "lawnmower",
                "duration_s": args.duration,
                "unrecorded_instructions": plain,
                "recorded_instructions": recorded,
                "recording_instructions": recorded - plain,
                "overhead": round(recorded / plain - 1.0, 4),
            }
        )
    )


if __name__ == "__main__":
    main()
