"""Benchmark the importers: a real flight log -> a mission log, timed end to end.

    .venv/bin/python -m tools.bench_import [--data ../shared/data] [--repeat 3]

Cases: the 681 s ArduPlane flight (mavlogdump CSV dump, 3403 GPS fixes), the same with the
Ny-Ålesund virtual targets (1362 scans), the ArduCopter DataFlash .bin (2.9 MB, 1199 GPS
records), the QuadPlane .tlog and the PX4 ULog. For each: reading the log (``read_s``: parse,
checks, ImportedFlight), writing the mission log (``write_s``: projection, headings, sensor,
MCAP), the total, the counts and the output size. One JSON object per line; the best of
``--repeat`` runs (the machine is shared, so the minimum is the least disturbed figure) and the
median. The goal is a total under 2 s for the CSV flight and the .bin.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from sat_replay.importers import read_flight, write_mission

CASES = (
    ("arduplane-csv", "ardupilot", "flights/arduplane_p23_csv/bin_parser_GPS.csv", None),
    (
        "arduplane-csv+ny-alesund",
        "ardupilot",
        "flights/arduplane_p23_csv/bin_parser_GPS.csv",
        "ny-alesund",
    ),
    ("arducopter-bin", "ardupilot", "flights/dronekit_la_log171.bin", None),
    ("quadplane-tlog", "ardupilot", "flights/uavlogviewer_vtol.tlog", None),
    ("px4-ulog", "px4", "flights/sample_px4_events.ulg", None),
)


def bench(name: str, kind: str, path: Path, targets: str | None, repeat: int, out: Path) -> dict:
    reads, writes, totals = [], [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        flight = read_flight(kind, path)
        t1 = time.perf_counter()
        summary = write_mission(flight, out, targets=targets, seed=1)
        t2 = time.perf_counter()
        reads.append(t1 - t0)
        writes.append(t2 - t1)
        totals.append(t2 - t0)
    return {
        "case": name,
        "input": path.name,
        "input_bytes": path.stat().st_size,
        "fixes_kept": summary.fixes_kept,
        "fixes_dropped": sum(summary.dropped.values()),
        "duration_s": round(summary.duration_s, 1),
        "messages": summary.messages,
        "out_bytes": out.stat().st_size,
        "read_s": round(min(reads), 3),
        "write_s": round(min(writes), 3),
        "total_s": round(min(totals), 3),
        "total_median_s": round(statistics.median(totals), 3),
        "repeat": repeat,
        "cpus": os.cpu_count(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "data"
    )
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name, kind, rel, targets in CASES:
            path = args.data / rel
            if not path.is_file():
                print(json.dumps({"case": name, "skipped": f"{path} not found"}))
                continue
            print(
                json.dumps(bench(name, kind, path, targets, args.repeat, Path(tmp) / "o.mcap")),
                flush=True,
            )


if __name__ == "__main__":
    main()
