"""The local frame <-> WGS-84: against pyproj directly (an independently built transverse
Mercator), against the ellipsoid's geodesics (pyproj.Geod) and PROJ's meridian convergence, and
the local radii of curvature against ECEF arc lengths written here from the textbook formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod, Proj

from sat_replay.angles import wrap_pi
from sat_replay.geodesy import WGS84_A_M, WGS84_E2, LocalProjection, local_radii_m
from sat_replay.types import GeoOrigin

GEOD = Geod(ellps="WGS84")
R_M = 6.371e6
"""A mean Earth radius, for the stated bounds."""


def ecef(lat_deg: float, lon_deg: float, h_m: float) -> np.ndarray:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    n = WGS84_A_M / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
    return np.array(
        [
            (n + h_m) * math.cos(lat) * math.cos(lon),
            (n + h_m) * math.cos(lat) * math.sin(lon),
            (n * (1 - WGS84_E2) + h_m) * math.sin(lat),
        ]
    )


def reference(origin: GeoOrigin) -> Proj:
    """The same transverse Mercator built by hand, through pyproj.Proj's keywords."""
    return Proj(
        proj="tmerc",
        lat_0=origin.latitude_deg,
        lon_0=origin.longitude_deg,
        k=1.0,
        x_0=0.0,
        y_0=0.0,
        ellps="WGS84",
        units="m",
    )


origins = st.builds(
    GeoOrigin,
    st.floats(-80.0, 80.0),
    st.floats(-180.0, 180.0),
    st.floats(-100.0, 5000.0),
)
offsets = st.floats(-10_000.0, 10_000.0)


@settings(max_examples=300, deadline=None)
@given(origins, offsets, offsets)
def test_agrees_with_pyproj_directly_and_round_trips(
    origin: GeoOrigin, x_m: float, y_m: float
) -> None:
    """Within 10 km of the origin: the geodetic point is pyproj's to well below a millimetre, and
    local -> geodetic -> local gives back x, y to below a micrometre."""
    projection = LocalProjection(origin)
    lat, lon = projection.to_geodetic(x_m, y_m)
    assert isinstance(lat, float) and isinstance(lon, float)
    assert -180.0 <= lon <= 180.0
    ref_x, ref_y = reference(origin)(lon, lat)
    assert math.hypot(ref_x - x_m, ref_y - y_m) < 1e-4
    back_x, back_y = projection.to_local(lat, lon)
    assert math.hypot(back_x - x_m, back_y - y_m) < 1e-6


@pytest.mark.parametrize("lat0", [-35.36, 0.5, 51.64, 63.43, 78.92])
def test_distances_are_the_geodesics_within_the_stated_bound(lat0: float) -> None:
    """Distances between points up to 10 km from the origin are the ellipsoid's geodesics to
    within the transverse Mercator's scale error x² / (2 R²) (module docstring)."""
    rng = np.random.default_rng(int(lat0 * 100) % 1000)
    projection = LocalProjection(GeoOrigin(lat0, 10.0))
    lons, lats, _ = GEOD.fwd(
        np.full(300, 10.0), np.full(300, lat0), rng.uniform(0, 360, 300), rng.uniform(0, 1e4, 300)
    )
    x, y = projection.to_local(lats, lons)
    _, _, d = GEOD.inv(lons[:-1], lats[:-1], lons[1:], lats[1:])
    scale_error = np.maximum(x[:-1] ** 2, x[1:] ** 2) / (2 * R_M**2)
    assert np.all(np.abs(np.hypot(np.diff(x), np.diff(y)) - d) <= d * scale_error * 1.01 + 1e-6)
    lat_back, lon_back = projection.to_geodetic(x, y)
    assert np.allclose(lat_back, lats, atol=1e-10) and np.allclose(lon_back, lons, atol=1e-10)


def test_one_point_and_arrays_give_the_same_bits() -> None:
    projection = LocalProjection(GeoOrigin(63.43, 10.39, 12.0))
    xs, ys = np.linspace(-9000.0, 9000.0, 37), np.linspace(4000.0, -7000.0, 37)
    lats, lons = projection.to_geodetic(xs, ys)
    gammas = projection.grid_convergence_rad(lats, lons)
    for x, y, lat, lon, gamma in zip(xs, ys, lats, lons, gammas, strict=True):
        assert projection.to_geodetic(float(x), float(y)) == (lat, lon)
        assert projection.grid_convergence_rad(float(lat), float(lon)) == pytest.approx(
            gamma, abs=1e-15
        )


