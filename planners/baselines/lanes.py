"""The patrol base cases (5.7.2) along parallel lanes: their geometry and their planner.

Lanes run along x, spaced two FOV radii apart so the sensor's swaths just touch, inset by one FOV
radius from the area's edges. A patrol ignores every estimate: it plans one closed circuit of
lanes once, and a UAV flies it from its nearest point.

Several UAVs (not in the thesis): the area's height is split into as many equal bands as there
are UAVs, lowest band to the lowest UAV id, and each UAV flies the pattern in its own band (the
sat scenario starts UAV k in band k). One UAV's band is the whole area."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from planners.base import LazyFactory
from planners.baselines.params import LanesParams
from sat_replay.types import Area, Plan, SolverStats, UavPlan, UavState, Waypoint, WorldSnapshot


def lane_ys(area: Area, spacing_m: float) -> list[float]:
    """Lane y coordinates covering [y_min, y_max] with swaths of width ``spacing_m``."""
    n = max(1, math.ceil(area.height_m / spacing_m))
    step = area.height_m / n
    return [area.y_min_m + (i + 0.5) * step for i in range(n)]


def lane_xs(area: Area, inset_m: float) -> tuple[float, float]:
    inset = min(inset_m, area.width_m / 2)
    return area.x_min_m + inset, area.x_max_m - inset


def rotate_to_nearest(points: Sequence[Waypoint], uav: UavState) -> list[Waypoint]:
    """The closed circuit ``points`` started at the point nearest the UAV."""
    if not points:
        return []
    best = min(
        range(len(points)),
        key=lambda i: math.hypot(points[i].x_m - uav.x_m, points[i].y_m - uav.y_m),
    )
    return list(points[best:]) + list(points[:best])


def bands(area: Area, n: int) -> list[Area]:
    """The area's height split into ``n`` equal bands, lowest first (``[area]`` for one)."""
    if n <= 1:
        return [area]
    step = area.height_m / n
    return [
        Area(area.x_min_m, area.y_min_m + k * step, area.x_max_m, area.y_min_m + (k + 1) * step)
        for k in range(n)
    ]


def circuit_plan(
    snapshot: WorldSnapshot,
    name: str,
    version: str,
    circuit_of: Callable[[Area], Sequence[Waypoint]],
    started: float,
) -> Plan:
    """A plan that flies, for every UAV, the circuit of its band once, from its nearest point."""
    ordered = sorted(snapshot.uavs, key=lambda u: u.uav_id)
    by_id = {
        u.uav_id: rotate_to_nearest(circuit_of(band), u)
        for u, band in zip(ordered, bands(snapshot.area, len(ordered)), strict=True)
    }
    uavs = tuple(UavPlan(u.uav_id, tuple(by_id[u.uav_id])) for u in snapshot.uavs)
    return Plan(
        snapshot.t_s,
        name,
        version,
        uavs,
        SolverStats("heuristic", wall_s=time.perf_counter() - started),
    )


class LanePatrolPlanner:
    """A patrol along lanes, planned once. A subclass is declared with its entry point's
    ``factory`` (its name, version and description come from there), its ``Params`` and its
    ``circuit`` of an area (of a UAV's band)."""

    name: ClassVar[str]
    version: ClassVar[str]
    description: ClassVar[str]
    oracle: ClassVar[bool] = False
    Params: ClassVar[type[LanesParams]]

    def __init_subclass__(cls, factory: LazyFactory, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.name, cls.version, cls.description = factory.name, factory.version, factory.description

    def __init__(self, params: LanesParams, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = math.inf
        self.replan_on: frozenset[str] = frozenset()

    @staticmethod
    def circuit(area: Area, spacing_m: float, inset_m: float) -> list[Waypoint]:
        """The closed circuit of waypoints the patrol flies over ``area``."""
        raise NotImplementedError

    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        fov = snapshot.sensor.fov_radius_m
        spacing = self.params.lane_spacing_m or 2 * fov
        inset = self.params.inset_m or fov
        return circuit_plan(
            snapshot,
            self.name,
            self.version,
            lambda band: self.circuit(band, spacing, inset),
            started,
        )
