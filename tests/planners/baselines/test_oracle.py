"""The perfect-information case (5.7.3): t_last, and the visiting order of (5.36) against every
permutation timed independently."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from planners.baselines.oracle import OraclePlanner, best_sequence, time_last
from planners.baselines.oracle_team import best_team
from planners.baselines.params import OracleParams
from planners.sat.intercept import intercept
from sat_replay.types import Area, TargetTruth, TrackEstimate, UavState, WorldSnapshot
from tests.support.snapshots import snapshot_models

AREA = Area(0.0, 0.0, 2000.0, 1600.0, wrap=True)
SPEED = 22.0


def _track(i: int, x: float, y: float, vx: float, vy: float) -> TrackEstimate:
    return TrackEstimate(i, (x, y, vx, vy), tuple(np.eye(4).ravel()))


def test_t_last_is_when_the_error_leaves_the_fov() -> None:
    truth = TargetTruth(0, 1000.0, 800.0, 1.0, 0.5)
    track = _track(0, 950.0, 780.0, -0.5, 0.5)
    t = time_last(truth, track, 200.0, AREA, 1e4)
    step = np.arange(0.0, 400.0, 0.01)
    err = np.hypot(50.0 + 1.5 * step, 20.0 + 0.0 * step)
    assert t == pytest.approx(step[np.argmax(err > 200.0)], abs=0.02)
    assert time_last(truth, None, 200.0, AREA, 1e4) == 0.0  # no estimate: zero
    far = _track(0, 500.0, 800.0, 1.0, 0.5)
    assert time_last(truth, far, 200.0, AREA, 1e4) == 0.0  # already outside
    across = TargetTruth(1, 10.0, 800.0, 0.0, 0.0)  # the estimate is across the edge
    assert time_last(across, _track(1, 1990.0, 800.0, 0.0, 0.0), 200.0, AREA, 900.0) == 900.0


def _brute(uav, s0, v, t_last, area):
    best = None
    for perm in itertools.permutations(range(len(s0))):
        p, t, a, b = np.array(uav), 0.0, 0.0, 0.0
        for i in perm:
            hit = intercept(p, t, s0[i], v[i], SPEED, area, 150.0)
            t += hit.tau_s
            b += math.hypot(*(hit.point_m - p))
            p = hit.point_m
            a += (t_last[i] - t) ** 2
        key = (round(a, 6), b)
        if best is None or key < best[0]:
            best = (key, perm, a, b)
    return best


@pytest.mark.parametrize("seed", range(8))
def test_best_sequence_matches_every_permutation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    s0 = rng.uniform(0, 1600, (n, 2))
    v = rng.uniform(-3, 3, (n, 2))
    t_last = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(10, 400, n))
    uav = rng.uniform(0, 1600, 2)
    area = AREA if seed % 2 else None
    got = best_sequence(uav, s0, v, t_last, SPEED, area, 150.0)
    _, perm, a, b = _brute(uav, s0, v, t_last, area)
    assert got.exact
    assert got.cost_a == pytest.approx(a, rel=1e-9, abs=1e-9)
    assert got.cost_b_m == pytest.approx(b, rel=1e-6)
    assert got.order == perm


def test_beam_search_beyond_the_exact_limit_returns_a_valid_order() -> None:
    rng = np.random.default_rng(9)
    n = 10
    s0, v = rng.uniform(0, 1600, (n, 2)), rng.uniform(-3, 3, (n, 2))
    t_last = rng.uniform(10, 600, n)
    got = best_sequence(np.zeros(2), s0, v, t_last, SPEED, None, 0.0, exact_max=8, beam_width=500)
    assert not got.exact
    assert sorted(got.order) == list(range(n))
    assert np.all(np.diff(got.times_s) > 0)


def _snapshot(with_truth: bool) -> WorldSnapshot:
    truth = (TargetTruth(0, 1500.0, 900.0, 1.0, 0.0), TargetTruth(1, 300.0, 1200.0, 0.0, -1.0))
    return WorldSnapshot(
        t_s=0.0,
        uavs=(UavState(0, 0.0, 150.0, 200.0, 0.0, 22.0),),
        tracks=(_track(0, 1480.0, 900.0, 1.0, 0.0),),
        nvp=(),
        grid=None,
        area=AREA,
        **snapshot_models(),
        truth=truth if with_truth else None,
    )


def test_oracle_plans_waypoints_to_the_true_objects() -> None:
    planner = OraclePlanner(OracleParams(), np.random.default_rng(0))
    assert OraclePlanner.oracle is True
    plan = planner.plan(_snapshot(True))
    uav = plan.uavs[0]
    assert sorted(uav.order) == [0, 1]
    assert uav.order[0] == 1  # untracked (t_last = 0): visited first
    assert [w.target_id for w in uav.waypoints] == list(uav.order)
    t_last_0 = plan.term("t_last.0")
    assert plan.term("t_last.1") == 0.0 and t_last_0 is not None and t_last_0 > 0.0
    assert plan.stats.status == "optimal"


def test_oracle_without_truth_says_so() -> None:
    plan = OraclePlanner(OracleParams(), np.random.default_rng(0)).plan(_snapshot(False))
    assert plan.stats.status == "fallback" and "truth" in plan.stats.message


def _brute_team(uavs, s0, v, t_last, area):
    """Every split of the objects among the UAVs, each UAV's part in every order."""
    n, m = len(s0), len(uavs)
    best = None
    for owners in itertools.product(range(m), repeat=n):
        a = b = 0.0
        for u in range(m):
            part = [i for i in range(n) if owners[i] == u]
            if part:
                _, _, pa, pb = _brute(uavs[u], s0[part], v[part], t_last[part], area)
                a, b = a + pa, b + pb
        if best is None or (round(a, 6), b) < best[0]:
            best = ((round(a, 6), b), owners, a, b)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_team_split_matches_every_assignment(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n, m = int(rng.integers(1, 6)), int(rng.integers(2, 4))
    s0, v = rng.uniform(0, 1600, (n, 2)), rng.uniform(-3, 3, (n, 2))
    t_last = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(10, 400, n))
    uavs = rng.uniform(0, 1600, (m, 2))
    area = AREA if seed % 2 else None
    got = best_team(uavs, s0, v, t_last, SPEED, area, 150.0)
    _, _, a, b = _brute_team(uavs, s0, v, t_last, area)
    assert len(got) == m
    assert sorted(i for seq in got for i in seq.order) == list(range(n))
    assert sum(s.cost_a for s in got) == pytest.approx(a, rel=1e-9, abs=1e-9)
    assert sum(s.cost_b_m for s in got) == pytest.approx(b, rel=1e-6)