def test_headings_follow_geodesic_bearings_in_the_grid() -> None:
    """A true bearing b at a point -> the grid direction of a 1 m step along b; the convergence
    is PROJ's meridian convergence with the opposite sign."""
    rng = np.random.default_rng(1)
    projection = LocalProjection(GeoOrigin(78.92, 11.90))
    lons, lats, _ = GEOD.fwd(
        np.full(50, 11.90), np.full(50, 78.92), rng.uniform(0, 360, 50), rng.uniform(0, 1e4, 50)
    )
    bearing = rng.uniform(0, 2 * math.pi, 50)
    lon1, lat1, _ = GEOD.fwd(lons, lats, np.degrees(bearing), np.ones(50))
    x0, y0 = projection.to_local(lats, lons)
    x1, y1 = projection.to_local(lat1, lon1)
    expected = np.arctan2(y1 - y0, x1 - x0)
    got = projection.heading_from_bearing(bearing, lats, lons)
    assert np.allclose(wrap_pi(got - expected), 0.0, atol=2e-6)
    factors = Proj(projection.proj4).get_factors(lons, lats)
    gamma = projection.grid_convergence_rad(lats, lons)
    assert np.allclose(gamma, -np.radians(factors.meridian_convergence), atol=1e-9)
    assert np.max(np.abs(gamma)) > 1e-3  # far enough from the central meridian to matter


def test_longitude_wraps_across_the_antimeridian() -> None:
    projection = LocalProjection(GeoOrigin(0.0, 179.99, 0.0))
    lat, lon = projection.to_geodetic(5000.0, 0.0)
    assert -180.0 <= lon < -179.9
    assert projection.to_local(lat, lon)[0] == pytest.approx(5000.0, abs=1e-6)


@pytest.mark.parametrize(
    "origin",
    [GeoOrigin(89.5, 0.0), GeoOrigin(-90.0, 0.0), GeoOrigin(math.nan, 0.0)],
    ids=["north", "south", "nan"],
)
def test_origins_near_the_poles_are_refused(origin: GeoOrigin) -> None:
    with pytest.raises(ValueError, match="latitude"):
        LocalProjection(origin)


@pytest.mark.parametrize(
    ("origin", "needle"),
    [(GeoOrigin(0.0, 181.0), "longitude"), (GeoOrigin(0.0, 0.0, math.inf), "altitude")],
)
def test_bad_origins_are_refused(origin: GeoOrigin, needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        LocalProjection(origin)


@pytest.mark.parametrize("lat_deg", [0.0, 30.0, 63.43, -45.0, 80.0])
def test_local_radii_are_the_ecef_arc_lengths_per_radian(lat_deg: float) -> None:
    m_m, n_m = local_radii_m(lat_deg)
    step = 1e-6  # rad
    d_lat = math.degrees(step)
    north = np.linalg.norm(ecef(lat_deg + d_lat / 2, 5.0, 0) - ecef(lat_deg - d_lat / 2, 5.0, 0))
    east = np.linalg.norm(ecef(lat_deg, 5.0 + d_lat / 2, 0) - ecef(lat_deg, 5.0 - d_lat / 2, 0))
    assert north / step == pytest.approx(m_m, rel=1e-9)
    assert east / step == pytest.approx(n_m * math.cos(math.radians(lat_deg)), rel=1e-9)


def test_radii_at_the_equator_and_pole_are_the_textbook_values() -> None:
    m_eq, n_eq = local_radii_m(0.0)
    assert n_eq == pytest.approx(6378137.0)
    assert m_eq == pytest.approx(6335439.327, abs=1e-3)  # a (1 - e²)
    m_pole, n_pole = local_radii_m(90.0)
    assert m_pole == pytest.approx(n_pole) == pytest.approx(6399593.626, abs=1e-3)  # a²/b
