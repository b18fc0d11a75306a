"""Geodetic (WGS-84) -> the mission's local planar frame (x east, y north, metres), with pyproj.

The projection is a transverse Mercator centred on the origin (``+proj=tmerc`` with the origin
as lat_0/lon_0, scale 1, no false easting or northing; PROJ's exact Poder/Engsager series).
Why this and not the log module's equirectangular :class:`~sat_replay.log.geodesy.
LocalTangentPlane`: distances between fixes are what a tracking replay measures (FOV radius,
UAV-to-target distance), and a transverse Mercator keeps them to within x^2 / (2 R^2) (2e-8
relative 1.3 km east of the origin) anywhere, and is conformal, so headings keep their meaning;
the equirectangular plane errs by up to tan(lat) * dy / R (8e-4 relative 1 km north of the
origin at Ny-Ålesund's 78.9 deg N). The importer therefore writes the geodetic fixes on
``/uav/<id>/fix`` itself, from the log (not from x, y through the log's plane), and records
``projection = tmerc`` in the mission parameters.

Headings: a true bearing beta (clockwise from true north) becomes the project's heading
(counter-clockwise from grid east) as ``heading = pi/2 - (beta + gamma)``, where gamma is the
grid bearing of true north at the point (the meridian convergence, sign as PROJ's
``meridian_convergence`` negated), computed here by projecting a point a little north.
"""

from __future__ import annotations

import math

import numpy as np
from pyproj import CRS, Transformer

from sat_replay.importers.errors import ImportOptionError
from sat_replay.types import GeoOrigin

_NORTH_STEP_DEG = 1e-6  # ~0.11 m: small enough for the convergence, large against round-off


class LocalProjection:
    """The local transverse Mercator about ``origin`` (x east, y north, metres)."""

    def __init__(self, origin: GeoOrigin) -> None:
        lat, lon = origin.latitude_deg, origin.longitude_deg
        if not (math.isfinite(lat) and -89.0 <= lat <= 89.0):
            raise ValueError(f"origin latitude must be within [-89, 89] degrees, got {lat!r}")
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
            raise ValueError(f"origin longitude must be within [-180, 180] degrees, got {lon!r}")
        self.origin = origin
        self.proj4 = (
            f"+proj=tmerc +lat_0={lat!r} +lon_0={lon!r} +k=1 +x_0=0 +y_0=0 "
            "+ellps=WGS84 +units=m +no_defs"
        )
        crs = CRS.from_proj4(self.proj4)
        self._forward = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        self._inverse = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)

    def to_local(
        self, latitude_deg: np.ndarray | float, longitude_deg: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(x_m, y_m) of geodetic points (degrees)."""
        x, y = self._forward.transform(
            np.asarray(longitude_deg, dtype=float), np.asarray(latitude_deg, dtype=float)
        )
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)

    def to_geodetic(
        self, x_m: np.ndarray | float, y_m: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(latitude_deg, longitude_deg) of local points."""
        lon, lat = self._inverse.transform(
            np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        )
        return np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)

    def grid_convergence_rad(
        self, latitude_deg: np.ndarray, longitude_deg: np.ndarray
    ) -> np.ndarray:
        """gamma: the grid bearing (clockwise from grid north) of true north at each point."""
        lat = np.asarray(latitude_deg, dtype=float)
        x0, y0 = self.to_local(lat, longitude_deg)
        x1, y1 = self.to_local(lat + _NORTH_STEP_DEG, longitude_deg)
        return np.arctan2(x1 - x0, y1 - y0)

    def heading_from_bearing(
        self, bearing_rad: np.ndarray, latitude_deg: np.ndarray, longitude_deg: np.ndarray
    ) -> np.ndarray:
        """The project's heading (rad, counter-clockwise from grid east, in (-pi, pi]) of true
        bearings (rad, clockwise from true north) at the given points."""
        gamma = self.grid_convergence_rad(latitude_deg, longitude_deg)
        heading = 0.5 * math.pi - (np.asarray(bearing_rad, dtype=float) + gamma)
        return wrap_pi(heading)


def wrap_pi(angle_rad: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    wrapped = np.mod(np.asarray(angle_rad, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def parse_origin(text: str) -> GeoOrigin:
    """``LAT,LON`` or ``LAT,LON,ALT`` (degrees, degrees, metres) -> GeoOrigin.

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
    return GeoOrigin(lat, lon, alt)
