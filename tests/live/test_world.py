"""The live world from a log's parameters: a target scenario's world in its own frame, or placed;
the operating-area world of real detections; the parameters' checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.errors import ParameterError
from sat_replay.importers.virtual_targets import resolve_targets
from sat_replay.live.world import SOURCE, area_params, live_world, resolve
from sat_replay.mission.world import rng_stream
from sat_replay.replay.world_of import world_of
from sat_replay.scenarios import SCENARIOS
from sat_replay.types import Area, GeoOrigin, MissionConfig, ParamValue

ORIGIN = GeoOrigin(78.9235, 11.909)


def config(params: dict[str, ParamValue]) -> MissionConfig:
    return MissionConfig("live", 0, math.inf, "none", "", ORIGIN, params, source=SOURCE)


def scenario_params(track: np.ndarray | None) -> dict[str, ParamValue]:
    params, _ = resolve({})
    setup = resolve_targets("ny-alesund", track, seed=0)
    out = dict(params)
    out.update(setup.params(), speed_mps=22.0, turn_radius_m=105.0)
    out.update(area_params(Area(0, 0, 1, 1)))
    return out


def test_a_target_scenario_in_its_own_frame_is_the_scenario_world() -> None:
    world = world_of(config(scenario_params(None)))
    spec = SCENARIOS["ny-alesund"]
    expected = spec.build(spec.resolve({}), rng_stream(0, "world"))
    assert world.area == expected.area and world.dt_s == expected.dt_s
    assert [k.target_id for k in world.known_tracks] == [0, 1, 2, 3]
    for got, want in zip(world.known_tracks, expected.known_tracks, strict=True):
        np.testing.assert_array_equal(got.mean, want.mean)
        np.testing.assert_array_equal(got.covariance, want.covariance)
    assert world.late_targets[0].t_s == 100.0 and not world.use_probability_map
    assert world.max_turn_rate_rps == pytest.approx(22.0 / 105.0)
    assert math.isinf(world.duration_s) and world.uavs == ()


def test_a_placed_target_scenario_moves_tracks_and_area_together() -> None:
    track = np.array([[-500.0, -500.0], [500.0, 500.0]])
    world = live_world(config(scenario_params(track)))
    means = np.array([k.mean[:2] for k in world.known_tracks])
    assert np.all((means >= -400.0) & (means <= 400.0))  # inside 80 % of the box
    area = world.area
    assert area.x_min_m <= means[:, 0].min() and means[:, 0].max() <= area.x_max_m
    assert area.width_m < 3300.0  # shrunk with the targets


def test_real_detections_fly_over_the_operating_area() -> None:
    params, _ = resolve({"objects": "3", "dt_s": "0.05"})
    params.update(area_params(Area(-800.0, -600.0, 800.0, 600.0)))
    params.update(r_xx_m2=5.0, r_xy_m2=0.0, r_yy_m2=5.0, targets_count=3)
    world = live_world(config(params))
    assert world.area == Area(-800.0, -600.0, 800.0, 600.0)
    assert world.dt_s == 0.05 and world.use_probability_map and world.known_tracks == ()
    assert world.loiter_radius_m == pytest.approx(126.0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"speed": "3"}, "record has no parameter 'speed'"),
        ({"dt_s": "0"}, r"record: parameter 'dt_s' must be in \(0, 1\] s"),
        ({"objects": "-1"}, r"record: parameter 'objects' must be in \[0, 10000\]"),
        ({"speed_mps": "fast"}, "record: parameter 'speed_mps' must be a number"),
    ],
    ids=["unknown", "zero-dt", "negative-objects", "not-a-number"],
)
def test_bad_parameters(overrides: dict[str, str], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        resolve(overrides)
