"""What the two prize-collecting branch-and-cuts share (one vehicle,
:mod:`planners.routing.pctsp.branch_cut`; several, :mod:`planners.routing.team.branch_cut`):
the cutting-plane loop at each node (solve the LP, separate, add the violated rows, until none
is found, the bound stalls or the rounds run out), the node target of the incumbent, and the
deadline, which a stop request (Ctrl-C, SIGTERM) ends as time would."""

from __future__ import annotations

import math
import time
from typing import Generic, Protocol, TypeVar

import numpy as np

from sat_replay import stop

INTEGRAL_TOL = 1e-6
CUT_TOL = 1e-6
MAX_ROUNDS_ROOT = 80
EXACT_ROUNDS_NODE = 2
"""Rounds of a node below the root with exact separation; the heuristic one after them."""
MAX_ROUNDS_NODE = 20
MAX_LOGICAL = 300
MAX_GSECS = 30
"""Exact separation: subtour sets per round."""
STALL_ROUNDS = 5
STALL_REL = 2e-4
HEURISTIC_EVERY = 8


class LpPoint(Protocol):
    @property
    def status(self) -> str: ...
    @property
    def values(self) -> np.ndarray | None: ...
    @property
    def objective(self) -> float: ...


ResultT = TypeVar("ResultT", bound=LpPoint)
ResultT_co = TypeVar("ResultT_co", bound=LpPoint, covariant=True)
RowT = TypeVar("RowT")


class CutLp(Protocol[ResultT_co, RowT]):
    def solve(self, time_limit_s: float) -> ResultT_co: ...
    def add_rows(self, rows: list[RowT]) -> None: ...


class CutLoopSearch(Generic[ResultT, RowT]):
    """A branch-and-cut's bookkeeping: ``lp``, ``deadline`` (``time.perf_counter``), the
    incumbent's ``best_z`` with ``abs_tol`` and ``rel_gap``, and the counters; a search gives
    its own separation (:meth:`_separate`)."""

    lp: CutLp[ResultT, RowT]
    deadline: float
    best_z: float
    abs_tol: float
    rel_gap: float
    lp_solves: int
    cuts: int

    def _separate(self, values: np.ndarray, exact: bool) -> list[RowT]:
        raise NotImplementedError

    def _remaining(self) -> float:
        """Seconds to the deadline; none once a stop is requested, which ends the search,
        between LP rounds, as the deadline would."""
        if stop.requested():
            return 0.0
        return self.deadline - time.perf_counter()

    def _target(self) -> float:
        """A node is worth exploring only if its LP value is below this."""
        if not math.isfinite(self.best_z):
            return self.best_z
        return self.best_z - max(self.abs_tol, self.rel_gap * abs(self.best_z))

    @staticmethod
    def _fractional(values: np.ndarray) -> np.ndarray:
        return np.flatnonzero(np.abs(values - np.round(values)) > INTEGRAL_TOL)

    def _cut_loop(self, root: bool) -> ResultT | None:
        """Solve, separate, repeat. None: out of time."""
        history: list[float] = []
        limit = MAX_ROUNDS_ROOT if root else MAX_ROUNDS_NODE
        rounds = 0
        while True:
            if self._remaining() <= 0:
                return None
            res = self.lp.solve(self._remaining())
            self.lp_solves += 1
            if res.status == "time_limit":
                return None
            if res.status != "optimal" or res.values is None:
                return res
            if not root and res.objective >= self._target():
                return res
            integral = self._fractional(res.values).size == 0
            if rounds >= limit and not integral:
                return res
            history.append(res.objective)
            if not integral and _stalled(history):
                return res
            exact = root or integral or rounds < EXACT_ROUNDS_NODE
            rows = self._separate(res.values, exact)
            if not rows:
                return res
            self.lp.add_rows(rows)
            self.cuts += len(rows)
            rounds += 1


def _stalled(history: list[float]) -> bool:
    if len(history) <= STALL_ROUNDS:
        return False
    old, new = history[-1 - STALL_ROUNDS], history[-1]
    return new - old < STALL_REL * max(1e-3, abs(new))
