"""The SaT plug-in: every stage of Fig. 5.4 recorded, the special cases, fallbacks, and a short
end-to-end mission of the Table 5.1 scenario."""

from __future__ import annotations

import math
import signal

import numpy as np
import pytest

from planners.base import PlannerParameterError
from planners.sat import planner as planner_module
from planners.sat.params import SatParams
from planners.sat.planner import SatPlanner
from sat_replay import stop
from sat_replay.mission.loop import MissionLoop
from sat_replay.mission.run import resolve_planner_params
from sat_replay.mission.world import rng_stream
from sat_replay.observers.probability_map import default_probability
from sat_replay.scenarios import get_scenario
from sat_replay.scenarios.sat import Q_TABLE_5_1
from sat_replay.sim.simulator import SimulatedSource
from sat_replay.types import (
    Area,
    Plan,
    ProbabilityGrid,
    TrackEstimate,
    UavState,
    WorldSnapshot,
)
from tests.support.snapshots import snapshot_models

AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
STAGES = ["object_nodes", "mpctsp", "traversal", "trail", "ocp"]


def _track(target_id: int, xy, v) -> TrackEstimate:
    P = np.diag([5.0, 5.0, 0.05, 0.05])
    return TrackEstimate(target_id, (*xy, *v), tuple(P.ravel()))


def term(plan: Plan, name: str) -> float:
    value = plan.term(name)
    assert value is not None, f"plan has no term {name!r}"
    return value


def _snapshot(tracks, seed: int = 0, t_s: float = 120.0, q=Q_TABLE_5_1) -> WorldSnapshot:
    rng = np.random.default_rng(seed)
    p0 = default_probability(88, 5 - len(tracks))
    values = tuple((p0 * rng.uniform(0.05, 1.0, 88)).tolist())
    return WorldSnapshot(
        t_s=t_s,
        uavs=(UavState(0, t_s, 400.0, 300.0, 0.5, 22.0),),
        tracks=tuple(tracks),
        nvp=(),
        grid=ProbabilityGrid(t_s, 0.0, 0.0, 200.0, 11, 8, values),
        area=AREA,
        **snapshot_models(q=q),
    )


@pytest.fixture(scope="module")
def planner() -> SatPlanner:
    return SatPlanner(
        SatParams(time_budget_s=6.0, pctsp_time_s=1.0, ocp_time_s=2.0), np.random.default_rng(0)
    )


CASES = {
    "no_object": [],
    "one_object": [_track(3, (1500.0, 900.0), (1.0, -0.5))],
    "three_objects": [
        _track(0, (1500.0, 900.0), (1.0, -0.5)),
        _track(1, (300.0, 1300.0), (-2.0, 0.5)),
        _track(2, (1900.0, 200.0), (0.5, 2.0)),
    ],
}


@pytest.mark.parametrize("case", list(CASES))
def test_plan_records_every_stage(planner: SatPlanner, case: str) -> None:
    tracks = CASES[case]
    plan = planner.plan(_snapshot(tracks))
    assert plan.stats.status != "fallback", plan.stats.message
    assert [s.name for s in plan.stages] == STAGES
    by = {s.name: s for s in plan.stages}
    assert set(by["object_nodes"].nodes) == {t.target_id for t in tracks}
    for t in tracks:
        assert plan.term(f"t_ideal.{t.target_id}") is not None
        assert plan.term(f"t_visit.{t.target_id}") is not None
    assert by["mpctsp"].stats.status in ("optimal", "time_limit", "feasible")
    assert by["mpctsp"].stats.gap >= 0.0 or math.isnan(by["mpctsp"].stats.gap)
    assert term(plan, "prize") <= term(plan, "prize_bound") + 1e-9
    # the cycle's cells are cell nodes (negative ids) and every object is on it
    assert {i for i in by["mpctsp"].nodes if i >= 0} == {t.target_id for t in tracks}
    uav = plan.uavs[0]
    assert sorted(uav.order) == sorted(t.target_id for t in tracks)
    path = np.array(uav.path)
    assert path.shape[0] >= 40  # the OCP path every 2 s over 100 s
    np.testing.assert_allclose(path[0], [400.0, 300.0], atol=1e-6)
    np.testing.assert_allclose(np.array(by["ocp"].path), path)
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= 2.0 * 22.0 + 1e-6)
    assert plan.term("mu") == pytest.approx(6.0 / 88)  # (5.34)
    assert term(plan, "d_max_m") >= term(plan, "d_tsp_m")


