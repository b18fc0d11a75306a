"""What a replay, ``compare`` and ``view`` take from a log's messages: each message is checked
against the mission its log's configuration describes, and one that is not physical is skipped
and counted, never fed to the observers, a planner, the metrics or Rerun.

A message is kept when

- its time ``t_s`` is its log time (the writer stores both from one value; within
  :data:`TIME_TOL_S`) and lies in the mission: 0 <= t_s <= the configured duration;
- every position it holds (a UAV, a detection, a true target, a track's mean, a plan's
  waypoints and paths, a grid's corners) is finite and inside the mission's area grown by what
  anything can travel in the mission (:data:`MAX_SPEED_MPS` times the duration, plus the
  area's size); an imported flight's area is the flight's own, so its positions are bounded
  around the local frame's origin (:meth:`Bounds.of_flight`);
- every speed is finite and at most :data:`MAX_SPEED_MPS`; headings and turn rates are finite;
  a covariance's entries are at most the square of the bounds' size, its variances not
  negative; a track's age is in the mission; probabilities are in [0, 1];
- it names UAVs and targets the mission has, each once per message (an imported flight names
  at most ``targets_count`` targets over the whole log);
- its sizes are bounded: a plan's points (:data:`MAX_PLAN_POINTS` per UAV and stage), a grid's
  cells (:data:`~sat_replay.mission.world.MAX_MAP_CELLS`).

:class:`ContentFilter` applies the rules and counts what it skips by topic and reason;
:meth:`ContentFilter.note` says it in one line (on stderr, and as an event of the output log).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from sat_replay.mission.world import MAX_MAP_CELLS, World
from sat_replay.types import (
    NO_TARGET,
    Area,
    DetectionSet,
    Event,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
    Vec2,
)

MAX_SPEED_MPS = 340.0
"""The speed of sound: no UAV these planners fly, and no target they track, is faster."""
FLIGHT_RANGE_M = 10_000.0
"""An imported flight's positions lie within this, plus what it can fly in its duration at
:data:`MAX_SPEED_MPS`, of the local frame's origin (its home or first fix)."""
MAX_PLAN_POINTS = 100_000
"""Waypoints or path points of one UAV's plan, or of one stage, at most."""
MAX_FALSE_PER_SCAN = 2000
"""Detections without identity (false alarms, an unlabelled sensor's targets) in one scan, and
tracks the observers started from them, at most beyond the mission's targets: the scenarios'
``clutter_per_scan`` is at most 1000, and its Poisson count stays far below this."""
TIME_TOL_S = 1e-6
"""How far a message's ``t_s`` may be from its log time (ns), and past the mission's end."""


@dataclass(frozen=True)
class Bounds:
    """Where and when a mission's messages may lie, and whom they may name."""

    area: Area
    """Positions inside this rectangle (the mission's area grown by a margin)."""
    end_s: float
    """The configured mission length: messages at 0 <= t_s <= end_s."""
    uav_ids: frozenset[int] | None
    """The UAVs of the mission (None: any)."""
    target_ids: frozenset[int] | None
    """The targets of the mission (None: any ids, at most ``max_targets`` distinct ones)."""
    max_targets: int
    perception: bool = False
    """The sensor misses, reports false alarms or gives no identities: a scan may hold more
    detections than targets, and the tracks carry the tracker's own ids."""

    @classmethod
    def of_world(cls, world: World, end_s: float) -> Bounds:
        """A simulated mission: its area grown by its size and by what moves in ``end_s``."""
        a = world.area
        margin = max(a.width_m, a.height_m) + MAX_SPEED_MPS * end_s
        ids = {*world.target_ids, *(t.target_id for t in world.late_targets)}
        ids |= {t.target_id for t in world.known_tracks}
        return cls(
            _grown(a, margin),
            end_s,
            frozenset(range(len(world.uavs))),
            frozenset(ids),
            len(ids),
            not world.sensor_errors.ideal,
        )

    @classmethod
    def of_flight(cls, end_s: float, max_targets: int) -> Bounds:
        """An imported flight: around the origin, any UAV, at most ``max_targets`` targets."""
        reach = FLIGHT_RANGE_M + MAX_SPEED_MPS * end_s
        return cls(Area(-reach, -reach, reach, reach), end_s, None, None, max_targets)


