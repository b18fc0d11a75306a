"""Benchmark: what the recorder's handover costs the simulation process itself, in CPU time.

Runs the 1800 s ``sat`` mission with ``lawnmower`` unrecorded, and with the background recorder's
handover alone (:class:`~sat_replay.mission.recorder_process.RecordBatcher`: records built as
tuples, each 10 s batch pickled, then dropped; no child, no file), interleaved, and compares the
process's CPU time. This is the part of the recording overhead that the simulation's own code
decides. The rest of what ``tools/bench_sim.py`` measures is running a second process beside it
(docs/benchmarks.md). Use this benchmark to judge a change to the handover: instruction counts
(``tools/bench_recording_cost.py``) have pointed the wrong way for one. Prints one JSON object.

    .venv/bin/python -m tools.bench_handover [--repeat 7] [--duration 1800]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sat_replay.mission.recorder_process import RecordBatcher, pickle_batch
from sat_replay.mission.run import prepare, run_prepared


class _PickleAndDrop(RecordBatcher):
    """The handover with the batches pickled as for the child, then dropped."""

    def __init__(self) -> None:
        super().__init__()
        self.bytes_pickled = 0

    def _deliver(self, batch: list[tuple[Any, ...]]) -> None:
        if batch:
            self.bytes_pickled += len(pickle_batch(batch))

    def close(self) -> None:
        self._send()


def run_once(duration_s: float, handover: bool) -> tuple[float, int]:
    """(CPU seconds of this process, bytes pickled) for one mission."""
    mission = prepare("sat", "lawnmower", 1, {}, {}, duration_s)
    sink = _PickleAndDrop() if handover else None
    cpu0 = time.process_time()
    run_prepared(mission, None, extra_sinks=(sink,) if sink is not None else ())
    if sink is not None:
        sink.close()
    return time.process_time() - cpu0, sink.bytes_pickled if sink is not None else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--duration", type=float, default=1800.0)
    args = parser.parse_args()
    cpus: dict[bool, list[float]] = {True: [], False: []}
    pickled = 0
    for _ in range(args.repeat):  # interleaved, so both see the same machine
        for handover in (True, False):
            cpu, pickled_now = run_once(args.duration, handover)
            cpus[handover].append(cpu)
            pickled = max(pickled, pickled_now)
    plain, with_handover = statistics.median(cpus[False]), statistics.median(cpus[True])
    print(
        json.dumps(
            {
                "bench": "recording-handover-cpu",
                "scenario": "sat",
                "planner": "lawnmower",
                "duration_s": args.duration,
                "cpu_s_median_unrecorded": round(plain, 3),
                "cpu_s_median_handover": round(with_handover, 3),
                "overhead": round(with_handover / plain - 1.0, 4),
                "overhead_best_to_best": round(min(cpus[True]) / min(cpus[False]) - 1.0, 4),
                "bytes_pickled": pickled,
                "load_avg_1min": os.getloadavg()[0],
            }
        )
    )


if __name__ == "__main__":
    main()
