"""Branch-and-cut for the binary TSP formulation (:mod:`planners.routing.tsp.dfj`).

The thesis re-solves the MILP after adding the subtour constraints of each integer solution. HiGHS
1.16 offers no lazy-constraint callback (see :mod:`planners.lp.model`), and interrupting its MIP at
every integer solution with subtours restarts its search each time, so the search is done here on
one warm LP instead:

1. root: the LP over candidate edges (k nearest neighbours + the incumbent's edges); subtour
   constraints (3.13e) separated on the fractional solution (components, then Stoer–Wagner) and
   blossoms, the LP re-solved warm after each round; missing edges priced in until none has a
   negative reduced cost, so the root bound holds over all edges;
2. an LP-guided tour (greedy on the LP values, then 2-opt/Or-opt) may improve the incumbent (also
   every tenth node); a better incumbent prunes more and lets more edges be fixed, while the
   order of the best-first search does not depend on it;
3. reduced-cost fixing against the incumbent: every edge with z_root + rc_e above what a better
   tour may cost is deleted from the LP, every other edge becomes a column (repeated whenever the
   incumbent improves);
4. best-first search, branching on an edge chosen by strong branching among the most fractional,
   with the same separation at every node, so an integral node solution is always a tour; a node
   whose bound reaches the incumbent minus the proof gap is pruned.

With a time limit the best tour is returned with the smallest bound among the open nodes.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from planners.lp.model import LpOutcome
from planners.routing.subtours import SupportGraph, separate_subtour_sets
from planners.routing.tsp.blossom import separate_blossoms
from planners.routing.tsp.bounds import ProofRule
from planners.routing.tsp.dfj import (
    DfjRelaxation,
    HandleRow,
    candidate_edges,
    cycles_of,
    subtour_handle,
)
from planners.routing.tsp.heuristics import (
    greedy_edge_tour,
    iterated_local_search,
    local_search,
    tour_length,
)
from sat_replay import stop

_INTEGRAL_TOL = 1e-6
_FIX_MARGIN = 1e-6  # reduced-cost fixing must clear its target by this (relative)
_TAIL_ROUNDS = 3  # blossom rounds stop when the bound rose less than _TAIL_REL over these
_TAIL_REL = 1e-5
_MAX_CUT_ROUNDS = 50
STRONG_CANDIDATES = 5
PURGE_AGE = 30
ILS_ROOT_GAP = 0.01  # after the root, an iterated local search if (UB − z_root)/UB exceeds this

Decision = tuple[int, int, float]  # edge (i, j), i < j, fixed to the value


@dataclass
class SearchOutcome:
    tour: np.ndarray
    length: float
    bound: float
    optimal: bool
    status: str
    rounds: int = 0
    cuts: int = 0
    nodes: int = 0


@dataclass(order=True)
class _Node:
    bound: float
    neg_depth: int
    seq: int
    decisions: tuple[Decision, ...] = field(compare=False)


class BranchAndCut:
    """One TSP search over the distance matrix ``d``; ``run`` returns a :class:`SearchOutcome`."""

    def __init__(self, d: np.ndarray, start_tour: np.ndarray, deadline: float, solver: str) -> None:
        self.d = d
        self.n = int(d.shape[0])
        self.rule = ProofRule.for_matrix(d)
        self.deadline = deadline
        self.best_tour = start_tour
        self.best_len = tour_length(d, start_tour)
        self.relax = DfjRelaxation(d, candidate_edges(d, start_tour), solver)
        self.rounds = 0
        self.cuts = 0
        self.nodes = 0
        self._lo = np.zeros(self.relax.n_cols)  # bounds now set in the solver
        self._hi = np.ones(self.relax.n_cols)
        self._root_z = -math.inf
        self._root_rc: np.ndarray | None = None
        self._stale_fixing = False
        self._timed_out = False  # the deadline was reached (or a solve stopped on it)
        self._row_age = np.zeros(0, dtype=int)

    # --- bookkeeping -------------------------------------------------------------------------
    def _remaining_s(self) -> float:
        """Seconds to the deadline; none once a stop is requested (Ctrl-C, SIGTERM), which
        ends the search, between LP rounds, as the deadline would."""
        left = 0.0 if stop.requested() else self.deadline - time.perf_counter()
        if left <= 0:
            self._timed_out = True
        return left

    def _target(self) -> float:
        """A node is worth exploring only if its bound is below this."""
        return self.best_len - self.rule.gap(self.best_len)

    def _offer(self, tour: np.ndarray) -> None:
        length = tour_length(self.d, tour)
        if length < self.best_len - 1e-12 * max(1.0, abs(length)):
            self.best_tour, self.best_len = tour, length
            self._stale_fixing = True  # fix again before the next node (not mid-node)

    def _sync_bounds(self) -> None:
        """Columns were added or deleted: the solver has [0, 1] on new ones."""
        extra = self.relax.n_cols - self._lo.size
        if extra > 0:
            self._lo = np.r_[self._lo, np.zeros(extra)]
            self._hi = np.r_[self._hi, np.ones(extra)]

    def _apply(self, decisions: tuple[Decision, ...]) -> bool:
        """Set the node's bounds; False if a decision fixes to 1 an edge deleted by fixing."""
        lo = np.zeros(self.relax.n_cols)
        hi = np.ones(self.relax.n_cols)
        for i, j, value in decisions:
            col = int(self.relax.col_index[i, j])
            if col < 0:
                if value > 0.5:
                    return False
                continue
            lo[col] = hi[col] = value
        changed = np.flatnonzero((lo != self._lo) | (hi != self._hi))
        self.relax.model.set_col_bounds(changed, lo[changed], hi[changed])
        self._lo, self._hi = lo, hi
        return True

    # --- cutting planes ----------------------------------------------------------------------
    def _cut_loop(self, prune: bool) -> LpOutcome | None:
        """Solve the LP, add violated subtour rows (3.13e), then blossoms, repeat (at most
        _MAX_CUT_ROUNDS solves). Returns the last LP, which matches the rows now in the model
        (None when out of time); stops early once the bound reaches the target."""
        history: list[float] = []
        lp: LpOutcome | None = None
        for round_no in range(_MAX_CUT_ROUNDS):
            if self._remaining_s() <= 0:
                return None
            lp = self.relax.model.solve_lp(self._remaining_s())
            self.rounds += 1
            if lp.status == "time_limit":
                self._timed_out = True
                return None
            if lp.status != "optimal" or lp.x is None:
                return lp
            if prune and lp.objective >= self._target():
                return lp
            if round_no == _MAX_CUT_ROUNDS - 1:
                return lp  # no more rows: the caller's reduced costs need this LP's rows
            history.append(lp.objective)
            graph = SupportGraph.from_edges(self.n, self.relax.cols, lp.x)
            rows = [subtour_handle(self.n, vs.nodes) for vs in separate_subtour_sets(graph, 0)]
            if not rows and not _tailing(history):
                rows = [HandleRow(b.handle, b.teeth, b.rhs) for b in separate_blossoms(graph)]
            if not rows:
                return lp
            self.relax.add_rows(rows)
            self.cuts += len(rows)
        return lp

    def _age_rows(self) -> None:
        """Row purging: a cut row whose slack stayed basic (inactive) after PURGE_AGE node LPs
        in a row is deleted; it is separated again if it is ever violated. Keeps the LP small."""
        inactive = self.relax.model.inactive_rows()
        if inactive is None:
            return
        cuts = inactive[self.n :]
        self._row_age = np.r_[self._row_age, np.zeros(cuts.size - self._row_age.size, dtype=int)]
        self._row_age = np.where(cuts, self._row_age + 1, 0)
        old = np.flatnonzero(self._row_age >= PURGE_AGE)
        if old.size:
            self.relax.drop_rows(old)
            self._row_age = np.delete(self._row_age, old)

    def _root(self) -> LpOutcome | None:
        """Cut and price until the LP over the columns is optimal over all edges."""
        while True:
            lp = self._cut_loop(prune=False)
            if lp is None or lp.x is None:
                return None
            added = self.relax.price(lp, limit=max(50, self.n))
            self._sync_bounds()
            if added == 0:
                return lp

    def _lp_tour(self, lp: LpOutcome) -> None:
        """Greedy on the LP support by decreasing value, then on the other columns, then
        2-opt/Or-opt around the edges the LP did not suggest."""
        assert lp.x is not None
        cols = self.relax.cols
        order = np.lexsort((self.d[cols[:, 0], cols[:, 1]], -lp.x))
        support = order[lp.x[order] > 1e-6]
        tour = greedy_edge_tour(self.d, cols[support], pool=cols)
        nxt = np.roll(tour, -1)
        col = self.relax.col_index[tour, nxt]
        suggested = (col >= 0) & (lp.x[np.maximum(col, 0)] > 0.5)
        active = np.unique(np.r_[tour[~suggested], nxt[~suggested]])
        self._offer(local_search(self.d, tour, active_nodes=active))

    def _fix(self) -> None:
        """Reduced-cost fixing with the root LP: every edge with z + rc ≤ target becomes a
        column, the others are deleted. Valid for tours shorter than the target because the
        root LP is optimal over all edges."""
        if self._root_rc is None:
            return
        self._stale_fixing = False
        margin = max(_FIX_MARGIN * max(1.0, abs(self._target())), 2.0 * self.relax.dual_error)
        keep = self._root_z + self._root_rc <= self._target() + margin
        self.relax.add_edges(self.relax.missing_edges(keep))
        self._sync_bounds()
        cols = self.relax.cols
        out = np.flatnonzero(~keep[cols[:, 0], cols[:, 1]])
        if out.size:
            self.relax.drop_edges(out)
            self._lo, self._hi = np.delete(self._lo, out), np.delete(self._hi, out)

    # --- search ------------------------------------------------------------------------------
    def run(self) -> SearchOutcome:
        root = self._root()
        if root is None or root.x is None:
            return self._outcome(-math.inf, -math.inf)
        self._root_z = root.objective
        self._root_rc = self.relax.reduced_costs(root)
        self._lp_tour(root)
        if self.best_len - root.objective > ILS_ROOT_GAP * self.best_len:
            kicks = min(self.n, 100)
            better = iterated_local_search(self.d, self.best_tour, kicks, np.random.default_rng(0))
            self._offer(better)
        self._fix()
        heap = [_Node(root.objective, 0, 0, ())]
        unresolved: list[_Node] = []  # nodes whose LP failed: their bound stays in the result
        seq = 1
        while heap:
            node = heapq.heappop(heap)
            if node.bound >= self._target():
                continue
            if self._remaining_s() <= 0:
                heapq.heappush(heap, node)
                break
            if self._stale_fixing:
                self._fix()
            if not self._apply(node.decisions):
                continue
            lp = self._cut_loop(prune=True)
            self.nodes += 1
            if lp is not None and lp.status == "optimal":
                self._age_rows()
            if lp is None:
                heapq.heappush(heap, node)
                break
            if lp.status == "infeasible" or (lp.x is not None and lp.objective >= self._target()):
                continue
            if lp.status != "optimal" or lp.x is None:  # solver failure: the node stays open
                unresolved.append(node)
                continue
            x = lp.x
            if np.abs(x - np.round(x)).max() < _INTEGRAL_TOL:
                cycles = cycles_of(self.n, self.relax.cols[x > 0.5])
                if len(cycles) == 1:  # the usual case: separation left no subtour
                    self._offer(cycles[0])
                else:  # the cut loop ran out of rounds: cut these subtours, visit again
                    self.relax.add_rows([subtour_handle(self.n, c) for c in cycles])
                    self.cuts += len(cycles)
                    heapq.heappush(heap, _Node(lp.objective, node.neg_depth, seq, node.decisions))
                    seq += 1
                continue
            if self.nodes % 10 == 1:
                self._lp_tour(lp)
            col, child_bounds = self._branch_column(lp)
            i, j = (int(v) for v in self.relax.cols[col])
            for value in (1.0, 0.0):
                if child_bounds[value] < self._target():
                    child = (*node.decisions, (i, j, value))
                    heapq.heappush(heap, _Node(child_bounds[value], node.neg_depth - 1, seq, child))
                    seq += 1
        heap = [nd for nd in heap + unresolved if nd.bound < self._target()]
        open_bound = min((nd.bound for nd in heap), default=self.best_len)
        return self._outcome(open_bound, root.objective)

    def _branch_column(self, lp: LpOutcome) -> tuple[int, dict[float, float]]:
        """Strong branching: among the ``STRONG_CANDIDATES`` most fractional columns, the one
        whose two child LPs (re-solved warm, no new cuts) raise the bound most (score
        (5/6)·min + (1/6)·max of the two rises, after Achterberg, Koch and Martin 2005).
        Returns the column and the child bounds (valid: each child LP is the parent LP plus a
        bound, so its optimum bounds the child's)."""
        assert lp.x is not None
        x = lp.x
        fractional = np.flatnonzero(np.abs(x - np.round(x)) >= _INTEGRAL_TOL)
        order = fractional[np.argsort(np.abs(x[fractional] - 0.5), kind="stable")]
        z = lp.objective
        best: tuple[float, int, dict[float, float]] = (-math.inf, int(order[0]), {0.0: z, 1.0: z})
        if order.size == 1:
            return best[1], best[2]
        model = self.relax.model
        for col in order[:STRONG_CANDIDATES].tolist():
            bounds = {value: self._probe(col, value, z) for value in (0.0, 1.0)}
            model.set_col_bounds(np.array([col]), self._lo[col : col + 1], self._hi[col : col + 1])
            low, high = sorted(b - z for b in bounds.values())
            score = 5.0 / 6.0 * low + 1.0 / 6.0 * high
            if score > best[0]:
                best = (score, col, bounds)
            if min(bounds.values()) >= self._target():
                break  # both children pruned
        return best[1], best[2]

    def _probe(self, col: int, value: float, parent_bound: float) -> float:
        """The LP bound with column ``col`` fixed to ``value`` (no new cuts)."""
        model = self.relax.model
        model.set_col_bounds(np.array([col]), np.array([value]), np.array([value]))
        probe = model.solve_lp(self._remaining_s())
        self.rounds += 1
        if probe.status == "optimal":
            return probe.objective
        if probe.status == "infeasible":
            return math.inf
        return parent_bound  # out of time or a solver failure: only the parent's bound holds

    def _outcome(self, bound: float, root_bound: float) -> SearchOutcome:
        bound = self.rule.tidy(max(bound, root_bound), self.best_len)
        optimal = self.rule.proves(bound, self.best_len)
        status = "optimal" if optimal else ("time_limit" if self._timed_out else "feasible")
        return SearchOutcome(
            tour=self.best_tour,
            length=self.best_len,
            bound=bound,
            optimal=optimal,
            status=status,
            rounds=self.rounds,
            cuts=self.cuts,
            nodes=self.nodes,
        )


def _tailing(history: list[float]) -> bool:
    """The bound rose less than _TAIL_REL over the last _TAIL_ROUNDS rounds."""
    if len(history) <= _TAIL_ROUNDS:
        return False
    old, new = history[-1 - _TAIL_ROUNDS], history[-1]
    return new - old < _TAIL_REL * max(1.0, abs(new))
