"""The geodetic fix of a UAV, the domain type of ``/uav/<id>/fix`` (foxglove.LocationFix).

A simulated log derives it from the UAV's planar state through the mission's
:class:`~sat_replay.geodesy.LocalProjection`; an importer writes the autopilot's own fixes.
Each fix carries its UAV's colour (``LocationFix.color``), the one the views draw it in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sat_replay.angles import bearing_from_heading
from sat_replay.types import UavState

if TYPE_CHECKING:  # pyproj: reading a log needs no projection
    from sat_replay.geodesy import LocalProjection

UAV_COLOURS: tuple[tuple[int, int, int], ...] = (
    (255, 255, 255),
    (0, 230, 255),
    (255, 0, 200),
    (160, 255, 60),
)
"""Each UAV's colour (8-bit RGB), by id modulo their number: in the log's fixes and in the
views."""


def fix_colour(uav_id: int) -> tuple[float, float, float, float]:
    """The colour a UAV's fixes carry: RGBA in [0, 1], opaque."""
    r, g, b = UAV_COLOURS[uav_id % len(UAV_COLOURS)]
    return (r / 255, g / 255, b / 255, 1.0)


@dataclass(frozen=True)
class GeoFix:
    """A UAV's geodetic position fix as logged on ``/uav/<id>/fix`` (foxglove.LocationFix).

    WGS-84 degrees and metres; ``bearing_rad`` clockwise from true north; the velocity is true
    east and north in m/s.
    """

    uav_id: int
    t_s: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    bearing_rad: float
    velocity_east_mps: float
    velocity_north_mps: float


def fix_fields(
    state: UavState, projection: LocalProjection
) -> tuple[float, float, float, float, float, float]:
    """(latitude_deg, longitude_deg, altitude_m, bearing_rad, velocity_east_mps,
    velocity_north_mps) of a UAV state: the fields of its :class:`GeoFix` after ``uav_id`` and
    ``t_s``. The UAV flies at the origin's altitude; its grid heading turns by the grid
    convergence γ into a true direction (see :mod:`sat_replay.geodesy`)."""
    latitude_deg, longitude_deg = projection.to_geodetic(state.x_m, state.y_m)
    heading = state.heading_rad + projection.grid_convergence_rad(latitude_deg, longitude_deg)
    east, north = velocity_en(state.speed_mps, heading)
    return (
        latitude_deg,
        longitude_deg,
        projection.origin.altitude_m,
        bearing_from_heading(heading),
        east,
        north,
    )


def fix_from_state(state: UavState, projection: LocalProjection) -> GeoFix:
    """The geodetic fix of a UAV state (what the writer logs beside the state)."""
    return GeoFix(state.uav_id, state.t_s, *fix_fields(state, projection))


def velocity_en(speed_mps: float, heading_rad: float) -> tuple[float, float]:
    """(east, north) velocity, m/s, of a heading counter-clockwise from east; NaN for a heading
    that is not finite."""
    if not math.isfinite(heading_rad):
        return math.nan, math.nan
    return speed_mps * math.cos(heading_rad), speed_mps * math.sin(heading_rad)
