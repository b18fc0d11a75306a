"""GOSPA's assignment shortcut: when the close pairs are a matching they are taken without
solving the assignment, and the sample is the one the solved assignment gives."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from sat_replay.gospa import gospa
from sat_replay.types import Area

AREA = Area(0.0, 0.0, 2000.0, 1500.0, wrap=True)


def _solved(truth: np.ndarray, tracks: np.ndarray, c_m: float, area: Area | None):  # type: ignore[no-untyped-def]
    """gospa with the assignment always solved (the module's formulas otherwise)."""
    delta = truth[:, None, :] - tracks[None, :, :]
    if area is not None:
        period = np.array([area.width_m, area.height_m])
        delta = delta - period * np.rint(delta / period)
    d = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
    rows, cols = linear_sum_assignment(np.minimum(d, c_m) ** 2.0)
    pairs = [(i, j) for i, j in zip(rows.tolist(), cols.tolist(), strict=True) if d[i, j] < c_m]
    localisation = 0.0
    for i, j in pairs:
        localisation += float(d[i, j] ** 2.0)
    unassigned = len(truth) + len(tracks) - 2 * len(pairs)
    return (localisation + 0.5 * c_m**2.0 * unassigned) ** 0.5, localisation, pairs


@pytest.mark.parametrize("area", [None, AREA], ids=["plane", "wrapping"])
@pytest.mark.parametrize("spread_m", [30.0, 400.0, 3000.0], ids=["crowded", "mixed", "apart"])
def test_the_shortcut_gives_the_solved_assignment(area: Area | None, spread_m: float) -> None:
    rng = np.random.default_rng(int(spread_m))
    matchings = 0
    for _ in range(300):
        truth = rng.uniform(0.0, spread_m, (int(rng.integers(1, 8)), 2))
        tracks = truth[rng.integers(0, len(truth), int(rng.integers(1, 8)))]
        tracks = tracks + rng.normal(0.0, 40.0, tracks.shape)
        c_m = 100.0
        expected = _solved(truth, tracks, c_m, area)
        assert gospa(truth, tracks, c_m, area=area) == expected
        close = expected[2]
        matchings += len({i for i, _ in close}) == len(close)
    assert matchings > 0
