"""Importers: real autopilot logs (ArduPilot DataFlash .bin / CSV dumps / MAVLink .tlog, PX4
ULog) -> :class:`ImportedFlight` -> a sat_replay mission log, optionally with virtual targets
seen by a simulated sensor from the recorded flight (as in the Ny-Ålesund trial, 3.7)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from sat_replay.importers.choices import DEFAULT_MAX_SPEED_MPS, KINDS, POSITION_SOURCES
from sat_replay.importers.errors import (
    FlightImportError,
    FlightLogNotFoundError,
    ImportOptionError,
    NoPositionError,
    TargetSpecError,
    UnknownKindError,
    UnreadableFlightLogError,
)

if TYPE_CHECKING:
    from sat_replay.importers.base import ImportedFlight
    from sat_replay.importers.to_mission import ImportSummary, write_mission


def read_flight(
    kind: str,
    path: str | Path,
    *,
    position_source: str = "gps",
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS,
) -> ImportedFlight:
    """Read an autopilot log of ``kind`` (``ardupilot`` or ``px4``).

    Raises UnknownKindError, ImportOptionError, FlightLogNotFoundError,
    UnreadableFlightLogError or NoPositionError (all SatReplayError, one line each).
    """
    if kind not in KINDS:
        raise UnknownKindError(kind, KINDS)
    if position_source not in POSITION_SOURCES:
        raise ImportOptionError(
            "--position", f"must be one of {', '.join(POSITION_SOURCES)}, got {position_source!r}"
        )
    if not (max_speed_mps > 0 and max_speed_mps < float("inf")):
        raise ImportOptionError(
            "--max-speed", f"must be a positive speed in m/s, got {max_speed_mps}"
        )
    if kind == "ardupilot":
        from sat_replay.importers.ardupilot import read_ardupilot

        return read_ardupilot(path, position_source=position_source, max_speed_mps=max_speed_mps)
    from sat_replay.importers.px4 import read_px4

    return read_px4(path, position_source=position_source, max_speed_mps=max_speed_mps)


def __getattr__(name: str) -> Any:
    # The flight model and the mission writer load numpy and the simulator: imported on first
    # use, so that the package's options (KINDS, ...) stay light to read.
    if name == "ImportedFlight":
        from sat_replay.importers.base import ImportedFlight

        return ImportedFlight
    if name in ("ImportSummary", "write_mission"):
        from sat_replay.importers import to_mission

        return getattr(to_mission, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "DEFAULT_MAX_SPEED_MPS",
    "KINDS",
    "POSITION_SOURCES",
    "FlightImportError",
    "FlightLogNotFoundError",
    "ImportOptionError",
    "ImportSummary",
    "ImportedFlight",
    "NoPositionError",
    "TargetSpecError",
    "UnknownKindError",
    "UnreadableFlightLogError",
    "read_flight",
    "write_mission",
]
