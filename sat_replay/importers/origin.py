"""The importer's ``--origin`` option: ``LAT,LON[,ALT]`` -> the mission's GeoOrigin."""

from __future__ import annotations

import math

from sat_replay.importers.errors import ImportOptionError
from sat_replay.importers.plausible import ALTITUDE_RANGE_M
from sat_replay.types import GeoOrigin


def parse_origin(text: str) -> GeoOrigin:
    """``LAT,LON`` or ``LAT,LON,ALT`` (degrees, degrees, metres above mean sea level) ->
    GeoOrigin. The latitude stops 1° short of the poles (where the local projection does), the
    altitude is within :data:`~sat_replay.importers.plausible.ALTITUDE_RANGE_M`.

    Raises ImportOptionError naming ``--origin``.
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise ImportOptionError("--origin", f"expected LAT,LON[,ALT] in degrees, got {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ImportOptionError("--origin", f"not numbers: {text!r}") from None
    lat, lon = values[0], values[1]
    alt = values[2] if len(values) == 3 else 0.0
    if not all(math.isfinite(v) for v in values):
        raise ImportOptionError("--origin", f"values must be finite, got {text!r}")
    if not -89.0 <= lat <= 89.0:
        raise ImportOptionError("--origin", f"latitude must be within [-89, 89], got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise ImportOptionError("--origin", f"longitude must be within [-180, 180], got {lon}")
    low_m, high_m = ALTITUDE_RANGE_M
    if not low_m <= alt <= high_m:
        raise ImportOptionError(
            "--origin", f"altitude must be within [{low_m:g}, {high_m:g}] m, got {alt:g}"
        )
    return GeoOrigin(lat, lon, alt)
