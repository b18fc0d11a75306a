"""Mission time of a live recording: the wall clock since the link came up, times a scale.

``t_s = time_scale * (monotonic() - start)``. The scale is 1 against a real vehicle; a simulated
vehicle running faster than real time (``sat-replay sim-vehicle --speedup K``, ArduPilot SITL
``--speedup K``) is recorded with ``--time-scale K``, so mission time stays the vehicle's time.
"""

from __future__ import annotations

import math
import threading
import time

_SLICE_S = 0.05
"""Longest single sleep while waiting, so a stop request is seen within 50 ms."""


class MissionClock:
    def __init__(self, time_scale: float = 1.0) -> None:
        if not (math.isfinite(time_scale) and time_scale > 0):
            raise ValueError(f"time scale must be a positive number, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._start: float | None = None
        self.start_unix_s = math.nan

    @property
    def started(self) -> bool:
        return self._start is not None

    def start(self, wall_s: float | None = None) -> None:
        """t = 0 at monotonic time ``wall_s`` (now when None)."""
        now = time.monotonic()
        self._start = now if wall_s is None else wall_s
        self.start_unix_s = time.time() - (now - self._start)
        """The UTC (Unix seconds) of t = 0."""

    def at(self, wall_s: float) -> float:
        """Mission time (s, >= 0) of a monotonic instant; 0 before the start."""
        if self._start is None:
            return 0.0
        return max(0.0, (wall_s - self._start) * self.time_scale)

    def now_s(self) -> float:
        return self.at(time.monotonic())

    def wall_s(self, seconds: float) -> float:
        """Wall seconds that ``seconds`` of mission time take."""
        return seconds / self.time_scale

    def wait_until(self, t_s: float, stop: threading.Event) -> bool:
        """Sleep until mission time ``t_s``; False when ``stop`` was set first."""
        while not stop.is_set():
            left = self.wall_s(t_s - self.now_s())
            if left <= 0.0:
                return True
            stop.wait(min(left, _SLICE_S))
        return False
