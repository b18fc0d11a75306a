"""The operating area of a guided flight: a polygon (``--fence FILE``) and/or a circle about home
(``--fence-radius M``), and a minimum altitude (``--min-alt M``).

Guidance sends nothing of a plan that leaves the area: every waypoint, every point of the
plan's path and the loiter circle about every waypoint (the autopilot circles each loiter point
and the last waypoint) must lie inside, and the commanded altitude must be at least the minimum;
otherwise the plan is refused with an event naming the first point outside.

Fence files: GeoJSON (a Polygon, or the first Polygon of a Feature or FeatureCollection,
``[lon, lat]`` pairs), or text with one ``LAT,LON`` (or ``LAT LON``) vertex a line, degrees,
``#`` comments. The polygon is closed for you; it needs 3 vertices or more.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sat_replay.errors import SatReplayError
from sat_replay.geodesy import LocalProjection
from sat_replay.types import UavPlan

_CIRCLE_POINTS = 16
"""Points checked on each loiter circle."""
_SEPARATOR = re.compile(r"[,\s;]+")


class FenceError(SatReplayError):
    """A fence file that cannot be read, or a fence that makes no sense."""


@dataclass(frozen=True)
class Fence:
    """The area in the local frame (metres): ``polygon_m`` vertices and/or the circle
    (``centre_m``, ``radius_m``); a point must be inside both when both are given."""

    description: str
    polygon_m: tuple[tuple[float, float], ...] = ()
    centre_m: tuple[float, float] | None = None
    radius_m: float = 0.0
    min_alt_m: float = 0.0
    """Minimum commanded altitude above home, m."""

    def contains(self, xy_m: np.ndarray) -> np.ndarray:
        """Boolean mask of the (n, 2) points inside the area."""
        xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        inside = np.ones(len(xy), dtype=bool)
        if self.polygon_m:
            inside &= _in_polygon(xy, np.asarray(self.polygon_m, dtype=float))
        if self.centre_m is not None:
            d = xy - np.asarray(self.centre_m)
            inside &= np.einsum("ij,ij->i", d, d) <= self.radius_m**2
        return inside

    def bounds_m(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the area."""
        boxes = []
        if self.polygon_m:
            p = np.asarray(self.polygon_m)
            boxes.append((*p.min(axis=0), *p.max(axis=0)))
        if self.centre_m is not None:
            cx, cy = self.centre_m
            r = self.radius_m
            boxes.append((cx - r, cy - r, cx + r, cy + r))
        b = np.array(boxes, dtype=float)
        return (
            float(b[:, 0].max()),
            float(b[:, 1].max()),
            float(b[:, 2].min()),
            float(b[:, 3].min()),
        )

    def check(self, plan: UavPlan, loiter_radius_m: float, alt_m: float) -> str:
        """Why ``plan`` may not be sent ("" when it may): see the module docstring."""
        if alt_m < self.min_alt_m:
            return f"altitude {alt_m:g} m is below the minimum {self.min_alt_m:g} m"
        named: list[tuple[str, np.ndarray]] = []
        for i, w in enumerate(plan.waypoints):
            named.append((f"waypoint {i}", np.array([[w.x_m, w.y_m]])))
            angles = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_POINTS, endpoint=False)
            circle = np.column_stack([np.cos(angles), np.sin(angles)]) * loiter_radius_m
            centre = np.array([w.x_m, w.y_m])
            named.append((f"the loiter circle of waypoint {i}", circle + centre))
        if plan.path:
            named.append(("the path", np.asarray(plan.path, dtype=float)))
        for what, points in named:
            inside = self.contains(points)
            if not inside.all():
                x, y = points[int(np.argmin(inside))]
                return f"{what} reaches ({x:.0f}, {y:.0f}) m, outside {self.description}"
        return ""


