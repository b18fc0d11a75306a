"""Theorem 1 solved once per track update and counted down in between.

Between two measurement updates a track's covariance follows the recursion (5.4b) that the NVP
cubics sum (5.14), so k steps after a solve phi_k(n) = phi_0(n + k): the NVP then is the NVP
solved minus k dt, while that stays >= 0. A track is solved after each update and counted down
after it; an overdue track (NVP 0) stays overdue when its variance cannot fall again (the cubic
is non-decreasing for n >= 0: its n and n^2 coefficients are >= 0, the n^3 one always is), and
is solved afresh otherwise. tests/mission/test_estimator.py checks the result against solving every
time over a whole mission.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from sat_replay.observers.nvp import NvpModel

TrackKey = tuple[int, int]
"""(target id, filter revision): equal keys mean the filter was only predicted in between."""

_MAX_ENTRIES = 4096
_FEW_TRACKS = 8
"""Up to this many tracks to solve go through the float path (NvpModel.periods_of_few)."""


class NvpCountdown:
    def __init__(self, q: np.ndarray, dt_s: float, fov_radius_m: float, probability: float):
        self._model = NvpModel(q, dt_s, fov_radius_m, probability)
        self._solved: dict[TrackKey, tuple[float, float, bool]] = {}
        """key -> (time solved, NVP then, stays 0 until the next update)"""

    def periods(
        self,
        t_s: float,
        keys: Sequence[TrackKey | None],
        covariances: Callable[[list[int]], Sequence[Sequence[float]]],
    ) -> np.ndarray:
        """NVP (s) of each track at ``t_s``; ``covariances(rows)`` gives the covariances of
        the tracks that must be solved, each 16 floats row-major (as ``TrackEstimate``). A None
        key is always solved."""
        periods = np.empty(len(keys))
        todo = []
        for i, key in enumerate(keys):
            solved = self._solved.get(key) if key is not None else None
            if solved is None:
                todo.append(i)
            elif solved[2]:
                periods[i] = 0.0
            elif t_s - solved[0] <= solved[1]:
                periods[i] = solved[1] - (t_s - solved[0])
            else:
                todo.append(i)
        if todo:
            self._solve(t_s, [keys[i] for i in todo], covariances(todo), periods, todo)
        return periods

    def _solve(
        self,
        t_s: float,
        keys: list[TrackKey | None],
        covs: Sequence[Sequence[float]],
        periods: np.ndarray,
        rows: list[int],
    ) -> None:
        few = self._model.periods_of_few(covs) if len(covs) <= _FEW_TRACKS else None
        solved, rising = few if few is not None else self._solve_arrays(covs)
        if len(self._solved) > _MAX_ENTRIES:  # old keys are never asked again
            self._solved.clear()
        for i, key, n, rises in zip(rows, keys, solved, rising, strict=True):
            periods[i] = n
            if key is not None:  # overdue, it stays so while its variance cannot fall
                self._solved[key] = (t_s, n, n == 0.0 and rises)

    def _solve_arrays(self, covs: Sequence[Sequence[float]]) -> tuple[list[float], list[bool]]:
        """(the NVPs, whether each track's cubics are non-decreasing beyond n = 0)."""
        solved, coefficients = self._model.periods(np.array(covs, dtype=float).reshape(-1, 4, 4))
        beyond = coefficients[:, :, 3] >= 0.0
        rising = (coefficients[:, :, 1] >= 0.0) & (coefficients[:, :, 2] >= 0.0)
        return solved.tolist(), np.any(beyond & rising, axis=1).tolist()
