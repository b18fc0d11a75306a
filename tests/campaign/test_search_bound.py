"""tools.search_bound: the perfect searcher's found-time bound against a Monte Carlo of a
boustrophedon sweep of a disc FOV (lanes 2 r apart, no turns, objects static and uniform)."""

from __future__ import annotations

import numpy as np
import pytest

from tools.search_bound import perfect_search_bound

X_M, Y_M, R_M, U_MPS = 1600.0, 1600.0, 200.0, 22.0


def _swept_found_time_bound(duration_s: float, n: int = 40_000) -> tuple[float, float]:
    """(mean of (T - t_first)+ / T, its standard error) over uniform static objects, the UAV
    flying lane k at y = (2k + 1) r, eastward on even lanes and westward on odd ones."""
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0.0, X_M, n), rng.uniform(0.0, Y_M, n)
    lane = np.floor(y / (2.0 * R_M))
    reach = np.sqrt(R_M**2 - (y - (2.0 * lane + 1.0) * R_M) ** 2)  # the disc's leading edge
    along = np.where(lane % 2 == 0, x, X_M - x)
    t_first = (lane * X_M + np.maximum(along - reach, 0.0)) / U_MPS
    kept = np.maximum(duration_s - t_first, 0.0) / duration_s
    return float(kept.mean()), float(kept.std() / np.sqrt(n))


@pytest.mark.parametrize("duration_s", [600.0, 200.0], ids=["area-covered", "area-not-covered"])
def test_the_bound_is_the_sweep_of_a_disc_to_its_first_fov(duration_s: float) -> None:
    bound, cover_s = perfect_search_bound(X_M * Y_M, R_M, U_MPS, duration_s)
    assert (cover_s < duration_s) == (duration_s == 600.0)
    swept, se = _swept_found_time_bound(duration_s)
    # The sweep starts at the area's edge (half its first disc outside), so it sits a little
    # below the bound, which counts the whole first disc as seen at the start.
    assert swept <= bound + 3 * se
    assert swept == pytest.approx(bound, abs=0.03)


def test_more_uavs_sweep_faster_and_the_bound_saturates() -> None:
    one, cover_one = perfect_search_bound(X_M * Y_M, R_M, U_MPS, 600.0)
    two, cover_two = perfect_search_bound(X_M * Y_M, R_M, U_MPS, 600.0, uavs=2)
    assert cover_two == pytest.approx(cover_one / 2)
    assert one < two < 1.0
    assert perfect_search_bound(X_M * Y_M, R_M, U_MPS, 1e9)[0] == pytest.approx(1.0)