def _grown(a: Area, margin_m: float) -> Area:
    return Area(
        a.x_min_m - margin_m, a.y_min_m - margin_m, a.x_max_m + margin_m, a.y_max_m + margin_m
    )


class ContentFilter:
    """Keeps the physical messages of one log (:meth:`keep`) and counts the others."""

    def __init__(self, bounds: Bounds) -> None:
        self.bounds = bounds
        a = bounds.area
        self._box = (a.x_min_m, a.x_max_m, a.y_min_m, a.y_max_m)
        self.skipped: Counter[tuple[str, str]] = Counter()
        self._targets_seen: set[int] = set()
        self._checks: dict[type, Callable[[Any], str]] = {
            UavState: self._state,
            DetectionSet: self._scan,
            TruthSet: self._truth,
            TrackSet: self._tracks,
            ProbabilityGrid: self._grid,
            NvpSet: self._nvp,
            Plan: self._plan,
            Event: lambda _: "",
        }

    def keep(self, topic: str, log_t_s: float, obj: object) -> bool:
        """Whether ``obj``, read on ``topic`` at ``log_t_s``, is physical; counts it if not.
        Objects of no checked type (views) are kept."""
        check = self._checks.get(type(obj))
        if check is None:
            return True
        why = self._time(log_t_s, getattr(obj, "t_s", math.nan)) or check(obj)
        if why:
            self.skipped[(topic, why)] += 1
        return not why

    @property
    def skipped_count(self) -> int:
        return sum(self.skipped.values())

    def note(self) -> str:
        """One line on what was skipped ("" when nothing was)."""
        if not self.skipped:
            return ""
        parts = [f"{n} on {topic} ({why})" for (topic, why), n in sorted(self.skipped.items())]
        return f"skipped {self.skipped_count} message(s) that are not physical: " + "; ".join(parts)

    # -- the rules -------------------------------------------------------------------------
    def _time(self, log_t_s: float, t_s: float) -> str:
        if not math.isfinite(t_s) or abs(t_s - log_t_s) > TIME_TOL_S:
            return "t_s is not the log time"
        if t_s > self.bounds.end_s + TIME_TOL_S:
            return "after the mission's end"
        return ""

    def _inside(self, points: Iterable[Vec2]) -> bool:
        x0, x1, y0, y1 = self._box  # comparisons with NaN are false: NaN is outside
        return all(x0 <= x <= x1 and y0 <= y <= y1 for x, y in points)

    def _uav(self, uav_id: int) -> bool:
        ids = self.bounds.uav_ids
        return ids is None or uav_id in ids

    def _targets(self, ids: list[int]) -> str:
        if len(set(ids)) != len(ids):
            return "a target twice"
        known = self.bounds.target_ids
        if known is not None:
            return "" if known.issuperset(ids) else "a target the mission does not have"
        new = set(ids) - self._targets_seen
        if len(self._targets_seen) + len(new) > self.bounds.max_targets:
            return f"more than targets_count ({self.bounds.max_targets}) targets"
        self._targets_seen |= new
        return ""

    def _state(self, s: UavState) -> str:  # the bulk of a log: written out flat
        if not self._uav(s.uav_id):
            return "a UAV the mission does not have"
        x0, x1, y0, y1 = self._box
        if not (x0 <= s.x_m <= x1 and y0 <= s.y_m <= y1):
            return "position not finite or out of the mission's bounds"
        if not (
            math.isfinite(s.heading_rad)
            and math.isfinite(s.turn_rate_rps)
            and 0.0 <= s.speed_mps <= MAX_SPEED_MPS
        ):
            return "heading, speed or turn rate not finite or not physical"
        return ""

    def _scan(self, d: DetectionSet) -> str:
        if not self._uav(d.uav_id):
            return "a UAV the mission does not have"
        if not d.detections:
            return ""
        if len(d.detections) > self._most():
            return "more detections than targets"
        if not self._inside((z.x_m, z.y_m) for z in d.detections):
            return "position not finite or out of the mission's bounds"
        return self._targets([z.target_id for z in d.detections if z.target_id != NO_TARGET])

    def _most(self) -> int:
        """How many detections or tracks a message may hold."""
        most = max(self.bounds.max_targets, 1)
        return most + MAX_FALSE_PER_SCAN if self.bounds.perception else most

    def _truth(self, t: TruthSet) -> str:
        if len(t.targets) > max(self.bounds.max_targets, 1):
            return "more targets than the mission has"
        if not self._inside((g.x_m, g.y_m) for g in t.targets):
            return "position not finite or out of the mission's bounds"
        if not all(_speed(math.hypot(g.vx_mps, g.vy_mps)) for g in t.targets):
            return "velocity not finite or not physical"
        return self._targets([g.target_id for g in t.targets])

    def _tracks(self, ts: TrackSet) -> str:
        if len(ts.tracks) + len(ts.tentative) > self._most():
            return "more tracks than targets"
        if not self._inside((tr.mean[0], tr.mean[1]) for tr in ts.tracks):
            return "position not finite or out of the mission's bounds"
        a = self.bounds.area
        max_m2 = max(a.width_m, a.height_m) ** 2  # an uncertainty wider than the bounds is not
        for tr in ts.tracks:
            variances = tr.covariance[::5]
            if not (
                _speed(math.hypot(tr.mean[2], tr.mean[3]))
                and all(abs(c) <= max_m2 for c in tr.covariance)
                and min(variances) >= 0
                and 0 <= tr.age_s <= self.bounds.end_s + TIME_TOL_S
            ):
                return "velocity, covariance or age not finite or not physical"
        if self.bounds.perception:  # the tracker's own ids
            return (
                "" if len({tr.target_id for tr in ts.tracks}) == len(ts.tracks) else "a track twice"
            )
        return self._targets([tr.target_id for tr in ts.tracks])

    def _grid(self, g: ProbabilityGrid) -> str:
        if g.nx * g.ny > MAX_MAP_CELLS:
            return f"more than {MAX_MAP_CELLS} cells"
        if not (_finite(g.cell_size_m) and g.cell_size_m > 0):
            return "cell size not a positive number"
        corners = [(g.origin_x_m, g.origin_y_m)]
        corners.append((g.origin_x_m + g.nx * g.cell_size_m, g.origin_y_m + g.ny * g.cell_size_m))
        if not self._inside(corners):
            return "position not finite or out of the mission's bounds"
        if not all(0.0 <= p <= 1.0 for p in g.values):
            return "a probability not in [0, 1]"
        return ""

    def _nvp(self, n: NvpSet) -> str:
        for w in n.windows:
            # +inf is a period that never ends (a track that needs no visit)
            if math.isnan(w.nvp_s) or w.nvp_s < 0 or math.isnan(w.deadline_s):
                return "a visitation period not a number >= 0"
            if not 0.0 <= w.probability <= 1.0:
                return "a probability not in [0, 1]"
        return ""

    def _plan(self, p: Plan) -> str:
        ids = [u.uav_id for u in p.uavs]
        if len(set(ids)) != len(ids) or not all(map(self._uav, ids)):
            return "a UAV twice or one the mission does not have"
        for u in p.uavs:
            if max(len(u.waypoints), len(u.path), len(u.order)) > MAX_PLAN_POINTS:
                return f"more than {MAX_PLAN_POINTS} points"
            if not self._inside([*((w.x_m, w.y_m) for w in u.waypoints), *u.path]):
                return "position not finite or out of the mission's bounds"
            if not all(0.0 <= w.loiter_s <= self.bounds.end_s for w in u.waypoints):
                return "a loiter time not in the mission"
        for stage in p.stages:
            if max(len(stage.path), len(stage.nodes)) > MAX_PLAN_POINTS:
                return f"more than {MAX_PLAN_POINTS} points"
            if not self._inside(stage.path):
                return "position not finite or out of the mission's bounds"
        return ""


def _finite(*values: float) -> bool:
    return all(map(math.isfinite, values))


def _speed(v_mps: float) -> bool:
    return math.isfinite(v_mps) and 0.0 <= v_mps <= MAX_SPEED_MPS
