"""Benchmark the mission log: write and read back a 30-minute mission's worth of messages.

    .venv/bin/python -m tools.bench_log [--duration-s 1800] [--repeat 3] [--out DIR]

The mission: ``tests.support.synthetic_mission.BENCH_LOG``: 10 Hz telemetry of one UAV (state +
fix) and its detection sets (the targets in its FOV), 1 Hz tracks of the targets found so far
(of 10) with covariances and the truth of the 10 targets beside them (the mission loop records
the truth at the estimate times), an 80-cell grid (plus its foxglove.Grid view) and an NVP set,
a plan every 40 s with a 200-point path, and events. The domain objects are built first
(seeded), then timed: writing them (per message), reading them back decoded into domain types
(primary topics, and with the views), the cost of a reader opening the file, and the file
size. Prints one JSON object per line; the best of ``--repeat``
runs is reported (the machine is shared, so the minimum is the least disturbed figure).

What writing adds to a simulation (where the recorder runs on a second core) is measured by
``tools.bench_sim``, recorded against unrecorded.

``--library`` adds two lines comparing with the libraries the project could use instead
(:mod:`tools.log_library`): the log read back by the mcap library's reader
(``mcap.reader.make_reader(...).iter_messages``, decoded by the project's decoders into the same
objects, checked equal) against ``MissionReader``'s scanner; the same messages written by
``mcap.writer.Writer`` against the project's ``McapFileWriter``; and encoded by protobuf's API
against ``log/wire.py``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from sat_replay.geodesy import LocalProjection
from sat_replay.log import MissionReader, MissionWriter
from sat_replay.log.decode import decoder_for
from sat_replay.log.topics import TopicKind
from sat_replay.log.writer import DEFAULT_CHUNK_SIZE_BYTES
from sat_replay.types import (
    DetectionSet,
    MissionConfig,
    NvpSet,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)
from tests.support.synthetic_mission import BENCH_LOG
from tools import log_library


def bench_once(
    objects: list[Any], config: MissionConfig, path: Path, views: bool = True
) -> dict[str, float]:
    """Wall-clock (perf_counter) and CPU (process_time) seconds of each step."""
    w0, c0 = time.perf_counter(), time.process_time()
    with MissionWriter(path, config, write_fix=views, write_foxglove_grid=views) as writer:
        writer.write_all(objects)
        messages = writer.message_count
    w1, c1 = time.perf_counter(), time.process_time()
    with MissionReader(path) as reader:
        w_open = time.perf_counter()
        read = sum(1 for _ in reader.messages())
    w2, c2 = time.perf_counter(), time.process_time()
    with MissionReader(path) as reader:
        read_all = sum(1 for _ in reader.messages(include_views=True))
    w3, c3 = time.perf_counter(), time.process_time()
    return {
        "messages": messages,
        "write_s": w1 - w0,
        "write_cpu_s": c1 - c0,
        "open_s": w_open - w1,
        "read_s": w2 - w1,
        "read_cpu_s": c2 - c1,
        "read_messages": read,
        "read_with_views_s": w3 - w2,
        "read_with_views_cpu_s": c3 - c2,
        "read_with_views_messages": read_all,
        "file_bytes": path.stat().st_size,
    }


def _best_time(fn: Any, repeat: int) -> tuple[float, float]:
    """(best wall s, best CPU s) of ``repeat`` calls of ``fn``."""
    walls, cpus = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus)


def bench_library_read(path: Path, repeat: int) -> dict[str, Any]:
    """The primary topics read by MissionReader and by the mcap library's reader."""
    names = log_library.primary_topics(path)
    with MissionReader(path) as reader:
        ours = list(reader.messages())
    theirs = list(log_library.read_with_library(path, names))
    if repr(ours) != repr(theirs):  # repr: NaN objectives compare unequal otherwise
        raise SystemExit("the mcap library's reader gave other objects than MissionReader")
    out: dict[str, Any] = {"bench": "log_read_library", "messages": len(ours), "same": True}
    del ours, theirs  # timed below without them: live objects slow the garbage collector

    def scanner() -> None:
        with MissionReader(path) as reader:
            for _ in reader.messages():
                pass

    def library(**options: bool) -> None:
        for _ in log_library.read_with_library(path, names, **options):
            pass

    for name, fn in (
        ("scanner_read", scanner),
        ("library_read", library),
        ("library_iterate", lambda: library(decode=False)),
        ("library_iterate_file_order", lambda: library(decode=False, log_time_order=False)),
        ("library_protobuf_read", lambda: log_library.read_protobuf_with_library(path, names)),
    ):
        wall, cpu = _best_time(fn, repeat)
        out[f"{name}_s"], out[f"{name}_cpu_s"] = round(wall, 4), round(cpu, 4)
    return out


