"""The loop's observer stage: the NVP it counts down between updates equals Theorem 1 solved
afresh from each covariance, over a whole simulated mission."""

from __future__ import annotations

import numpy as np

from sat_replay.mission.run import prepare, run_prepared
from sat_replay.observers.nvp import necessary_visitation_periods
from sat_replay.types import (
    DetectionSet,
    Event,
    NvpSet,
    Plan,
    ProbabilityGrid,
    TrackSet,
    TruthSet,
    UavState,
)


class EstimateSpy:
    """A sink that keeps what the loop estimated at every estimate time."""

    def __init__(self) -> None:
        self.seen: list[tuple[TrackSet, NvpSet]] = []

    def uav_state(self, state: UavState) -> None: ...
    def scan(self, scan: DetectionSet) -> None: ...
    def truth_scan(self, scan: DetectionSet) -> None: ...
    def truth(self, truth: TruthSet) -> None: ...
    def plan(self, plan: Plan) -> None: ...
    def event(self, event: Event) -> None: ...

    def estimates(self, tracks: TrackSet, grid: ProbabilityGrid | None, nvp: NvpSet) -> None:
        self.seen.append((tracks, nvp))


def test_counted_down_nvp_equals_theorem_1_solved_every_time() -> None:
    mission = prepare("sat", "random", 7, {}, {}, 400.0)
    spy = EstimateSpy()
    run_prepared(mission, None, extra_sinks=(spy,))
    world = mission.world
    compared = overdue = 0
    for tracks, nvp in spy.seen:
        if not tracks.tracks:
            continue
        covs = np.array([tr.covariance_matrix for tr in tracks.tracks])
        direct = necessary_visitation_periods(
            covs, world.q_filter, world.dt_s, world.fov_radius_m, world.nvp_probability
        )
        got = np.array([w.nvp_s for w in nvp.windows])
        assert [w.target_id for w in nvp.windows] == [tr.target_id for tr in tracks.tracks]
        np.testing.assert_allclose(got, direct, rtol=1e-9, atol=1e-6)
        compared += len(got)
        overdue += int(np.sum(direct == 0.0))
    # Enough tracks, and both kinds (counted down and overdue) among them.
    assert compared > 1000 and overdue > 0
