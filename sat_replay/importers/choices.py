"""What a user chooses when importing a flight, light to import: ``sat-replay import``'s help
and defaults read it without loading the readers."""

from __future__ import annotations

KINDS = ("ardupilot", "px4")
"""The autopilot log kinds :func:`sat_replay.importers.read_flight` reads."""
POSITION_SOURCES = ("gps", "nav")
"""Receiver fixes, or the autopilot's navigation estimate."""
DEFAULT_MAX_SPEED_MPS = 120.0
"""Speed above which a fix-to-fix step is a glitch: three times a fast small UAV (40 m/s), far
below a GNSS jump of hundreds of metres between 5 Hz fixes."""
