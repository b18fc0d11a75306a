"""The mission's local planar frame (x east, y north, metres) <-> WGS-84 geodetic coordinates.

The local frame is the transverse Mercator centred on the mission's
:class:`~sat_replay.types.GeoOrigin` (``+proj=tmerc`` with the origin as lat_0/lon_0, scale 1,
no false easting or northing; PROJ's exact Poder/Engsager series), computed by pyproj. Every
conversion goes through it: the simulator's ``/uav/<id>/fix`` view, the importers, the Rerun
views. Why a transverse Mercator: distances between points are what a mission measures (FOV
radius, UAV-to-target distance), and it keeps them to within x² / (2 R²) (2e-8 relative 1.3 km
east of the origin) at any latitude, and it is conformal, so headings keep their meaning; a plane
scaled by the radii of curvature at the origin errs by up to tan(φ0) d / R (8e-4 relative 1 km
north of the origin at Ny-Ålesund's 78.9° N). Heights are not projected: the frame is the
ellipsoid's surface (a UAV 100 m up sees its distances 1.6e-5 relative too short).

Grid north is not true north away from the central meridian: γ, the grid bearing (clockwise from
grid north) of true north at a point, is -atan(tan(λ - λ0) sin φ) (the sphere's closed form; the
ellipsoid's terms add e'² cos²φ Δλ³ sin φ, below 1e-10 rad within 10 km of the origin). A true
bearing β is the grid bearing β + γ, so a heading (counter-clockwise from grid east) is
π/2 - (β + γ).

The two pyproj transformers of an origin are built once per process and shared (building one
parses the CRS: about a millisecond); a conversion of one point then costs a few microseconds.
"""

from __future__ import annotations

import functools
import math
from typing import TypeVar

import numpy as np
from pyproj import CRS, Transformer

from sat_replay.angles import heading_from_bearing
from sat_replay.types import GeoOrigin

WGS84_A_M = 6378137.0
"""WGS-84 semi-major axis, m."""
WGS84_F = 1.0 / 298.257223563
"""WGS-84 flattening."""
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""First eccentricity squared."""

Coordinate = TypeVar("Coordinate", float, np.ndarray)
"""A float (one point) or an array of them (one value a point)."""


class LocalProjection:
    """The local transverse Mercator about ``origin`` (x east, y north, metres).

    Floats in, floats out (one point); arrays in, arrays out. Raises ValueError for an origin
    within 1° of a pole or with a value that is not finite.
    """

    __slots__ = ("_forward", "_inverse", "_lon0_rad", "origin", "proj4")

    def __init__(self, origin: GeoOrigin) -> None:
        lat, lon = origin.latitude_deg, origin.longitude_deg
        if not (math.isfinite(lat) and -89.0 <= lat <= 89.0):
            raise ValueError(f"origin latitude_deg must be within [-89, 89], got {lat!r}")
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
            raise ValueError(f"origin longitude_deg must be within [-180, 180], got {lon!r}")
        if not math.isfinite(origin.altitude_m):
            raise ValueError(f"origin altitude_m must be finite, got {origin.altitude_m!r}")
        self.origin = origin
        self.proj4 = _proj4(lat, lon)
        self._forward, self._inverse = _transformers(self.proj4)
        self._lon0_rad = math.radians(lon)

    def to_local(
        self, latitude_deg: Coordinate, longitude_deg: Coordinate
    ) -> tuple[Coordinate, Coordinate]:
        """(x_m, y_m) of geodetic points (degrees)."""
        return self._forward.transform(longitude_deg, latitude_deg)

    def to_geodetic(self, x_m: Coordinate, y_m: Coordinate) -> tuple[Coordinate, Coordinate]:
        """(latitude_deg, longitude_deg) of local points; longitudes in [-180, 180]."""
        longitude_deg, latitude_deg = self._inverse.transform(x_m, y_m)
        return latitude_deg, longitude_deg

    def grid_convergence_rad(
        self, latitude_deg: Coordinate, longitude_deg: Coordinate
    ) -> Coordinate:
        """γ: the grid bearing (clockwise from grid north) of true north at geodetic points."""
        if isinstance(latitude_deg, float) and isinstance(longitude_deg, float):
            # math for one point (the writer's per-fix path), the same formula as below
            if not (math.isfinite(latitude_deg) and math.isfinite(longitude_deg)):
                return math.nan  # a point pyproj could not project back (inf)
            dlon = math.radians(longitude_deg) - self._lon0_rad
            return -math.atan(math.tan(dlon) * math.sin(math.radians(latitude_deg)))
        dlon = np.radians(longitude_deg) - self._lon0_rad
        return -np.arctan(np.tan(dlon) * np.sin(np.radians(latitude_deg)))

    def heading_from_bearing(
        self, bearing_rad: np.ndarray, latitude_deg: np.ndarray, longitude_deg: np.ndarray
    ) -> np.ndarray:
        """The headings (rad, counter-clockwise from grid east, in (-π, π]) of true bearings
        (rad, clockwise from true north) at geodetic points."""
        gamma = self.grid_convergence_rad(
            np.asarray(latitude_deg, dtype=float), np.asarray(longitude_deg, dtype=float)
        )
        return heading_from_bearing(np.asarray(bearing_rad, dtype=float) + gamma)


def local_radii_m(latitude_deg: float) -> tuple[float, float]:
    """(M, N): the meridian and prime-vertical radii of curvature (m) at a latitude: metres per
    radian of latitude, and N cos φ metres per radian of longitude, for short distances."""
    s = math.sin(math.radians(latitude_deg))
    w2 = 1.0 - WGS84_E2 * s * s
    n_m = WGS84_A_M / math.sqrt(w2)
    m_m = WGS84_A_M * (1.0 - WGS84_E2) / (w2 * math.sqrt(w2))
    return m_m, n_m


def _proj4(latitude_deg: float, longitude_deg: float) -> str:
    return (
        f"+proj=tmerc +lat_0={latitude_deg!r} +lon_0={longitude_deg!r} +k=1 +x_0=0 +y_0=0 "
        "+ellps=WGS84 +units=m +no_defs"
    )


@functools.lru_cache(maxsize=64)
def _transformers(proj4: str) -> tuple[Transformer, Transformer]:
    """(geodetic -> local, local -> geodetic), longitude first, for one origin."""
    crs = CRS.from_proj4(proj4)
    forward = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    inverse = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    return forward, inverse
