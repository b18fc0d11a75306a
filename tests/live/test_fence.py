"""The operating area: fence files, containment, and the check of a plan (waypoints, path and
loiter circles inside, altitude above the minimum)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.live.fence import Fence, FenceError, load_fence, read_fence_file
from sat_replay.types import GeoOrigin, UavPlan, Waypoint

PROJECTION = LocalProjection(GeoOrigin(63.43, 10.39))
SQUARE = Fence("the square", ((0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0), (0.0, 1000.0)))


def test_polygon_and_circle_containment() -> None:
    points = np.array([[500.0, 500.0], [-1.0, 500.0], [999.0, 1.0], [500.0, 1000.5]])
    assert SQUARE.contains(points).tolist() == [True, False, True, False]
    both = Fence("both", SQUARE.polygon_m, (0.0, 0.0), 800.0)
    assert both.contains(points).tolist() == [True, False, False, False]
    assert both.bounds_m() == (0.0, 0.0, 800.0, 800.0)


def test_a_plan_is_checked_with_its_path_and_loiter_circles() -> None:
    inside = UavPlan(1, (Waypoint(500.0, 500.0, 30.0),), ((100.0, 100.0), (500.0, 500.0)))
    assert SQUARE.check(inside, loiter_radius_m=120.0, alt_m=100.0) == ""
    assert "loiter circle of waypoint 0" in SQUARE.check(inside, 600.0, 100.0)
    path_out = UavPlan(1, (Waypoint(500.0, 500.0),), ((500.0, 500.0), (500.0, 1500.0)))
    assert "the path reaches (500, 1500) m" in SQUARE.check(path_out, 10.0, 100.0)
    low = Fence("low", SQUARE.polygon_m, min_alt_m=50.0)
    assert "below the minimum 50 m" in low.check(inside, 10.0, 40.0)


def test_fence_files_text_and_geojson(tmp_path: Path) -> None:
    text = tmp_path / "fence.txt"
    text.write_text("# field\n63.43, 10.39\n63.44 10.39\n63.44;10.40\n63.43,10.40\n63.43,10.39\n")
    assert len(read_fence_file(text)) == 4
    geo = tmp_path / "fence.geojson"
    ring = [[10.39, 63.43], [10.40, 63.43], [10.40, 63.44], [10.39, 63.43]]
    geo.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]}}
                ],
            }
        )
    )
    assert read_fence_file(geo) == [(63.43, 10.39), (63.43, 10.40), (63.44, 10.40)]
    fence = load_fence(geo, 300.0, (0.0, 0.0), PROJECTION, 30.0)
    assert fence is not None and fence.min_alt_m == 30.0
    assert "fence.geojson" in fence.description and "300 m of home" in fence.description
    assert load_fence(None, None, (0.0, 0.0), PROJECTION) is None


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("63.4,10.3\n63.5,10.3\n", "needs 3 vertices"),
        ("63.4,10.3\nhere\n63.5,10.4\n", "line 2 is not LAT,LON"),
        ("95,10\n63,10\n63,11\n", "is not a latitude, longitude"),
        ('{"type": "Point", "coordinates": [10, 63]}', "no GeoJSON Polygon"),
        ('{"type": "Polygon", "coordinates": [[["a", "b"]]]}', "not [lon, lat] pairs"),
        ("{nope", "not valid JSON"),
    ],
    ids=["two-vertices", "not-numbers", "latitude", "no-polygon", "bad-pairs", "bad-json"],
)
def test_bad_fence_files_are_one_line_errors(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "fence.txt"
    path.write_text(content)
    with pytest.raises(FenceError, match=message.replace("[", r"\[").replace("]", r"\]")):
        read_fence_file(path)


def test_bad_radius_and_altitude() -> None:
    with pytest.raises(FenceError, match="--fence-radius"):
        load_fence(None, -5.0, (0.0, 0.0), PROJECTION)
    with pytest.raises(FenceError, match="--min-alt"):
        load_fence(None, 100.0, (0.0, 0.0), PROJECTION, -1.0)
    with pytest.raises(FenceError, match="cannot read"):
        load_fence(Path("/nonexistent/fence.txt"), None, (0.0, 0.0), PROJECTION)
