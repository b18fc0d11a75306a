"""Local planar frame <-> WGS-84, checked against a rigorous ECEF/ENU conversion written here
from the textbook formulas (geodetic -> ECEF, ENU rotation at the origin)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sat_replay.log.geodesy import (
    WGS84_A_M,
    WGS84_E2,
    LocalTangentPlane,
    bearing_from_heading,
    fix_from_state,
    heading_from_bearing,
    local_radii_m,
)
from sat_replay.types import GeoOrigin, UavState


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


def rigorous_enu(origin: GeoOrigin, lat_deg: float, lon_deg: float, h_m: float) -> np.ndarray:
    lat0, lon0 = math.radians(origin.latitude_deg), math.radians(origin.longitude_deg)
    rotation = np.array(
        [
            [-math.sin(lon0), math.cos(lon0), 0.0],
            [-math.sin(lat0) * math.cos(lon0), -math.sin(lat0) * math.sin(lon0), math.cos(lat0)],
            [math.cos(lat0) * math.cos(lon0), math.cos(lat0) * math.sin(lon0), math.sin(lat0)],
        ]
    )
    d = ecef(lat_deg, lon_deg, h_m) - ecef(
        origin.latitude_deg, origin.longitude_deg, origin.altitude_m
    )
    return rotation @ d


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


origins = st.builds(
    GeoOrigin,
    st.floats(-80.0, 80.0),
    st.floats(-180.0, 180.0),
    st.floats(-100.0, 5000.0),
)
offsets = st.floats(-5000.0, 5000.0)


@settings(max_examples=300, deadline=None)
@given(origins, offsets, offsets, st.floats(-100.0, 100.0))
def test_local_to_geodetic_and_back_is_the_identity(
    origin: GeoOrigin, x_m: float, y_m: float, z_m: float
) -> None:
    plane = LocalTangentPlane(origin)
    lat, lon, alt = plane.to_geodetic(x_m, y_m, z_m)
    assert -180.0 <= lon < 180.0
    back = plane.to_local(lat, lon, alt)
    assert back == pytest.approx((x_m, y_m, z_m), abs=1e-6)


@settings(max_examples=300, deadline=None)
@given(origins, offsets, offsets)
def test_agrees_with_rigorous_enu_within_the_stated_bound(
    origin: GeoOrigin, x_m: float, y_m: float
) -> None:
    """Horizontal difference to a true ENU position <= d² (|tan φ0| + 1) / N + 1 mm: the module
    docstring's d² tan φ0 / (2N) term plus margin for the along-track terms of order d²/N."""
    plane = LocalTangentPlane(origin)
    lat, lon, alt = plane.to_geodetic(x_m, y_m)
    enu = rigorous_enu(origin, lat, lon, alt)
    d = math.hypot(x_m, y_m)
    _, n_m = local_radii_m(origin.latitude_deg)
    bound = d * d * (abs(math.tan(math.radians(origin.latitude_deg))) + 1.0) / n_m + 1e-3
    assert math.hypot(enu[0] - x_m, enu[1] - y_m) <= bound


def test_two_km_error_at_trondheim_is_below_a_metre() -> None:
    origin = GeoOrigin(63.43, 10.39, 0.0)
    plane = LocalTangentPlane(origin)
    worst = 0.0
    for angle in np.linspace(0, 2 * math.pi, 73):
        x, y = 2000 * math.cos(angle), 2000 * math.sin(angle)
        enu = rigorous_enu(origin, *plane.to_geodetic(x, y))
        worst = max(worst, math.hypot(enu[0] - x, enu[1] - y))
    assert 0.1 < worst < 1.0  # the docstring's "about 0.6 m"


def test_longitude_wraps_across_the_antimeridian() -> None:
    plane = LocalTangentPlane(GeoOrigin(0.0, 179.99, 0.0))
    lat, lon, _ = plane.to_geodetic(5000.0, 0.0)
    assert -180.0 <= lon < -179.9
    assert plane.to_local(lat, lon)[0] == pytest.approx(5000.0, abs=1e-6)


@pytest.mark.parametrize("lat_deg", [89.5, -90.0, math.nan])
def test_origins_near_the_poles_are_refused(lat_deg: float) -> None:
    with pytest.raises(ValueError, match="latitude"):
        LocalTangentPlane(GeoOrigin(lat_deg, 0.0))


@pytest.mark.parametrize(
    ("heading_rad", "bearing_rad"),
    [(0.0, math.pi / 2), (math.pi / 2, 0.0), (math.pi, 3 * math.pi / 2), (-math.pi / 2, math.pi)],
    ids=["east", "north", "west", "south"],
)
def test_headings_turn_into_bearings(heading_rad: float, bearing_rad: float) -> None:
    assert bearing_from_heading(heading_rad) == pytest.approx(bearing_rad)
    assert heading_from_bearing(bearing_rad) == pytest.approx(
        math.remainder(heading_rad, 2 * math.pi)
    )


@settings(max_examples=300, deadline=None)
@given(st.floats(-50.0, 50.0))
def test_bearing_and_heading_are_inverse(heading_rad: float) -> None:
    bearing = bearing_from_heading(heading_rad)
    assert 0.0 <= bearing < 2 * math.pi
    back = heading_from_bearing(bearing)
    assert -math.pi < back <= math.pi
    assert math.cos(back) == pytest.approx(math.cos(heading_rad), abs=1e-9)
    assert math.sin(back) == pytest.approx(math.sin(heading_rad), abs=1e-9)


def test_fix_of_a_state_points_its_velocity_along_its_bearing() -> None:
    plane = LocalTangentPlane(GeoOrigin(63.43, 10.39, 50.0))
    state = UavState(2, 4.0, 300.0, -200.0, math.radians(30.0), 22.0)
    fix = fix_from_state(state, plane)
    assert (fix.uav_id, fix.t_s, fix.altitude_m) == (2, 4.0, 50.0)
    assert fix.bearing_rad == pytest.approx(math.radians(60.0))
    # the velocity is speed along the bearing (clockwise from north)
    assert fix.velocity_east_mps == pytest.approx(22.0 * math.sin(fix.bearing_rad))
    assert fix.velocity_north_mps == pytest.approx(22.0 * math.cos(fix.bearing_rad))
    assert plane.to_local(fix.latitude_deg, fix.longitude_deg)[:2] == pytest.approx((300.0, -200.0))