def load_fence(
    path: Path | None,
    radius_m: float | None,
    home_m: tuple[float, float],
    projection: LocalProjection,
    min_alt_m: float = 0.0,
) -> Fence | None:
    """The fence of ``--fence`` / ``--fence-radius`` (None when neither is given); the circle is
    about ``home_m`` (local metres). Raises FenceError naming the option."""
    if path is None and radius_m is None:
        return None
    if not (math.isfinite(min_alt_m) and min_alt_m >= 0.0):
        raise FenceError(f"--min-alt must be a height >= 0 m, got {min_alt_m}")
    polygon: tuple[tuple[float, float], ...] = ()
    parts = []
    if path is not None:
        vertices = read_fence_file(path)
        lat = np.array([v[0] for v in vertices])
        lon = np.array([v[1] for v in vertices])
        x, y = projection.to_local(lat, lon)
        polygon = tuple((float(a), float(b)) for a, b in zip(x, y, strict=True))
        parts.append(f"the fence of {path.name}")
    centre = None
    if radius_m is not None:
        if not (math.isfinite(radius_m) and radius_m > 0):
            raise FenceError(f"--fence-radius must be a positive distance in m, got {radius_m}")
        centre = (float(home_m[0]), float(home_m[1]))
        parts.append(f"{radius_m:g} m of home")
    return Fence(" and ".join(parts), polygon, centre, float(radius_m or 0.0), float(min_alt_m))


def read_fence_file(path: Path) -> list[tuple[float, float]]:
    """The polygon's (latitude, longitude) vertices, degrees, without a closing repeat."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FenceError(f"--fence {path}: cannot read it ({exc})") from None
    stripped = text.lstrip()
    vertices = _geojson(path, text) if stripped.startswith("{") else _text_vertices(path, text)
    if len(vertices) > 1 and vertices[0] == vertices[-1]:
        vertices = vertices[:-1]
    if len(vertices) < 3:
        raise FenceError(f"--fence {path}: a polygon needs 3 vertices, got {len(vertices)}")
    for lat, lon in vertices:
        if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 89 and abs(lon) <= 180):
            raise FenceError(f"--fence {path}: vertex ({lat}, {lon}) is not a latitude, longitude")
    return vertices


def _text_vertices(path: Path, text: str) -> list[tuple[float, float]]:
    vertices = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        fields = [f for f in _SEPARATOR.split(line) if f]
        try:
            lat, lon = (float(f) for f in fields)
        except ValueError:
            raise FenceError(
                f"--fence {path}: line {number} is not LAT,LON in degrees: {line!r}"
            ) from None
        vertices.append((lat, lon))
    return vertices


def _geojson(path: Path, text: str) -> list[tuple[float, float]]:
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise FenceError(f"--fence {path}: not valid JSON ({exc})") from None
    polygon = _first_polygon(doc)
    if polygon is None:
        raise FenceError(f"--fence {path}: no GeoJSON Polygon in the file")
    try:
        ring = polygon["coordinates"][0]
        return [(float(p[1]), float(p[0])) for p in ring]
    except (KeyError, IndexError, TypeError, ValueError):
        raise FenceError(
            f"--fence {path}: the Polygon's coordinates are not [lon, lat] pairs"
        ) from None


def _first_polygon(doc: object) -> dict | None:
    if not isinstance(doc, dict):
        return None
    kind = doc.get("type")
    if kind == "Polygon":
        return doc
    if kind == "Feature":
        return _first_polygon(doc.get("geometry"))
    if kind == "FeatureCollection" and isinstance(doc.get("features"), list):
        for feature in doc["features"]:
            found = _first_polygon(feature)
            if found is not None:
                return found
    return None


def _in_polygon(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule (ray casting to +x) for every point; points on an edge count either way."""
    x, y = xy[:, 0][:, None], xy[:, 1][:, None]
    x0, y0 = polygon[:, 0][None, :], polygon[:, 1][None, :]
    x1, y1 = np.roll(polygon[:, 0], -1)[None, :], np.roll(polygon[:, 1], -1)[None, :]
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing_x = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = straddles & (x < crossing_x)
    return (np.count_nonzero(crossings, axis=1) % 2) == 1
