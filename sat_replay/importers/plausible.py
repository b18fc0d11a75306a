"""What an imported value may be: the physical ranges of geodetic positions and the time span of
one flight, written once for the ``--origin`` option and for every record an importer reads.

A log may come from a damaged card or a corrupt radio link, so a value a receiver or an
autopilot could not have produced is bad data: the record holding it is dropped and counted
(a position fix), left out with a note (a mode change, a text), or its field is taken as
unknown (a ground speed, a GPS time).

- Latitude in [-90, 90] and longitude in [-180, 180] degrees; altitude above mean sea level in
  ``ALTITUDE_RANGE_M``, from below the Dead Sea shore to above the highest ground.
- Boot time (s since the autopilot started) not negative, and within ``MAX_FLIGHT_S / 2`` of the
  median boot time of the log's position records: the records of one flight of at most
  ``MAX_FLIGHT_S`` lie there, whatever a few corrupt times say (the median is the middle record's
  time, which a minority of bad records cannot move out of the flight).
- UTC (Unix seconds) from the GPS epoch (1980-01-06) to 2100-01-01.
"""

from __future__ import annotations

import math

import numpy as np

from sat_replay.scenarios.fields import MAX_DURATION_S

LATITUDE_RANGE_DEG = (-90.0, 90.0)
LONGITUDE_RANGE_DEG = (-180.0, 180.0)
ALTITUDE_RANGE_M = (-500.0, 10_000.0)
"""Altitude above mean sea level, m: the Dead Sea shore is at -430 m, Everest at 8849 m."""
MAX_FLIGHT_S = MAX_DURATION_S
"""The longest flight one log is taken to hold, s: a day, the longest mission there is."""
UTC_RANGE_S = (315964800.0, 4102444800.0)
"""1980-01-06 (the GPS epoch) to 2100-01-01, as Unix seconds."""


def geodetic_ok(
    latitude_deg: np.ndarray, longitude_deg: np.ndarray, altitude_m: np.ndarray
) -> np.ndarray:
    """Where a position is physical: finite and within the ranges of the module docstring."""
    with np.errstate(invalid="ignore"):
        return (
            _within(latitude_deg, LATITUDE_RANGE_DEG)
            & _within(longitude_deg, LONGITUDE_RANGE_DEG)
            & _within(altitude_m, ALTITUDE_RANGE_M)
        )


def flight_window_s(boot_s: np.ndarray) -> tuple[float, float]:
    """The boot times (s) one flight's records can have, from the records' own times (see the
    module docstring); an empty window (nan, nan) when no time is finite."""
    t = np.asarray(boot_s, dtype=float)
    t = t[np.isfinite(t) & (t >= 0.0)]
    if len(t) == 0:
        return math.nan, math.nan
    middle = float(np.median(t))
    return max(0.0, middle - 0.5 * MAX_FLIGHT_S), middle + 0.5 * MAX_FLIGHT_S


def in_window(boot_s: np.ndarray | float, window: tuple[float, float]) -> np.ndarray:
    """Where ``boot_s`` lies in ``window`` (both ends included; NaN never does)."""
    with np.errstate(invalid="ignore"):
        return _within(np.asarray(boot_s, dtype=float), window)


def utc_ok(unix_s: np.ndarray) -> np.ndarray:
    """Where a UTC time (Unix s) is one a GPS receiver can give (see ``UTC_RANGE_S``)."""
    with np.errstate(invalid="ignore"):
        return _within(np.asarray(unix_s, dtype=float), UTC_RANGE_S)


def _within(values: np.ndarray, bounds: tuple[float, float]) -> np.ndarray:
    return np.asarray((values >= bounds[0]) & (values <= bounds[1]))
