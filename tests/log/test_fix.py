"""The geodetic fix of a UAV state: position through the local projection, true bearing and
velocity through the grid convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from sat_replay.geodesy import LocalProjection
from sat_replay.log.fix import fix_from_state
from sat_replay.types import GeoOrigin, UavState

GEOD = Geod(ellps="WGS84")


def test_fix_of_a_state_points_its_velocity_along_its_bearing() -> None:
    projection = LocalProjection(GeoOrigin(63.43, 10.39, 50.0))
    state = UavState(2, 4.0, 300.0, -200.0, math.radians(30.0), 22.0)
    fix = fix_from_state(state, projection)
    assert (fix.uav_id, fix.t_s, fix.altitude_m) == (2, 4.0, 50.0)
    assert fix.bearing_rad == pytest.approx(math.radians(60.0), abs=1e-3)
    assert fix.velocity_east_mps == pytest.approx(22.0 * math.sin(fix.bearing_rad))
    assert fix.velocity_north_mps == pytest.approx(22.0 * math.cos(fix.bearing_rad))
    back = projection.to_local(fix.latitude_deg, fix.longitude_deg)
    assert back == pytest.approx((300.0, -200.0), abs=1e-6)


@pytest.mark.parametrize("heading_deg", [-170.0, -45.0, 0.0, 90.0, 135.0])
def test_bearing_is_the_geodesic_azimuth_of_a_step_along_the_heading(heading_deg: float) -> None:
    """Far east of the central meridian at Ny-Ålesund (γ about 0.3°): the fix's bearing is the
    true azimuth of a 1 m step along the grid heading, not the grid bearing."""
    projection = LocalProjection(GeoOrigin(78.92, 11.90))
    heading = math.radians(heading_deg)
    state = UavState(0, 0.0, 6000.0, 3000.0, heading, 20.0)
    fix = fix_from_state(state, projection)
    lat1, lon1 = projection.to_geodetic(6000.0 + math.cos(heading), 3000.0 + math.sin(heading))
    azimuth, _, _ = GEOD.inv(fix.longitude_deg, fix.latitude_deg, lon1, lat1)
    assert math.remainder(fix.bearing_rad - math.radians(azimuth), math.tau) == pytest.approx(
        0.0, abs=2e-6
    )
    grid_bearing = math.radians(90.0 - heading_deg)
    assert abs(math.remainder(fix.bearing_rad - grid_bearing, math.tau)) > 4e-3


def test_a_heading_that_is_not_finite_gives_no_direction() -> None:
    projection = LocalProjection(GeoOrigin(63.43, 10.39))
    fix = fix_from_state(UavState(0, 0.0, 10.0, 20.0, math.nan, 22.0), projection)
    assert np.isnan([fix.bearing_rad, fix.velocity_east_mps, fix.velocity_north_mps]).all()
    assert math.isfinite(fix.latitude_deg) and math.isfinite(fix.longitude_deg)
