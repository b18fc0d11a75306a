"""Benchmark of ``sat-replay record``: 4 vehicles at 50 Hz GLOBAL_POSITION_INT each, generated
by a second process over loopback UDP. Prints one JSON object per line:

* ``record_cpu``: the CPU the recording takes (its process and its recorder child, from
  /proc), over ``--seconds`` of steady recording after start-up, in per cent of one core
  (goal: under 10 %); the packets it kept up with.
* ``detection_latency``: a detection datagram's arrival at the feed socket to the loop step
  that hands it to the observers (from then on the planner's next snapshot holds it), in ms,
  over the datagrams the generator sends at 10 Hz (goal: within 50 ms). Measured in this
  process, by wrapping the feed's parser and the estimator's step.

    .venv/bin/python -m tools.bench_record [--seconds 30] [--vehicles 4] [--rate 50]

``--generate PORT`` is the generator: HEARTBEAT at 1 Hz and GLOBAL_POSITION_INT at ``--rate``
for each vehicle (system ids 1..N, circling), and with ``--feed PORT2`` a detection datagram
every 0.1 s.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

LOOPBACK = "127.0.0.1"
_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def generate(port: int, seconds: float, vehicles: int, rate_hz: float, feed: int | None) -> None:
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    conn = mavutil.mavlink_connection(f"udpout:{LOOPBACK}:{port}", dialect="ardupilotmega")
    senders = [mavlink.MAVLink(conn, srcSystem=k, srcComponent=1) for k in range(1, vehicles + 1)]
    datagrams = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    start = time.monotonic()
    tick, seq = 0, 0
    while (t := tick / rate_hz) < seconds:
        wait = start + t - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        for k, mav in enumerate(senders):
            if tick % round(rate_hz) == 0:
                mav.send(mav.heartbeat_encode(1, 3, 129, 5, 4, 3))
            angle = 0.01 * t + k
            lat = 63.43 + 0.004 * math.sin(angle)
            lon = 10.39 + 0.008 * math.cos(angle)
            mav.send(
                mav.global_position_int_encode(
                    round(t * 1000), round(lat * 1e7), round(lon * 1e7), 100_000, 100_000,
                    1500, -1500, 0, round(math.degrees(angle) * 100) % 36000,
                )
            )  # fmt: skip
        if feed is not None and tick % max(1, round(rate_hz / 10)) == 0:
            seq += 1
            message = {
                "format": "sat_replay.detections",
                "version": 1,
                "uav_id": 1,
                "detections": [{"target_id": 99, "x_m": float(seq), "y_m": 0.0}],
            }
            datagrams.sendto(json.dumps(message).encode(), (LOOPBACK, feed))
        tick += 1


def _cpu_s(pid: int) -> float:
    """utime + stime of a process (s), 0 when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, IndexError, ValueError):
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(stat.parent.name))
    return out


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        return int(s.getsockname()[1])


def _generator(port: int, seconds: float, args: argparse.Namespace, feed: int | None = None):
    argv = [sys.executable, "-m", "tools.bench_record", "--generate", str(port)]
    argv += ["--seconds", str(seconds), "--vehicles", str(args.vehicles), "--rate", str(args.rate)]
    if feed is not None:
        argv += ["--feed", str(feed)]
    return subprocess.Popen(argv)


def bench_cpu(args: argparse.Namespace) -> dict:
    port = _free_port()
    settle_s = 8.0
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.mcap"
        argv = [
            sys.executable,
            "-m",
            "sat_replay",
            "record",
            "--mavlink",
            f"udpin:{LOOPBACK}:{port}",
        ]
        recorder = subprocess.Popen(
            [*argv, "--out", str(out), "--quiet", "--json"], stdout=subprocess.PIPE, text=True
        )
        generator = _generator(port, settle_s + args.seconds + 5.0, args)
        try:
            time.sleep(settle_s)  # start-up: imports, the first fix, the recorder child
            pids = [recorder.pid, *_children(recorder.pid)]
            cpu0, wall0 = sum(_cpu_s(p) for p in pids), time.monotonic()
            parts0 = [_cpu_s(p) for p in pids]
            time.sleep(args.seconds)
            parts = [_cpu_s(p) - c for p, c in zip(pids, parts0, strict=True)]
            wall = time.monotonic() - wall0
            cpu = sum(_cpu_s(p) for p in pids) - cpu0
        finally:
            recorder.send_signal(signal.SIGINT)
            report, _ = recorder.communicate(timeout=60)
            generator.kill()
            generator.wait(timeout=10)
    summary = json.loads(report.strip().splitlines()[-1])
    return {
        "bench": "record_cpu",
        "vehicles": args.vehicles,
        "rate_hz": args.rate,
        "seconds": round(wall, 2),
        "packets_in": summary["packets_in"],
        "fixes_kept": summary["fixes_kept"],
        "cpu_percent_of_one_core": round(100 * cpu / wall, 2),
        "parent_percent": round(100 * parts[0] / wall, 2),
        "recorder_child_percent": round(100 * sum(parts[1:]) / wall, 2),
        "goal_percent": 10,
    }


def bench_latency(args: argparse.Namespace) -> dict:
    from sat_replay.live import detections_feed
    from sat_replay.live.record import RecordOptions, record
    from sat_replay.mission import estimator

    arrivals: dict[int, float] = {}
    handed: dict[int, float] = {}
    parse, step = detections_feed.parse_datagram, estimator.Estimator.step

    def timed_parse(data: bytes, t_s: float):  # type: ignore[no-untyped-def]
        message = parse(data, t_s)
        for d in message.detections:
            arrivals[round(d.a)] = time.monotonic()
        return message

    def timed_step(self, t_s, uavs, scans):  # type: ignore[no-untyped-def]
        step(self, t_s, uavs, scans)
        now = time.monotonic()
        for scan in scans:
            for d in scan.detections:
                if d.target_id == 99:
                    handed.setdefault(round(d.x_m), now)

    detections_feed.parse_datagram = timed_parse  # type: ignore[assignment]
    estimator.Estimator.step = timed_step  # type: ignore[method-assign]
    port, feed = _free_port(), _free_port()
    stop = threading.Event()
    generator = _generator(port, args.seconds + 10.0, args, feed)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            options = RecordOptions(
                mavlink=f"udpin:{LOOPBACK}:{port}",
                out=Path(tmp) / "latency.mcap",
                detections=f"udp://{LOOPBACK}:{feed}",
                planner="lawnmower",
                duration_s=args.seconds,
                quiet=True,
            )
            result = record(options, stop)
            for child in multiprocessing.active_children():  # the recorder, fsyncing
                child.join()
    finally:
        detections_feed.parse_datagram = parse
        estimator.Estimator.step = step
        generator.kill()
        generator.wait(timeout=10)
    latencies = sorted(1000 * (handed[k] - arrivals[k]) for k in handed if k in arrivals)
    return {
        "bench": "detection_latency",
        "detections": len(latencies),
        "dt_s": result.config.params["dt_s"],
        "median_ms": round(statistics.median(latencies), 2),
        "p95_ms": round(latencies[int(0.95 * (len(latencies) - 1))], 2),
        "max_ms": round(latencies[-1], 2),
        "goal_ms": 50,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--vehicles", type=int, default=4)
    parser.add_argument("--rate", type=float, default=50.0)
    parser.add_argument("--generate", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--feed", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.generate is not None:
        generate(args.generate, args.seconds, args.vehicles, args.rate, args.feed)
        return 0
    print(json.dumps(bench_cpu(args)), flush=True)
    print(json.dumps(bench_latency(args)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
