"""The World guards every loop: whatever builds it, a world that passes has bounded work."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sat_replay.errors import ParameterError
from sat_replay.mission.world import MAX_STEPS, World, WorldError, rng_stream
from sat_replay.scenarios import get_scenario
from sat_replay.types import Area


@pytest.fixture(scope="module")
def world() -> World:
    spec = get_scenario("sat")
    return spec.build(spec.resolve({}), rng_stream(0, "world"))


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"dt_s": 1e-9}, "at most 1000000 steps"),
        ({"dt_s": float("nan")}, "dt_s must be > 0"),
        ({"duration_s": float("nan")}, "duration_s >= 0"),
        ({"duration_s": -1.0}, "duration_s >= 0"),
        ({"fov_radius_m": 0.0}, "fov_radius_m must be a positive number"),
        ({"speed_mps": float("nan")}, "speed_mps"),
        ({"fov_radius_m": 0.5}, "cells (at most"),
        ({"area": Area(0.0, 0.0, float("nan"), 10.0)}, "finite rectangle"),
        ({"r": np.zeros((2, 2))}, "positive definite"),
        ({"q_filter": np.full((4, 4), np.inf)}, "must be finite"),
    ],
)
def test_a_world_no_mission_can_fly_is_refused(world: World, changes: dict, words: str) -> None:
    with pytest.raises(WorldError, match="world: .*" + words.replace("(", r"\(")):
        replace(world, **changes)


def test_an_open_ended_world_is_a_live_mission_recorded_until_stopped(world: World) -> None:
    assert replace(world, duration_s=float("inf")).duration_s == float("inf")


def test_a_scenario_is_refused_more_steps_than_a_mission_may_have() -> None:
    spec = get_scenario("sat")
    with pytest.raises(ParameterError, match="'dt_s' must be at least duration_s"):
        spec.resolve({"duration_s": "86400", "dt_s": str(86400 / (MAX_STEPS + 1))})
    assert spec.resolve({"duration_s": "86400", "dt_s": "0.1"}).dt_s == 0.1