def test_one_uav_team_is_the_single_uav_case() -> None:
    rng = np.random.default_rng(7)
    s0, v, t_last = rng.uniform(0, 1600, (5, 2)), rng.uniform(-3, 3, (5, 2)), rng.uniform(0, 300, 5)
    (team,) = best_team(np.array([[150.0, 200.0]]), s0, v, t_last, SPEED, AREA, 150.0)
    single = best_sequence(np.array([150.0, 200.0]), s0, v, t_last, SPEED, AREA, 150.0)
    assert team.order == single.order and team.cost_a == single.cost_a
    np.testing.assert_array_equal(team.points_m, single.points_m)


def test_oracle_team_visits_every_object_once_and_idle_uavs_hold() -> None:
    snap = _snapshot(True)
    uavs = (
        UavState(0, 0.0, 1400.0, 900.0, 0.0, 22.0),
        UavState(1, 0.0, 300.0, 1100.0, 0.0, 22.0),
        UavState(2, 0.0, 1000.0, 100.0, 0.0, 22.0),
    )
    # no estimates: t_last = 0 for both, so each is best met at once, by the UAV beside it
    snap = replace(snap, uavs=uavs, tracks=())
    plan = OraclePlanner(OracleParams(), np.random.default_rng(0)).plan(snap)
    orders = [u.order for u in plan.uavs]
    assert orders[0] == (0,) and orders[1] == (1,)
    idle = plan.uavs[2]
    assert idle.order == () and idle.waypoints[0].loiter_s > 0
