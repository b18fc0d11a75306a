"""``sat`` 2: its stages for one UAV and for several, the separation between UAVs, the search
belief, the due objects' order, the trail; ``sat@1`` is still the thesis's planner."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from planners.sat.belief import BeliefGrid, SearchBelief
from planners.sat.blocks import Blocks
from planners.sat.intercept import intercept
from planners.sat.params2 import Sat2Params
from planners.sat.planner2 import Sat2Planner
from planners.sat.sequence import best_order
from planners.sat.steer import steer
from sat_replay.mission.run import prepare, run_prepared
from sat_replay.observers.probability_map import default_probability
from sat_replay.planning.registry import get
from sat_replay.types import Area, ProbabilityGrid, TrackEstimate, UavState, WorldSnapshot
from tests.support.snapshots import snapshot_models

AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
STAGES = ["object_nodes", "traversal", "mpctsp", "trail"]


def _track(target_id: int, xy, v, var: float = 5.0) -> TrackEstimate:
    P = np.diag([var, var, 0.05, 0.05])
    return TrackEstimate(target_id, (*xy, *v), tuple(P.ravel()))


def _snapshot(tracks, uavs=None, t_s: float = 0.0) -> WorldSnapshot:
    p0 = default_probability(88, 5 - len(tracks))
    return WorldSnapshot(
        t_s=t_s,
        uavs=uavs or (UavState(0, t_s, 400.0, 300.0, 0.5, 22.0),),
        tracks=tuple(tracks),
        nvp=(),
        grid=ProbabilityGrid(t_s, 0.0, 0.0, 200.0, 11, 8, tuple([p0] * 88)),
        area=AREA,
        **snapshot_models(),
    )


def test_versions_are_installed_side_by_side() -> None:
    assert get("sat")[0].version.startswith("2.")
    assert get("sat@1")[0].version == "1.0.0"
    info, factory = get("sat@2")
    assert isinstance(factory(factory.Params(), np.random.default_rng(0)), Sat2Planner)
    assert (Sat2Planner.name, Sat2Planner.version) == (info.name, info.version)


def test_one_uav_plan_records_every_stage_and_a_flyable_path() -> None:
    planner = Sat2Planner(Sat2Params(), np.random.default_rng(0))
    # P(in the FOV) about 0.7: located, but below p_ideal: due at once
    tracks = [_track(0, (600.0, 500.0), (1.0, 0.0), var=16000.0)]
    plan = planner.plan(_snapshot(tracks))
    assert plan.stats.status != "fallback", plan.stats.message
    assert [s.name for s in plan.stages] == STAGES
    mpctsp = next(s for s in plan.stages if s.name == "mpctsp")
    assert 0 in mpctsp.nodes and any(n < 0 for n in mpctsp.nodes)  # the object and blocks
    path = np.array(plan.uavs[0].path)
    np.testing.assert_allclose(path[0], [400.0, 300.0], atol=1e-6)
    assert np.all(np.hypot(*np.diff(path, axis=0).T) <= 2.0 * 22.0 + 1e-6)
    assert plan.term("prize") is not None and plan.term("t_visit.0") is not None


@pytest.mark.parametrize("n", [2, 3])
def test_several_uavs_share_the_blocks_and_stay_apart(n: int) -> None:
    uavs = tuple(UavState(i, 0.0, 150.0, 200.0 + 1600.0 * i / n, 0.0, 22.0) for i in range(n))
    planner = Sat2Planner(Sat2Params(), np.random.default_rng(0))
    plan = planner.plan(_snapshot([], uavs))
    assert len(plan.uavs) == n
    blocks = [set(s.nodes) for s in plan.stages if s.name == "mpctsp"]
    assert len(blocks) == n
    assert all(not (a & b) for a, b in itertools.combinations(blocks, 2))  # each block once
    sep = plan.term("separation_m")
    assert sep is not None and sep >= Sat2Params().min_separation_m
    assert plan.stats.status != "fallback", plan.stats.message


def test_uavs_planned_onto_each_other_are_kept_apart_by_the_ocp() -> None:
    uavs = (
        UavState(0, 0.0, 1000.0, 800.0, 0.0, 22.0),
        UavState(1, 0.0, 1000.0, 860.0, 0.0, 22.0),  # 60 m beside, same heading
    )
    params = Sat2Params(min_separation_m=150.0, ocp_time_s=5.0, time_budget_s=20.0)
    plan = Sat2Planner(params, np.random.default_rng(0)).plan(_snapshot([], uavs))
    ocp = [s for s in plan.stages if s.name == "ocp"]
    assert ocp and ocp[0].stats.status in ("optimal", "feasible", "time_limit")
    # the start is closer than the separation; what matters is that the paths part
    a, b = (np.array(u.path) for u in plan.uavs)
    n = min(len(a), len(b))
    assert np.hypot(*(a[5:n] - b[5:n]).T).min() >= 100.0


def test_the_belief_is_cleared_by_the_fov_and_refills_by_motion() -> None:
    blocks = Blocks.for_area(AREA, 200.0, 4)
    belief = SearchBelief(blocks.belief_grid(AREA, 3.0, 5), 200.0, 10.0)
    belief.reset(0.0, 5)
    uav = np.array([[1100.0, 800.0]])
    belief.advance(0.0, [(0.0, uav)], 5.0)
    mass = belief.cell_mass
    assert mass.sum() == pytest.approx(5.0)
    d = np.hypot(*(belief.grid.centres_m - uav[0]).T)
    assert mass[d < 150.0].max() < 1e-12  # seen: nothing can be there
    assert mass[d > 300.0].min() > 0.0
    belief.advance(200.0, [], 5.0)  # objects at up to 3 m/s move in
    assert belief.cell_mass[d < 150.0].min() > 0.2 * mass[d > 300.0].mean()


def test_a_lost_track_is_searched_for_where_it_may_be() -> None:
    grid = BeliefGrid.for_area(AREA, 24, 16, 3.0, 5)
    belief = SearchBelief(grid, 200.0)
    belief.reset(0.0, 0)
    belief.add_track(_track(3, (500.0, 400.0), (0.0, 0.0), var=150.0**2))
    belief.normalise(1.0)
    mass = belief.cell_mass
    near = np.hypot(*(grid.centres_m - [500.0, 400.0]).T) < 200.0
    assert mass.sum() == pytest.approx(1.0) and mass[near].sum() > 0.5


def _brute_order(uav, s0, v, due):
    best = None
    for perm in itertools.permutations(range(len(s0))):
        p, t, late = np.array(uav, dtype=float), 0.0, 0.0
        for i in perm:
            hit = intercept(p, t, s0[i], v[i], 22.0, AREA, 150.0)
            t += hit.tau_s
            p = hit.point_m
            late += max(0.0, t - due[i]) ** 2
        key = (round(late, 6), t)
        if best is None or key < best[0]:
            best = (key, perm)
    return best


@pytest.mark.parametrize("seed", range(5))
def test_the_due_order_is_the_least_late_then_the_shortest(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    s0, v = rng.uniform(0, 1600, (n, 2)), rng.uniform(-3, 3, (n, 2))
    due = rng.uniform(20, 200, n)
    uav = rng.uniform(0, 1600, 2)
    got = best_order(uav, s0, v, due, 22.0, AREA, 150.0)
    (late, finish), _ = _brute_order(uav, s0, v, due)
    assert got.lateness_s2 == pytest.approx(late, abs=1e-4)
    assert got.finish_s == pytest.approx(finish, rel=1e-6)


def test_the_trail_is_flyable_and_reaches_its_nodes() -> None:
    nodes = np.array([[800.0, 300.0], [800.0, 900.0], [200.0, 900.0]])
    trail = steer(
        np.array([100.0, 100.0, 0.0]),
        nodes,
        22.0,
        22.0 / 105.8,
        150.0,
        accept_m=105.8,
        pass_m=211.6,
    )
    assert [i for i, _ in trail.visits] == [0, 1, 2]
    assert np.all(np.abs(trail.u_rps) <= 22.0 / 105.8 + 1e-12)
    step = np.hypot(*np.diff(trail.path_xy, axis=0).T)
    assert np.all(step <= 22.0 * 0.5 + 1e-9)


@pytest.mark.slow
def test_a_short_mission_with_three_uavs_flies_and_stays_apart() -> None:
    mission = prepare("sat", "sat", 4, {"uavs": 3, "area_x": 2200}, {}, 120.0)
    result = run_prepared(mission, None)
    assert not math.isnan(result.score_h)
    for plan in result.plans:  # a plan keeps the UAVs apart, or its fallback says it does not
        sep = plan.term("separation_m")
        assert sep is not None
        if plan.stats.status != "fallback":
            assert sep >= Sat2Params().min_separation_m
        elif sep < Sat2Params().min_separation_m:
            assert plan.stats.message.startswith("separation")


def _plans_with_clock(monkeypatch, snapshots: list[WorldSnapshot], speed_up: float):
    """Two planners plan the same snapshots, the second with ``time.perf_counter`` running
    ``speed_up`` times the process's CPU time: a machine that slow (a loaded host) for every
    wall-clock check, and deterministic, unlike the wall clock itself."""
    free = Sat2Planner(Sat2Params(), np.random.default_rng(0))
    free_plans = [free.plan(s) for s in snapshots]
    cpu = time.process_time
    monkeypatch.setattr(time, "perf_counter", lambda: speed_up * cpu())
    slow = Sat2Planner(Sat2Params(), np.random.default_rng(0))
    return free_plans, [slow.plan(s) for s in snapshots]


def _tracking_snapshots() -> list[WorldSnapshot]:
    tracks = [
        _track(0, (600.0, 500.0), (1.0, 0.0), var=16000.0),
        _track(1, (1500.0, 1200.0), (-2.0, 1.0), var=9000.0),
        _track(2, (1900.0, 300.0), (0.0, -2.5), var=40000.0),
    ]
    return [_snapshot(tracks, t_s=0.0), _snapshot(tracks[:2], t_s=40.0)]


def _side_by_side_snapshots() -> list[WorldSnapshot]:
    """Two UAVs 60 m apart on the same heading: the OCP must part them."""
    uavs = (
        UavState(0, 0.0, 1000.0, 800.0, 0.0, 22.0),
        UavState(1, 0.0, 1000.0, 860.0, 0.0, 22.0),
    )
    return [_snapshot([], uavs)]


@pytest.mark.parametrize("snapshots", [_tracking_snapshots, _side_by_side_snapshots])
def test_a_replan_is_decided_by_its_work_limits_not_the_machines_speed(
    monkeypatch, snapshots
) -> None:
    free, slow = _plans_with_clock(monkeypatch, snapshots(), speed_up=5.0)
    for a, b in zip(free, slow, strict=True):
        assert [s.stats.status for s in b.stages] == [s.stats.status for s in a.stages]
        assert "time_limit" not in {s.stats.status for s in b.stages}
        assert [s.nodes for s in b.stages] == [s.nodes for s in a.stages]
        for ua, ub in zip(a.uavs, b.uavs, strict=True):
            np.testing.assert_array_equal(np.array(ub.path), np.array(ua.path))
