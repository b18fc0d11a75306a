"""Errors of the mission log format. Each builds its one-line message from its fields and names
the file at fault; the CLI prints that line and exits with ``exit_code`` (2)."""

from __future__ import annotations

from pathlib import Path

from sat_replay.errors import SatReplayError


class LogError(SatReplayError):
    """A mission log that cannot be opened, read, written or recovered."""

    def __init__(self, path: str | Path, detail: str) -> None:
        self.path = str(path)
        self.detail = detail
        super().__init__(f"{self.path}: {detail}")


class LogNotFoundError(LogError):
    def __init__(self, path: str | Path) -> None:
        super().__init__(path, "no such file")


class NotMcapError(LogError):
    """The file does not start with the MCAP magic bytes."""

    def __init__(
        self, path: str | Path, detail: str = "not an MCAP file (bad magic bytes)"
    ) -> None:
        super().__init__(path, detail)


class NotMissionLogError(LogError):
    """An MCAP file, but not a sat_replay mission log (no usable mission metadata record)."""

    def __init__(self, path: str | Path, detail: str) -> None:
        super().__init__(path, f"not a sat_replay mission log: {detail}")


class MissionConfigFormatError(NotMissionLogError):
    """The mission configuration JSON of a log is malformed or of an unsupported version;
    ``reason`` names the field at fault."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.reason = reason
        super().__init__(path, reason)


class LogContentError(LogError):
    """A well-formed mission log whose configuration holds a value no mission can have (a NaN
    duration, a time step of a nanosecond); the message names the field."""


class DamagedLogError(LogError):
    """A mission log whose data cannot be read as stored; `sat-replay recover` may save it."""

    def __init__(self, path: str | Path, detail: str) -> None:
        super().__init__(
            path, f"damaged: {detail} (run `sat-replay doctor` and `sat-replay recover`)"
        )


class LogWriteError(LogError):
    """A message or configuration the writer cannot store."""


class RecoveryError(LogError):
    """A recovery that cannot be done (nothing to recover, output would overwrite input)."""
