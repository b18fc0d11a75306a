"""Scenario parameters: typed overrides, clear errors, and the thesis tables' values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.errors import ParameterError, ScenarioError
from sat_replay.mission.world import rng_stream
from sat_replay.scenarios import SCENARIOS, get_scenario
from sat_replay.scenarios.base import parse_assignments


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_builds_with_its_defaults(name: str) -> None:
    spec = get_scenario(name)
    world = spec.build(spec.resolve({}), rng_stream(0, "world"))
    assert world.duration_s > 0 and world.dt_s > 0
    assert len(world.target_ids) == world.target_states.shape[0]
    assert -90 <= world.origin.latitude_deg <= 90


def test_sat_is_table_5_1() -> None:
    spec = get_scenario("sat")
    world = spec.build(spec.resolve({"area_x": "1200", "objects": "7"}), rng_stream(3, "world"))
    assert (world.area.width_m, world.area.height_m, world.area.wrap) == (1200.0, 1600.0, True)
    assert len(world.target_ids) == 7
    assert world.speed_mps / world.max_turn_rate_rps == pytest.approx(105.8)
    assert np.all(np.abs(world.target_states[:, 2:]) <= 3.0)
    assert world.uavs[0].x_m == 150.0 and world.uavs[0].y_m == 200.0


def test_tracking_ocp_turn_rate_is_table_4_1() -> None:
    spec = get_scenario("tracking-ocp")
    world = spec.build(spec.resolve({}), rng_stream(0, "world"))
    assert world.max_turn_rate_rps == pytest.approx(9.81 / 22 * math.tan(math.radians(25)))
    assert world.max_turn_rate_rps == pytest.approx(0.208, abs=1e-3)


def test_boat_uavs_option() -> None:
    spec = get_scenario("boat")
    assert len(spec.build(spec.resolve({"uavs": "1"}), rng_stream(0, "world")).uavs) == 1
    for refused in ("2", "4"):
        with pytest.raises(ParameterError, match="'uavs' must be one of 1, 3"):
            spec.resolve({"uavs": refused})


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"nope": "1"}, "no parameter 'nope'"),
        ({"objects": "five"}, "'objects' must be an integer"),
        ({"area_x": "nan"}, "'area_x' must be a finite number"),
        ({"area_x": "99999"}, r"'area_x' must be in \[1000, 2200\] m"),
        ({"duration_s": "-1"}, r"'duration_s' must be in \(0, 86400\] s"),
        ({"wrap": "maybe"}, "'wrap' must be true or false"),
        ({"dt_s": "0.5", "sensor_period_s": "0.1"}, "'sensor_period_s' must be at least dt_s"),
        ({"uav_x_m": "1500", "area_x": "1200"}, "'uav_x_m' must be inside the area"),
    ],
)
def test_bad_overrides_name_the_key(overrides: dict[str, str], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        get_scenario("sat").resolve(overrides)


def test_unknown_scenario_and_malformed_set() -> None:
    with pytest.raises(ScenarioError, match="unknown scenario 'mars'"):
        get_scenario("mars")
    with pytest.raises(ParameterError, match="key=value"):
        parse_assignments(["area_x"])


def test_world_streams_are_independent_and_seeded() -> None:
    a = rng_stream(5, "world").random(3)
    assert np.array_equal(a, rng_stream(5, "world").random(3))
    assert not np.array_equal(a, rng_stream(5, "planner").random(3))
    assert not np.array_equal(a, rng_stream(6, "world").random(3))
