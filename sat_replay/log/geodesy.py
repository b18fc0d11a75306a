"""Local planar frame <-> WGS-84 geodetic coordinates, without pyproj.

The mission's local frame (x east, y north, metres) sits on the tangent plane at the mission's
:class:`~sat_replay.types.GeoOrigin`. Positions are converted with the ellipsoid's local radii
of curvature at the origin (an equirectangular projection about the origin):

    M = a (1 - e²) / (1 - e² sin²φ0)^(3/2)      meridian radius of curvature
    N = a / sqrt(1 - e² sin²φ0)                 prime-vertical radius of curvature
    φ = φ0 + y / (M + h0),   λ = λ0 + x / ((N + h0) cos φ0),   h = h0 + z

inverted (to rounding) by the same two scale factors, which a log needs: x, y -> fix -> x, y
gives back x, y. Against a rigorous ENU conversion (through ECEF) the difference grows as about
d² tan(φ0) / (2 N) for a point d metres from the origin: 0.7 m at 2 km at 63° N (see
tests/test_log_geodesy.py), below the 1-3 m error of a plain GNSS fix over mission areas a few
km across; for larger areas use a proper projection at the importer.
Headings: the project measures them counter-clockwise from east; geodetic bearings (Foxglove's
``LocationFix.heading``) clockwise from north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sat_replay.types import GeoOrigin, UavState

WGS84_A_M = 6378137.0
"""WGS-84 semi-major axis, m."""
WGS84_F = 1.0 / 298.257223563
"""WGS-84 flattening."""
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""First eccentricity squared."""

_TAU = 2.0 * math.pi


def local_radii_m(latitude_deg: float) -> tuple[float, float]:
    """(M, N): the meridian and prime-vertical radii of curvature (m) at a latitude."""
    s = math.sin(math.radians(latitude_deg))
    w2 = 1.0 - WGS84_E2 * s * s
    n_m = WGS84_A_M / math.sqrt(w2)
    m_m = WGS84_A_M * (1.0 - WGS84_E2) / (w2 * math.sqrt(w2))
    return m_m, n_m


class LocalTangentPlane:
    """The local planar frame (x east, y north, z up; metres) about a geodetic origin.

    Raises ValueError for an origin within 1° of a pole (the east scale 1/cos φ0 diverges there)
    or a non-finite one.
    """

    __slots__ = ("_deg_per_m_east", "_deg_per_m_north", "origin")

    def __init__(self, origin: GeoOrigin) -> None:
        lat, lon = origin.latitude_deg, origin.longitude_deg
        if not (math.isfinite(lat) and -89.0 <= lat <= 89.0):
            raise ValueError(f"origin latitude_deg must be within [-89, 89], got {lat!r}")
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
            raise ValueError(f"origin longitude_deg must be within [-180, 180], got {lon!r}")
        if not math.isfinite(origin.altitude_m):
            raise ValueError(f"origin altitude_m must be finite, got {origin.altitude_m!r}")
        self.origin = origin
        m_m, n_m = local_radii_m(lat)
        h0 = origin.altitude_m
        # degrees of latitude (longitude) per metre north (east) at the origin
        self._deg_per_m_north = math.degrees(1.0 / (m_m + h0))
        self._deg_per_m_east = math.degrees(1.0 / ((n_m + h0) * math.cos(math.radians(lat))))

    def to_geodetic(self, x_m: float, y_m: float, z_m: float = 0.0) -> tuple[float, float, float]:
        """(latitude_deg, longitude_deg, altitude_m) of a local point; longitude in [-180, 180)."""
        o = self.origin
        lat = o.latitude_deg + y_m * self._deg_per_m_north
        lon = o.longitude_deg + x_m * self._deg_per_m_east
        if not -180.0 <= lon < 180.0:
            lon = (lon + 180.0) % 360.0 - 180.0
        return lat, lon, o.altitude_m + z_m

    def to_local(
        self, latitude_deg: float, longitude_deg: float, altitude_m: float | None = None
    ) -> tuple[float, float, float]:
        """(x_m, y_m, z_m) of a geodetic point; z is 0 when no altitude is given."""
        o = self.origin
        dlon = (longitude_deg - o.longitude_deg + 180.0) % 360.0 - 180.0
        x_m = dlon / self._deg_per_m_east
        y_m = (latitude_deg - o.latitude_deg) / self._deg_per_m_north
        z_m = 0.0 if altitude_m is None else altitude_m - o.altitude_m
        return x_m, y_m, z_m


def bearing_from_heading(heading_rad: float) -> float:
    """Bearing (clockwise from north, in [0, 2π)) of a heading (counter-clockwise from east)."""
    bearing = (0.5 * math.pi - heading_rad) % _TAU
    return 0.0 if bearing == _TAU else bearing  # % can round up to 2π for tiny negatives


def heading_from_bearing(bearing_rad: float) -> float:
    """Heading (counter-clockwise from east, in (-π, π]) of a bearing (clockwise from north)."""
    heading = (0.5 * math.pi - bearing_rad) % _TAU
    return heading - _TAU if heading > math.pi else heading


@dataclass(frozen=True)
class GeoFix:
    """A UAV's geodetic position fix as logged on ``/uav/<id>/fix`` (foxglove.LocationFix).

    WGS-84 degrees and metres; ``bearing_rad`` clockwise from north; the velocity is east and
    north in m/s. Derived from the UAV's :class:`~sat_replay.types.UavState` when written.
    """

    uav_id: int
    t_s: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    bearing_rad: float
    velocity_east_mps: float
    velocity_north_mps: float


def fix_from_state(state: UavState, plane: LocalTangentPlane) -> GeoFix:
    """The geodetic fix of a UAV state (the UAV flies at the origin's altitude)."""
    lat, lon, alt = plane.to_geodetic(state.x_m, state.y_m)
    heading = state.heading_rad
    east, north = velocity_en(state.speed_mps, heading)
    return GeoFix(
        state.uav_id, state.t_s, lat, lon, alt, bearing_from_heading(heading), east, north
    )


def velocity_en(speed_mps: float, heading_rad: float) -> tuple[float, float]:
    """(east, north) velocity, m/s; NaN for a heading that is not finite."""
    if not math.isfinite(heading_rad):
        return math.nan, math.nan
    return speed_mps * math.cos(heading_rad), speed_mps * math.sin(heading_rad)
