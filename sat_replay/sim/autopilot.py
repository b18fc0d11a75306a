"""Waypoint autopilot: lookahead-based line-of-sight guidance (Fossen 2011, ch. 10) with a
proportional course controller, and loitering on a circle.

Guidance along the segment from p_k to p_{k+1}: path-tangential angle pi_p, cross-track error e,
desired course chi_d = pi_p + atan(-e / Delta) (Fossen 2011, (10.73)-(10.76)); the turn rate is
u = K (chi_d - psi), clipped by the UAV to +-u_lim. A waypoint is passed when the UAV is within
the circle of acceptance or its along-track position passes the segment's end (so dense sampled
paths never make it orbit a point it overshot).

Loitering (3.7.2: 30 s around each visited iceberg): a circle of radius r around the point,
counter-clockwise, with the same lookahead law on the radial error plus the circle's turn rate
U / r as feed-forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sat_replay.angles import wrap_pi
from sat_replay.mission.source import AutopilotEvent
from sat_replay.types import UavPlan, Waypoint


@dataclass
class LosAutopilot:
    uav_id: int
    lookahead_m: float
    acceptance_m: float
    loiter_radius_m: float
    speed_mps: float
    gain_per_s: float = 1.0
    waypoints: list[Waypoint] = field(default_factory=list)
    index: int = 0
    _seg_start: tuple[float, float] | None = None
    _loiter_until_s: float | None = None
    _hold: Waypoint | None = None

    def set_plan(self, plan: UavPlan, x_m: float, y_m: float) -> None:
        """Fly ``plan``'s waypoints, or else its sampled path, from the current position."""
        if plan.waypoints:
            self.waypoints = list(plan.waypoints)
        else:
            self.waypoints = [Waypoint(px, py) for px, py in plan.path]
        self.index = 0
        self._seg_start = (x_m, y_m)
        self._loiter_until_s = None
        if self.waypoints:
            self._hold = None

    @property
    def idle(self) -> bool:
        return self.index >= len(self.waypoints) and self._loiter_until_s is None

    def command(
        self, t_s: float, x_m: float, y_m: float, heading_rad: float
    ) -> tuple[float, list[AutopilotEvent]]:
        """The turn-rate command for this step, and the events it raised."""
        events: list[AutopilotEvent] = []
        if self._loiter_until_s is not None:
            wp = self.waypoints[self.index - 1]
            if t_s >= self._loiter_until_s:
                self._loiter_until_s = None
                self._seg_start = (x_m, y_m)
                events.append(
                    AutopilotEvent("loiter_finished", self.uav_id, wp.target_id, self.index - 1)
                )
            else:
                return self._circle(x_m, y_m, heading_rad, wp.x_m, wp.y_m), events
        while self.index < len(self.waypoints) and self._passed(x_m, y_m):
            wp = self.waypoints[self.index]
            self.index += 1
            self._seg_start = (wp.x_m, wp.y_m)
            events.append(
                AutopilotEvent("waypoint_reached", self.uav_id, wp.target_id, self.index - 1)
            )
            if wp.loiter_s > 0:
                self._loiter_until_s = t_s + wp.loiter_s
                events.append(
                    AutopilotEvent("loiter_started", self.uav_id, wp.target_id, self.index - 1)
                )
                return self._circle(x_m, y_m, heading_rad, wp.x_m, wp.y_m), events
            if self.index == len(self.waypoints):
                self._hold = wp
                events.append(AutopilotEvent("plan_exhausted", self.uav_id))
        if self.index >= len(self.waypoints):
            hold = self._hold or Waypoint(x_m, y_m)
            self._hold = hold
            return self._circle(x_m, y_m, heading_rad, hold.x_m, hold.y_m), events
        return self._track_segment(x_m, y_m, heading_rad), events

    def _passed(self, x_m: float, y_m: float) -> bool:
        wp = self.waypoints[self.index]
        dx, dy = wp.x_m - x_m, wp.y_m - y_m
        if dx * dx + dy * dy <= self.acceptance_m**2:
            return True
        sx, sy = self._seg_start or (x_m, y_m)
        tx, ty = wp.x_m - sx, wp.y_m - sy
        seg2 = tx * tx + ty * ty
        if seg2 < 1e-9:
            return True
        # along-track position past the segment's end (Fossen 2011, 10.3.2 switching).
        return ((x_m - sx) * tx + (y_m - sy) * ty) >= seg2

    def _track_segment(self, x_m: float, y_m: float, heading_rad: float) -> float:
        wp = self.waypoints[self.index]
        sx, sy = self._seg_start or (x_m, y_m)
        pi_p = math.atan2(wp.y_m - sy, wp.x_m - sx)  # path-tangential angle
        # cross-track error e = -(x - xk) sin(pi_p) + (y - yk) cos(pi_p)   (Fossen (10.71))
        e = -(x_m - sx) * math.sin(pi_p) + (y_m - sy) * math.cos(pi_p)
        chi_d = pi_p + math.atan(-e / self.lookahead_m)  # (Fossen (10.73))
        return self.gain_per_s * wrap_pi(chi_d - heading_rad)

    def _circle(self, x_m: float, y_m: float, heading_rad: float, cx: float, cy: float) -> float:
        theta = math.atan2(y_m - cy, x_m - cx)
        e = math.hypot(x_m - cx, y_m - cy) - self.loiter_radius_m  # > 0 outside the circle
        # half the leg lookahead: a circle needs a tighter grip than a straight leg
        chi_d = theta + math.pi / 2 + math.atan(2.0 * e / self.lookahead_m)
        # feed-forward U / r: without it a proportional law settles outside the circle
        feed_forward = self.speed_mps / self.loiter_radius_m
        return feed_forward + self.gain_per_s * wrap_pi(chi_d - heading_rad)
