"""Every Rerun entity path of a mission recording, in one place.

A recording holds one or more missions, each under its own root (``""`` for a single mission,
``/a``, ``/b`` or a given name for a comparison). Below a root::

    world                         the local planar frame (x east, y north, metres); carries the
                                  y-flip that puts north up in a 2D view and the annotation
                                  context (one class per target id: its colour and label)
    world/area                    the area rectangle (static)
    world/cells                   the probability-map cell lines (static)
    world/grid                    the probability map as an image placed over the cells
    world/truth/targets           true target positions (simulation)
    world/truth/trails            one segment per target and step (shown over a recent window)
    world/uav/<id>/position       UAV position, heading arrow, FOV circle, recent path, scans
    world/uav/<id>/heading
    world/uav/<id>/fov
    world/uav/<id>/trail
    world/uav/<id>/detections
    world/tracks/estimates        track means, 95 % ellipses, velocity, line to the truth
    world/tracks/ellipses
    world/tracks/velocity
    world/tracks/error
    world/plan/uav/<id>/path      each UAV's planned path and waypoints, replaced at each replan
    world/plan/uav/<id>/waypoints
    world/plan/stages/<name>      each planner stage's path (mpctsp, traversal, trail, ocp, ...)
    geo/uav/<id>                  geodetic fix (GeoPoints) for the map view
    geo/area                      the area on the map (static)
    metrics/<name>                scalar series: score/, uncertainty/, grid/ (map level),
                                  planner/ (wall times), plan/terms/ (objective terms)
    nvp/T<id>/deadline_in_s       time left until the visitation deadline (Theorem 1)
    nvp/T<id>/visit_in_s          time until the planned visit
    log/events                    mission events
    log/plans                     one line per plan: status, stages, visiting order
    about                         a markdown description of the mission and of the drawing
"""

from __future__ import annotations

import re
from dataclasses import dataclass

TIMELINE = "mission_time"
"""The recording's timeline: mission time as a duration (t_s = 0 is the mission start)."""

_NAME_PART = re.compile(r"[^A-Za-z0-9_\-]")


def safe_part(name: str) -> str:
    """``name`` as one entity-path part (characters outside [A-Za-z0-9_-] become ``_``)."""
    part = _NAME_PART.sub("_", name.strip())
    return part or "_"


@dataclass(frozen=True)
class MissionPaths:
    """The entity paths of one mission under ``root`` (``""`` or ``/name``)."""

    root: str = ""

    def __post_init__(self) -> None:
        if self.root and (not self.root.startswith("/") or self.root.endswith("/")):
            raise ValueError(f"root must be '' or '/name', got {self.root!r}")

    @property
    def view_origin(self) -> str:
        """Origin of this mission's 2D view: above ``world``, so the y-flip applies."""
        return self.root or "/"

    @property
    def world(self) -> str:
        return f"{self.root}/world"

    @property
    def area(self) -> str:
        return f"{self.world}/area"

    @property
    def cells(self) -> str:
        return f"{self.world}/cells"

    @property
    def grid_image(self) -> str:
        return f"{self.world}/grid"

    @property
    def truth_targets(self) -> str:
        return f"{self.world}/truth/targets"

    @property
    def truth_trails(self) -> str:
        return f"{self.world}/truth/trails"

    def uav(self, uav_id: int, part: str) -> str:
        """``world/uav/<id>/<part>``, part in position, heading, fov, trail, detections,
        false_alarms."""
        return f"{self.world}/uav/{uav_id}/{part}"

    @property
    def track_estimates(self) -> str:
        return f"{self.world}/tracks/estimates"

    @property
    def track_ellipses(self) -> str:
        return f"{self.world}/tracks/ellipses"

    @property
    def track_velocity(self) -> str:
        return f"{self.world}/tracks/velocity"

    @property
    def track_error(self) -> str:
        return f"{self.world}/tracks/error"

    @property
    def track_tentative(self) -> str:
        """Tracks started from unlabelled detections and not yet confirmed."""
        return f"{self.world}/tracks/tentative"

    def plan_path(self, uav_id: int) -> str:
        return f"{self.world}/plan/uav/{uav_id}/path"

    def plan_waypoints(self, uav_id: int) -> str:
        return f"{self.world}/plan/uav/{uav_id}/waypoints"

    def plan_stage(self, name: str) -> str:
        return f"{self.world}/plan/stages/{safe_part(name)}"

    @property
    def geo(self) -> str:
        return f"{self.root}/geo"

    def geo_uav(self, uav_id: int) -> str:
        return f"{self.geo}/uav/{uav_id}"

    @property
    def geo_area(self) -> str:
        return f"{self.geo}/area"

    @property
    def metrics(self) -> str:
        return f"{self.root}/metrics"

    def metric(self, name: str) -> str:
        return f"{self.metrics}/{name}"

    @property
    def nvp(self) -> str:
        return f"{self.root}/nvp"

    def nvp_deadline(self, target_id: int) -> str:
        return f"{self.nvp}/T{target_id}/deadline_in_s"

    def nvp_visit(self, target_id: int) -> str:
        return f"{self.nvp}/T{target_id}/visit_in_s"

    @property
    def log(self) -> str:
        return f"{self.root}/log"

    @property
    def events(self) -> str:
        return f"{self.log}/events"

    @property
    def plan_log(self) -> str:
        return f"{self.log}/plans"

    @property
    def about(self) -> str:
        return f"{self.root}/about"


# metric names (below MissionPaths.metrics)
H_SO_FAR = "score/h_so_far"
OBSERVED = "score/observed"
MEAN_UNCERTAINTY = "uncertainty/mean_position_m2"
PLANNER_WALL = "planner/wall_s"
GRID_P_MAX = "grid/p_max"
GRID_P_MEAN = "grid/p_mean"


def stage_wall_metric(stage: str) -> str:
    return f"planner/stage/{safe_part(stage)}/wall_s"


def plan_term_metric(term: str) -> str:
    return f"plan/terms/{safe_part(term)}"