def _encodings(objects: list[Any], config: MissionConfig) -> list[tuple[Any, Any, Any]]:
    """(our encoder, protobuf's, object) for every message that log/wire.py encodes; checks
    that both give bytes that decode to the same object."""
    table = log_library.encoders(LocalProjection(config.origin))
    kinds: dict[type, tuple[TopicKind, ...]] = {
        UavState: (TopicKind.UAV_STATE, TopicKind.UAV_FIX),
        DetectionSet: (TopicKind.DETECTIONS,),
        TruthSet: (TopicKind.TRUTH,),
        TrackSet: (TopicKind.TRACKS,),
        ProbabilityGrid: (TopicKind.GRID, TopicKind.GRID_FOXGLOVE),
        NvpSet: (TopicKind.NVP,),
    }
    out = []
    for obj in objects:
        for kind in kinds.get(type(obj), ()):
            ours, api = table[kind]
            decode = decoder_for(kind, getattr(obj, "uav_id", None))
            if repr(decode(ours(obj))) != repr(decode(api(obj))):
                raise SystemExit(f"protobuf's encoder gave another {type(obj).__name__}")
            out.append((ours, api, obj))
    return out


def bench_library_write(
    objects: list[Any], config: MissionConfig, path: Path, repeat: int
) -> dict[str, Any]:
    """The log's messages written by McapFileWriter and mcap.writer.Writer, and encoded by
    log/wire.py and protobuf's API."""
    records = log_library.raw_records(path)
    out: dict[str, Any] = {"bench": "log_write_library", "messages": len(records)}
    other = path.with_name("library.mcap")
    for name, compressed in (("zstd", True), ("none", False)):
        wall, cpu = _best_time(
            lambda c=compressed: log_library.write_with_project(other, records, compressed=c),
            repeat,
        )
        out[f"writer_{name}_s"], out[f"writer_{name}_cpu_s"] = round(wall, 4), round(cpu, 4)
        out[f"writer_{name}_bytes"] = other.stat().st_size
        wall, cpu = _best_time(
            lambda c=compressed: log_library.write_with_library(
                other, records, chunk_size=DEFAULT_CHUNK_SIZE_BYTES, compressed=c
            ),
            repeat,
        )
        out[f"library_writer_{name}_s"] = round(wall, 4)
        out[f"library_writer_{name}_cpu_s"] = round(cpu, 4)
        out[f"library_writer_{name}_bytes"] = other.stat().st_size
        if log_library.raw_records(other) != records:
            raise SystemExit("mcap.writer.Writer wrote other messages")
    encodings = _encodings(objects, config)
    for name, side in (("wire_encode", 0), ("protobuf_encode", 1)):
        wall, cpu = _best_time(lambda s=side: [e[s](e[2]) for e in encodings], repeat)
        out[f"{name}_s"], out[f"{name}_cpu_s"] = round(wall, 4), round(cpu, 4)
    out["encoded_messages"] = len(encodings)
    return out


def reference_us() -> float:
    """µs to build one small frozen dataclass: a yardstick of this machine's Python speed at
    the time of the run (the machine is shared), to compare runs made under different load."""
    t0 = time.process_time()
    for k in range(100_000):
        UavState(0, 0.1, 1.0, 2.0, 3.0, float(k))
    return (time.process_time() - t0) * 10.0


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=1800.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="directory for the log")
    parser.add_argument("--no-views", action="store_true", help="no fix or foxglove grid topics")
    parser.add_argument(
        "--library",
        action="store_true",
        help="also the mcap library's reader and writer and protobuf's encoder",
    )
    args = parser.parse_args(argv)
    mission = replace(BENCH_LOG, duration_s=args.duration_s)
    config, objects = mission.config(), mission.objects()
    with tempfile.TemporaryDirectory() as tmp:
        path = (args.out or Path(tmp)) / "bench_mission.mcap"
        runs = [bench_once(objects, config, path, not args.no_views) for _ in range(args.repeat)]
        if args.library:
            library = [
                bench_library_read(path, args.repeat),
                bench_library_write(objects, config, path, args.repeat),
            ]
    reference = min(reference_us() for _ in range(args.repeat))
    best = {key: min(r[key] for r in runs) for key in runs[0]}
    n = best["messages"]
    print(
        json.dumps(
            {
                "bench": "log_write",
                "views": not args.no_views,
                "duration_s": args.duration_s,
                "messages": n,
                "write_s": round(best["write_s"], 4),
                "write_cpu_s": round(best["write_cpu_s"], 4),
                "write_us_per_message": round(1e6 * best["write_s"] / n, 2),
                "write_cpu_us_per_message": round(1e6 * best["write_cpu_s"] / n, 2),
                "file_bytes": best["file_bytes"],
                "bytes_per_message": round(best["file_bytes"] / n, 1),
                "runs": args.repeat,
                "reference_us_per_dataclass": round(reference, 3),
            }
        )
    )
    print(
        json.dumps(
            {
                "bench": "log_read",
                "messages": best["read_messages"],
                "read_s": round(best["read_s"], 4),
                "read_cpu_s": round(best["read_cpu_s"], 4),
                "read_us_per_message": round(1e6 * best["read_s"] / best["read_messages"], 2),
                "read_cpu_us_per_message": round(
                    1e6 * best["read_cpu_s"] / best["read_messages"], 2
                ),
                "open_s": round(best["open_s"], 4),
                "with_views_messages": best["read_with_views_messages"],
                "with_views_read_s": round(best["read_with_views_s"], 4),
                "with_views_read_cpu_s": round(best["read_with_views_cpu_s"], 4),
                "runs": args.repeat,
            }
        )
    )
    for line in library if args.library else []:
        print(json.dumps(line | {"runs": args.repeat}))


if __name__ == "__main__":
    main()