def test_no_time_left_falls_back_and_names_the_stage() -> None:
    tight = SatPlanner(SatParams(time_budget_s=0.2, ocp_time_s=2.0), np.random.default_rng(0))
    plan = tight.plan(_snapshot(CASES["three_objects"]))
    assert plan.stats.status == "fallback"
    assert plan.stats.message.startswith("mpctsp")
    assert len(plan.uavs[0].path) >= 2  # the last good stage: the object nodes


def test_a_stop_request_skips_the_stages_not_yet_begun(
    planner: SatPlanner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C during the mPCTSP: the trail and the OCP (0.6 s and more of a replan) are not
    started, so the mission ends within a second."""
    solve = planner_module.solve_prize_cycle

    def solve_then_signal(*args: object, **kwargs: object) -> object:
        result = solve(*args, **kwargs)  # type: ignore[arg-type]
        stop.request(signal.SIGINT)  # as if it came during the solve
        return result

    monkeypatch.setattr(planner_module, "solve_prize_cycle", solve_then_signal)
    try:
        plan = planner.plan(_snapshot(CASES["three_objects"]))
    finally:
        stop.reset()
    assert [s.name for s in plan.stages] == ["object_nodes", "mpctsp", "traversal"]
    assert plan.stages[-1].stats.status == "failed"
    assert plan.stages[-1].stats.message == "stopped by SIGINT"
    assert plan.stats.status == "fallback"
    assert plan.stats.message.startswith("traversal: stopped by SIGINT")


@pytest.mark.slow
def test_warm_start_keeps_the_previous_cycle(planner: SatPlanner) -> None:
    snap = _snapshot(CASES["three_objects"], seed=4)
    first = planner.plan(snap)
    again = planner.plan(snap)
    assert term(again, "prize") >= term(first, "prize") - 1e-9


def test_theorem_1_takes_the_filters_process_noise_from_the_snapshot(planner: SatPlanner) -> None:
    tracks = CASES["one_object"]
    calm = term(planner.plan(_snapshot(tracks)), "t_ideal.3")
    noisy = term(planner.plan(_snapshot(tracks, q=10 * Q_TABLE_5_1)), "t_ideal.3")
    assert noisy < calm  # a noisier filter loses the object sooner (Theorem 1)


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(PlannerParameterError, match="no parameter 'unknown'"):
        SatParams.parse({"unknown": 1.0})
    with pytest.raises(PlannerParameterError, match="'ocp_dt_s' must be at most t_end_s"):
        SatParams(t_end_s=10.0, ocp_dt_s=20.0)


def test_event_based_replanning_cuts_the_path_after_the_first_visit() -> None:
    p = SatPlanner(
        SatParams(event_based=True, time_budget_s=6.0, ocp_time_s=2.0), np.random.default_rng(0)
    )
    assert p.replan_period_s == pytest.approx(40.0)
    plan = p.plan(_snapshot([_track(0, (900.0, 500.0), (0.0, 0.0))]))
    t_visit = term(plan, "t_visit.0")
    assert len(plan.uavs[0].path) * 2.0 < t_visit + 20.0


def run_mission(seed: int, duration_s: float, **planner_params) -> tuple:
    spec = get_scenario("sat")
    world = spec.build(spec.resolve({"duration_s": duration_s}), rng_stream(seed, "world"))
    params = resolve_planner_params(SatParams, world.planner_params, planner_params)
    planner = SatPlanner(params, rng_stream(seed, "planner"))
    loop = MissionLoop(world, SimulatedSource(world, seed), planner, [], "sat", "1.0.0")
    return loop.run(), planner


@pytest.mark.slow
def test_short_mission_runs_without_fallbacks_and_scores() -> None:
    result, _planner = run_mission(1, 200.0)
    assert result.replans >= 5  # every 40 s (5.6.7)
    assert result.fallbacks <= result.replans // 5  # most replans without a fallback
    assert 0.0 <= result.score_h <= 1.0
    for plan in result.plans:
        assert [s.name for s in plan.stages][:2] == ["object_nodes", "mpctsp"]


def test_a_stage_that_raises_falls_back_to_the_previous_stage(
    planner: SatPlanner, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise IndexError("boom")

    monkeypatch.setattr("planners.sat.planner.simulate_trail", broken)
    plan = planner.plan(_snapshot(CASES["three_objects"]))
    assert plan.stats.status == "fallback"
    assert plan.stats.message.startswith("trail: unexpected IndexError: boom")
    by = {s.name: s for s in plan.stages}
    assert by["trail"].stats.status == "failed" and "ocp" not in by
    np.testing.assert_allclose(np.array(plan.uavs[0].path), np.array(by["traversal"].path))
