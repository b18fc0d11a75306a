"""The live status line of ``sat-replay record``: mission time, each vehicle (mode, arming, fix
rate, age of its last fix, link), packets in and out (and bytes that were no packet), detections
(and malformed datagrams), the last plan and guidance.

On a terminal it is one line redrawn four times a second (rich); otherwise a plain line is
printed every ``PLAIN_EVERY_S`` wall seconds, so a recording piped to a file still says how it
goes.
"""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Any, TextIO

from sat_replay.types import Plan

PLAIN_EVERY_S = 10.0


class StatusBoard:
    """What the line shows, read from the parts of a recording (``None`` for a part not in use).
    The mission loop's thread updates ``t_s`` and ``last_plan``."""

    def __init__(self, link: Any, telemetry: Any, feed: Any = None, guidance: Any = None) -> None:
        self.link = link
        self.telemetry = telemetry
        self.feed = feed
        self.guidance = guidance
        self.t_s = 0.0
        self.plans = 0
        self.last_plan: Plan | None = None
        self.scan_gaps = 0
        self._last_line = ""

    def plan(self, plan: Plan) -> None:
        self.plans += 1
        self.last_plan = plan

    def line(self) -> str:
        """The status line (the previous one if the recording changed under it: the display
        redraws from its own thread)."""
        with contextlib.suppress(RuntimeError):  # a dict resized while being read
            self._last_line = self._line()
        return self._last_line

    def _line(self) -> str:
        parts = [f"t {self.t_s:7.1f} s"]
        vehicles = {v.system_id: v for v in list(self.telemetry.vehicles.values())}
        for link in sorted(self.link.vehicle_links(), key=lambda v: v.system_id):
            v = vehicles.get(link.system_id)
            mode = (v.mode or "?") if v else "?"
            armed = "armed" if v is not None and v.armed else "disarmed"
            state = self.telemetry.latest.get(link.system_id)
            age = f"{self.t_s - state.t_s:.1f} s ago" if state is not None else "no fix"
            health = "LINK LOST" if link.lost else "link ok"
            guide = ""
            if self.guidance is not None:
                g = self.guidance.vehicles.get(link.system_id)
                guide = f", guide {g.state}" if g is not None else ""
            parts.append(
                f"uav {link.system_id} {mode} {armed} {link.fix_rate_hz(self.t_s):.1f} Hz "
                f"fix {age}, {health}{guide}"
            )
        if not vehicles:
            parts.append("no vehicle yet")
        bad = f", {self.link.bad_bytes} bad bytes" if self.link.bad_bytes else ""
        parts.append(f"packets {self.link.received} in, {self.link.sent} out{bad}")
        if self.feed is not None:
            parts.append(f"detections {self.feed.received - self.feed.malformed} "
                         f"({self.feed.malformed} malformed)")  # fmt: skip
        plan = self.last_plan
        if plan is not None:
            parts.append(
                f"plan {self.plans} at {plan.t_s:.1f} s {plan.stats.status} "
                f"{plan.stats.wall_s:.2f} s"
            )
        if self.guidance is not None and self.guidance.refused:
            parts.append(f"{self.guidance.refused} plans refused by the fence")
        return " | ".join(parts)


class StatusDisplay:
    """Shows a board's line while a recording runs (``with StatusDisplay(board): ...``); call
    :meth:`tick` from the loop."""

    def __init__(self, board: StatusBoard, quiet: bool = False, stream: TextIO | None = None):
        self.board = board
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self._live: Any = None
        self._next_plain = time.monotonic() + PLAIN_EVERY_S

    def __enter__(self) -> StatusDisplay:
        if not self.quiet and self.stream.isatty():
            from rich.console import Console
            from rich.live import Live
            from rich.text import Text

            board = self.board

            class _Line:
                def __rich__(self) -> Text:
                    return Text(board.line(), overflow="ellipsis", no_wrap=True)

            self._live = Live(
                _Line(), console=Console(file=self.stream), refresh_per_second=4, transient=True
            )
            self._live.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)
            self._live = None

    def tick(self) -> None:
        if self.quiet or self._live is not None:
            return
        now = time.monotonic()
        if now >= self._next_plain:
            self._next_plain = now + PLAIN_EVERY_S
            print(f"sat-replay record: {self.board.line()}", file=self.stream, flush=True)
