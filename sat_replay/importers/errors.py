"""Errors of the flight-log importers. Each builds its one-line message from its fields and names
the file or option at fault; the CLI prints that line and exits with ``exit_code`` (2)."""

from __future__ import annotations

from pathlib import Path

from sat_replay.errors import SatReplayError


class FlightImportError(SatReplayError):
    """An autopilot log, option or target file that cannot be imported."""


class FlightLogError(FlightImportError):
    """A problem with one input file: the message names it."""

    def __init__(self, path: str | Path, detail: str) -> None:
        self.path = str(path)
        self.detail = detail
        super().__init__(f"{self.path}: {detail}")


class FlightLogNotFoundError(FlightLogError):
    def __init__(self, path: str | Path) -> None:
        super().__init__(path, "no such file")


class UnreadableFlightLogError(FlightLogError):
    """Not a log of the expected format, or nothing in it could be read."""


class NoPositionError(FlightLogError):
    """The log holds no usable position fix (no GPS, or no fix ever valid)."""


class UnknownKindError(FlightImportError):
    def __init__(self, kind: str, known: tuple[str, ...]) -> None:
        self.kind = kind
        super().__init__(f"unknown log kind {kind!r} (known: {', '.join(known)})")


class ImportOptionError(FlightImportError):
    """A bad command-line value (origin, FOV, position source, speed limit)."""

    def __init__(self, option: str, detail: str) -> None:
        self.option = option
        super().__init__(f"{option}: {detail}")


class TargetSpecError(FlightImportError):
    """A ``--targets`` value that is neither a known scenario nor a readable target file."""
