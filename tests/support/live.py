"""Helpers of the live tests: loopback ports, the recorder and the simulated vehicle as separate
processes (every wait bounded), and readers of what a live log holds."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sat_replay.log.reader import MissionReader
from sat_replay.types import Event, MavlinkRaw
from tests.support.paths import REPO

LOOPBACK = "127.0.0.1"


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        return int(s.getsockname()[1])


def wait_until_bound(port: int, timeout_s: float = 30.0) -> None:
    """Wait until some process listens on UDP ``port`` (binding it fails)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind((LOOPBACK, port))
            except OSError:
                return
        time.sleep(0.05)
    raise AssertionError(f"nothing listens on udp port {port} after {timeout_s} s")


def sat_replay(*args: str) -> list[str]:
    return [sys.executable, "-m", "sat_replay", *args]


@dataclass
class Process:
    proc: subprocess.Popen[str]
    name: str

    def finish(self, timeout_s: float = 60.0) -> tuple[int, str, str]:
        """Wait (bounded) for the exit; (code, stdout, stderr)."""
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate(timeout=10)
            raise AssertionError(f"{self.name} did not finish in {timeout_s} s: {err}") from None
        return self.proc.returncode, out, err

    def signal(self, signum: int) -> None:
        with contextlib.suppress(ProcessLookupError):
            self.proc.send_signal(signum)


@contextlib.contextmanager
def started(argv: list[str], name: str) -> Iterator[Process]:
    """A child process, killed if the test leaves it running."""
    proc = subprocess.Popen(
        argv,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "RERUN_ANALYTICS": "0"},
    )
    process = Process(proc, name)
    try:
        yield process
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            proc.communicate(timeout=10)


def sim_vehicle(port: int, *args: str) -> list[str]:
    return sat_replay("sim-vehicle", "--connect", f"udpout:{LOOPBACK}:{port}", *args)


def record(port: int, out: Path, *args: str) -> list[str]:
    return sat_replay(
        "record", "--mavlink", f"udpin:{LOOPBACK}:{port}", "--out", str(out), "--json", *args
    )


def json_report(text: str) -> dict[str, Any]:
    """The last JSON object a command printed."""
    lines = [line for line in text.splitlines() if line.startswith("{")]
    assert lines, f"no JSON in the output: {text!r}"
    return json.loads(lines[-1])


def events(path: Path) -> list[Event]:
    with MissionReader(path) as reader:
        return [obj for _, _, obj in reader.messages(["/events"])]


def raw_packets(path: Path) -> list[MavlinkRaw]:
    with MissionReader(path) as reader:
        if "/mavlink/raw" not in reader.summary.topics:
            return []
        return [obj for _, _, obj in reader.messages(["/mavlink/raw"])]


def parse_packets(raws: list[MavlinkRaw]) -> list[tuple[MavlinkRaw, Any]]:
    """Each good raw packet with its pymavlink message."""
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    parser = mavlink.MAVLink(None)
    out = []
    for raw in raws:
        if raw.bad:
            continue
        messages = parser.parse_buffer(raw.data) or []
        assert len(messages) == 1, f"raw packet at {raw.t_s} s holds {len(messages)} messages"
        out.append((raw, messages[0]))
    return out
