"""The tracking-ocp planner plug-in: a valid plan from a synthetic snapshot, warm-started
replans, and stated fallbacks when the solve is too slow or the start is infeasible."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.base import Planner, PlannerParameterError
from planners.tracking.params import TrackingOcpParams
from planners.tracking.planner import TrackingOcpPlanner
from sat_replay.types import Area, Plan, TrackEstimate, UavState, WorldSnapshot
from tests.support.snapshots import snapshot_models

AREA = Area(-500.0, -500.0, 500.0, 500.0)


def _track(tid: int, x: float, y: float, var_x: float, var_y: float) -> TrackEstimate:
    cov = np.diag([var_x, var_y, 0.01, 0.01])
    cov[0, 1] = cov[1, 0] = 5.0
    return TrackEstimate(tid, (x, y, 0.1, -0.05), tuple(cov.ravel()))


TRACKS = (
    _track(7, 250.0, 100.0, 180.0, 220.0),
    _track(3, -300.0, 300.0, 150.0, 150.0),
    _track(9, 100.0, -250.0, 260.0, 240.0),
)


def _snapshot(t_s: float, uav: UavState, previous: Plan | None = None) -> WorldSnapshot:
    return WorldSnapshot(
        t_s=t_s,
        uavs=(uav,),
        tracks=TRACKS,
        nvp=(),
        grid=None,
        area=AREA,
        **snapshot_models(),
        previous_plan=previous,
    )


def _uav(t_s: float, x: float, y: float, heading: float) -> UavState:
    return UavState(0, t_s, x, y, heading, 22.0)


def test_planner_satisfies_the_protocol() -> None:
    p = TrackingOcpPlanner(TrackingOcpParams(), np.random.default_rng(0))
    assert isinstance(p, Planner)
    assert (p.name, p.oracle) == ("tracking-ocp", False)
    assert p.replan_period_s == 20.0
    with pytest.raises(PlannerParameterError, match="no parameter 'mu4'"):
        TrackingOcpParams.parse({"mu4": 1.0})
    with pytest.raises(PlannerParameterError, match="'strategy' must be one of"):
        TrackingOcpParams.parse({"strategy": "magic"})


def test_plan_is_valid_and_warm_starts() -> None:
    p = TrackingOcpPlanner(TrackingOcpParams(), np.random.default_rng(0))
    plan = p.plan(_snapshot(0.0, _uav(0.0, 0.0, -500.0, math.pi / 2)))
    assert plan.planner == "tracking-ocp" and plan.stats.status == "optimal", plan.stats.message
    path = np.asarray(plan.uavs[0].path)
    assert path.shape[0] > 10
    np.testing.assert_allclose(path[0], (0.0, -500.0), atol=1e-6)
    assert np.all(np.abs(path) <= 500.0 + 3.0)  # samples between nodes may bulge a little
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= 22.0 * 2.0 + 1e-6) and np.median(steps) > 40.0  # every 2 s
    assert sorted(plan.uavs[0].order) == [3, 7, 9]
    j1 = plan.term("J1")
    assert j1 is not None and j1 > 0.0
    assert plan.stats.objective == pytest.approx(
        sum(plan.term(k) or 0.0 for k in ("J1", "J2", "J3")), rel=1e-6
    )
    # the order is by closest approach along the path
    d = {t.target_id: np.min(np.hypot(*(path - np.asarray(t.mean[:2])).T)) for t in TRACKS}
    assert min(d.values()) < 150.0
    # replan 20 s later from where the plan put the UAV: warm-started from the previous solution
    x, y = path[10]
    heading = math.atan2(*(path[11] - path[10])[::-1])
    again = p.plan(_snapshot(20.0, _uav(20.0, float(x), float(y), heading), plan))
    assert again.stats.status == "optimal", again.stats.message
    np.testing.assert_allclose(np.asarray(again.uavs[0].path[0]), (x, y), atol=1e-6)


def test_slow_solve_falls_back_to_previous_remainder() -> None:
    ok = TrackingOcpPlanner(TrackingOcpParams(), np.random.default_rng(0)).plan(
        _snapshot(0.0, _uav(0.0, 0.0, -500.0, math.pi / 2))
    )
    slow = TrackingOcpPlanner(TrackingOcpParams(max_solve_s=1e-6), np.random.default_rng(0))
    x, y = ok.uavs[0].path[5]
    plan = slow.plan(_snapshot(10.0, _uav(10.0, x, y, math.pi / 2), ok))
    assert plan.stats.status == "fallback"
    assert "max_solve_s" in plan.stats.message or "time_limit" in plan.stats.message
    assert "previous plan" in plan.stats.message
    assert plan.uavs[0].path == ok.uavs[0].path[5:]


def test_infeasible_start_falls_back_and_says_so() -> None:
    """Far outside the area and flying away, no path can meet the bounds (4.4c-d)."""
    p = TrackingOcpPlanner(TrackingOcpParams(max_solve_s=20.0), np.random.default_rng(0))
    plan = p.plan(_snapshot(0.0, _uav(0.0, 0.0, 900.0, math.pi / 2)))
    assert plan.stats.status == "fallback"
    assert "infeasible" in plan.stats.message or "failed" in plan.stats.message
    path = np.asarray(plan.uavs[0].path)
    assert path.shape[0] > 2  # the area-centre pursuit: heading back
    assert np.hypot(*path[-1]) < np.hypot(*path[0])


def test_no_tracks_gives_a_stated_fallback() -> None:
    p = TrackingOcpPlanner(TrackingOcpParams(), np.random.default_rng(0))
    uavs = (_uav(0.0, 0.0, -500.0, math.pi / 2),)
    snap = WorldSnapshot(0.0, uavs, (), (), None, AREA, **snapshot_models())
    plan = p.plan(snap)
    assert plan.stats.status == "fallback" and "no tracks" in plan.stats.message
    assert len(plan.uavs[0].path) > 2
