"""What the two prize-collecting branch-and-cuts share (one vehicle,
:mod:`planners.routing.pctsp.branch_cut`; several, :mod:`planners.routing.team.branch_cut`):
the cutting-plane loop at each node (solve the LP, separate, add the violated rows, until none
is found, the bound stalls or the rounds run out), the best-first search over the nodes, the
node target of the incumbent, and the deadline, which a stop request (Ctrl-C, SIGTERM) ends as
time would."""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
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

Decision = tuple[int, float, float]
"""A branching decision: a column and its (lower, upper) bounds below the node."""


@dataclass(order=True)
class SearchNode:
    """An open node: its parent's LP bound, then the deeper and the older first."""

    bound: float
    neg_depth: int
    seq: int
    decisions: tuple[Decision, ...] = field(compare=False)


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
    nodes: int
    base_lo: np.ndarray
    base_hi: np.ndarray

    def _separate(self, values: np.ndarray, exact: bool) -> list[RowT]:
        raise NotImplementedError

    def _apply(self, decisions: tuple[Decision, ...]) -> None:
        """Set the LP's column bounds to the root's with ``decisions`` on top."""
        raise NotImplementedError

    def _visit(self, values: np.ndarray, depth: int) -> bool:
        """Offer the LP point (or a heuristic route from it) as incumbent; True if better."""
        raise NotImplementedError

    def _branch(self, values: np.ndarray) -> tuple[int, float] | None:
        """The column to branch on and its value; None: nothing to branch on."""
        raise NotImplementedError

    def _fix_by_reduced_cost(self, z_root: float, rc: np.ndarray, values: np.ndarray) -> None:
        raise NotImplementedError

    def _node_limit(self) -> bool:
        return False

    def _best_first(
        self, root: ResultT, z_root: float, rc_root: np.ndarray, x_root: np.ndarray
    ) -> list[SearchNode]:
        """Branch from the root's LP point, the lowest bound first, until no open node can
        beat the incumbent, or time or the node limit runs out; returns the nodes left open."""
        assert root.values is not None
        heap: list[SearchNode] = []
        seq = 0
        branch = self._branch(root.values)
        if branch is not None and root.objective < self._target():
            seq = self._push(heap, (), branch, root.objective, 1, seq)
        while heap:
            node = heapq.heappop(heap)
            if node.bound >= self._target():
                continue
            if self._remaining() <= 0 or self._node_limit():
                heapq.heappush(heap, node)
                break
            self._apply(node.decisions)
            res = self._cut_loop(root=False)
            self.nodes += 1
            if res is None:
                heapq.heappush(heap, node)
                break
            if res.status != "optimal" or res.values is None or res.objective >= self._target():
                continue
            if self._visit(res.values, -node.neg_depth):
                self._fix_by_reduced_cost(z_root, rc_root, x_root)
            branch = self._branch(res.values)
            if branch is None:
                continue
            depth = -node.neg_depth + 1
            seq = self._push(heap, node.decisions, branch, res.objective, depth, seq)
        return heap

    def _push(
        self,
        heap: list[SearchNode],
        decisions: tuple[Decision, ...],
        branch: tuple[int, float],
        bound: float,
        depth: int,
        seq: int,
    ) -> int:
        col, value = branch
        up = (col, float(math.ceil(value)), float(self.base_hi[col]))
        down = (col, float(self.base_lo[col]), float(math.floor(value)))
        for child in (up, down):  # x = 1 (or y rounded up) first among equal bounds
            if child[1] > child[2]:
                continue
            heapq.heappush(heap, SearchNode(bound, -depth, seq, (*decisions, child)))
            seq += 1
        return seq

    @staticmethod
    def _open_bound(heap: list[SearchNode]) -> float:
        return min((nd.bound for nd in heap), default=math.inf)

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
