"""The sat scenario with several UAVs: one UAV exactly as Table 5.1, N UAVs one band each, and
counts it cannot place refused in one line with exit status 2."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from sat_replay.errors import ParameterError
from sat_replay.mission.world import rng_stream
from sat_replay.scenarios import get_scenario

SAT = get_scenario("sat")


def _world(**overrides):
    return SAT.build(SAT.resolve(overrides), rng_stream(3, "world"))


def test_one_uav_is_table_5_1_and_the_targets_do_not_depend_on_the_count() -> None:
    one = _world()
    assert [(u.x_m, u.y_m, u.heading_rad) for u in one.uavs] == [(150.0, 200.0, 0.0)]
    four = _world(uavs=4)
    np.testing.assert_array_equal(one.target_states, four.target_states)


@pytest.mark.parametrize("n", [2, 3, 4, 8])
def test_n_uavs_start_one_band_apart(n: int) -> None:
    starts = _world(uavs=n).uavs
    assert len(starts) == n
    ys = [u.y_m for u in starts]
    band = 1600.0 / n
    assert np.allclose(np.diff(ys), band)
    assert all(k * band < y < (k + 1) * band for k, y in enumerate(ys))
    assert all((u.x_m, u.heading_rad) == (150.0, 0.0) for u in starts)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"uavs": "0"}, r"'uavs' must be in \[1, 8\], got '0'"),
        ({"uavs": "9"}, r"'uavs' must be in \[1, 8\], got '9'"),
        ({"uavs": "2.5"}, "'uavs'"),
        ({"uavs": "6", "area_y": "1000"}, "places at most 5 UAVs 200 m apart, got 6"),
        ({"uavs": "3", "start_separation_m": "600"}, "places at most 2 UAVs 600 m apart, got 3"),
    ],
)
def test_counts_it_cannot_place_are_refused(overrides: dict[str, str], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        SAT.resolve(overrides)


@pytest.mark.parametrize("sets", [["uavs=0"], ["uavs=9"], ["uavs=7", "area_y=1000"]])
def test_the_cli_refuses_in_one_line_with_status_2(sets: list[str], tmp_path) -> None:
    out = tmp_path / "x.mcap"
    argv = [sys.executable, "-m", "sat_replay", "simulate", "sat", "--out", str(out)]
    argv += [part for item in sets for part in ("--set", item)]
    proc = subprocess.run(argv, capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'uavs'" in lines[0], proc.stderr
    assert not out.exists()
