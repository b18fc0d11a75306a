"""The patrol base cases (5.7.2) for one UAV and for several: one band of the area each."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planners.baselines.lanes import bands, rotate_to_nearest
from planners.baselines.lawnmower import LawnmowerPlanner, lawnmower_circuit
from planners.baselines.loop import LoopPlanner, loop_circuit
from planners.baselines.params import LawnmowerParams, LoopParams
from sat_replay.types import Area, UavState, WorldSnapshot
from tests.support.snapshots import snapshot_models

AREA = Area(0.0, 0.0, 2200.0, 1600.0, wrap=True)
PLANNERS = {
    "lawnmower": (LawnmowerPlanner, LawnmowerParams, lawnmower_circuit),
    "loop": (LoopPlanner, LoopParams, loop_circuit),
}


def _snapshot(uavs: tuple[UavState, ...]) -> WorldSnapshot:
    return WorldSnapshot(0.0, uavs, (), (), None, AREA, **snapshot_models())


def _uav(i: int, y: float) -> UavState:
    return UavState(i, 0.0, 150.0, y, 0.0, 22.0)


@pytest.mark.parametrize("name", list(PLANNERS))
def test_one_uav_flies_the_whole_area(name: str) -> None:
    factory, params, circuit = PLANNERS[name]
    uav = _uav(0, 200.0)
    plan = factory(params(), np.random.default_rng(0)).plan(_snapshot((uav,)))
    expected = rotate_to_nearest(circuit(AREA, 400.0, 200.0), uav)
    assert list(plan.uavs[0].waypoints) == expected


@pytest.mark.parametrize("name", list(PLANNERS))
@pytest.mark.parametrize("n", [2, 3, 4])
def test_several_uavs_fly_one_band_each(name: str, n: int) -> None:
    factory, params, _ = PLANNERS[name]
    uavs = tuple(_uav(i, (i + 0.25) * 1600.0 / n) for i in range(n))
    plan = factory(params(), np.random.default_rng(0)).plan(_snapshot(uavs))
    for k, (uav_plan, band) in enumerate(zip(plan.uavs, bands(AREA, n), strict=True)):
        assert uav_plan.uav_id == k
        ys = {w.y_m for w in uav_plan.waypoints}
        assert all(band.y_min_m < y < band.y_max_m for y in ys)
        # the swaths of the band's lanes cover the band's whole height
        lanes = sorted(ys)
        assert lanes[0] - 200.0 <= band.y_min_m + 1e-9 and lanes[-1] + 200.0 >= band.y_max_m - 1e-9
        assert all(b - a <= 400.0 + 1e-9 for a, b in itertools.pairwise(lanes))


def test_bands_split_the_height_evenly() -> None:
    assert bands(AREA, 1) == [AREA]
    four = bands(AREA, 4)
    assert [(b.y_min_m, b.y_max_m) for b in four] == [
        (0, 400),
        (400, 800),
        (800, 1200),
        (1200, 1600),
    ]
    assert all((b.x_min_m, b.x_max_m) == (0.0, 2200.0) for b in four)
