"""Exact solution of the mPCTSP (5.24)-(5.25) by branch-and-cut on one warm LP.

Why not the thesis's loop (solve the MILP, add the subtour constraints its integer solution
violates, solve again), or HiGHS's own MIP search on the model with this module's root cuts: with
5 objects and 80 cells both take many seconds a solve (docs/benchmarks.md), and HiGHS 1.16 has no
usable lazy-constraint callback (see :mod:`planners.lp.model`), so the search is done here:

1. an incumbent from the heuristics (:mod:`planners.routing.pctsp.heuristics`): the best of a fresh
   greedy construction and the previous replan's cycle repaired (the warm start), improved by
   local search for at most half the time limit;
2. the root LP (:mod:`planners.routing.pctsp.lp`) over a sparse set of edges (each node's nearest
   neighbours, every edge at an object node, the incumbent's edges): the logical bounds
   y_e <= x_i and the generalized subtour elimination constraints (GSEC) violated by the
   *fractional* solution are added (exact separation: components, then minimum root-k cuts on
   the shrunk support graph, :mod:`planners.routing.subtours`) and the LP re-solved warm
   until no cut is violated or the bound stalls; then every missing edge is priced (its
   reduced cost from the row duals) and the ones with negative reduced cost are added, until
   none is left: the root bound is then valid over all edges;
3. reduced-cost fixing against the incumbent: an edge whose reduced cost alone lifts the root
   bound past the incumbent cannot be in a better cycle and stays out (or at its bound); every
   other edge becomes a column, so the search below is over every edge that matters;
4. best-first branching (deepest first among equal bounds) on the most fractional cell
   variable x_i, then on the most fractional edge, x_i = 1 first. At each node the cut loop
   runs with the cheap separation (components and threshold components) and a few exact
   rounds; an integral point is always separated to the end, so an integral node is a cycle.
   An LP-guided heuristic (cells with x_i >= 1/2) runs at the first nodes and every few after.

A solution is reported optimal when no open node can beat the incumbent by more than
``abs_tol`` (the prize is a sum of probabilities; 1e-7 by default, above the LP tolerances) or,
if the caller asks for it, by more than ``rel_gap`` of the incumbent;
with a deadline the best cycle is returned with the largest open bound as its proven bound.
Cuts are valid globally and stay in the LP.

Reference: M. Fischetti, J. J. Salazar González and P. Toth, "Solving the orienteering problem
through branch-and-cut", INFORMS J. Computing 10 (1998): the GSEC and logical cuts.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from planners.routing.cut_loop import (
    CUT_TOL,
    HEURISTIC_EVERY,
    INTEGRAL_TOL,
    MAX_GSECS,
    MAX_LOGICAL,
    CutLoopSearch,
    Decision,
    SearchNode,
)
from planners.routing.pctsp.heuristics import PrizeCycleHeuristics
from planners.routing.pctsp.lp import LpResult, PctspLp, Row
from planners.routing.pctsp.problem import PrizeCycle, PrizeCycleProblem
from planners.routing.subtours import (
    SupportGraph,
    separate_subtour_sets,
    threshold_subtour_sets,
)

_NEIGHBOURS = 8
_PRICE_LIMIT = 200


def initial_edges(problem: PrizeCycleProblem, cycle: Sequence[int] | None) -> np.ndarray:
    """The first LP columns: every node's ``_NEIGHBOURS`` nearest (finite) edges, every edge at
    a mandatory node, and the edges of ``cycle``."""
    n = problem.n
    c = problem.cost
    k = min(_NEIGHBOURS, n - 1)
    near = np.argsort(c, axis=1)[:, :k]
    keep = np.zeros((n, n), dtype=bool)
    keep[np.repeat(np.arange(n), k), near.ravel()] = True
    keep[problem.mandatory, :] = True
    keep[:, problem.mandatory] = True
    if cycle is not None and len(cycle) >= 2:
        t = np.asarray(cycle, dtype=np.int64)
        keep[t, np.roll(t, -1)] = True
    keep |= keep.T
    keep &= np.isfinite(c)
    i, j = np.nonzero(np.triu(keep, 1))
    return np.stack([i, j], axis=1)


class PrizeCycleSearch(CutLoopSearch[LpResult, Row]):
    """One branch-and-cut run; :meth:`run` returns a :class:`PrizeCycle`."""

    lp: PctspLp

    def __init__(
        self,
        problem: PrizeCycleProblem,
        deadline: float,
        warm: Sequence[int] | None = None,
        abs_tol: float = 1e-7,
        heuristics: bool = True,
        rel_gap: float = 0.0,
    ) -> None:
        self.problem = problem
        self.deadline = deadline
        self.abs_tol = abs_tol
        self.rel_gap = rel_gap
        self.heuristics = heuristics
        self.heur = PrizeCycleHeuristics(problem)
        # the heuristics may use up to half the time limit
        soft = time.perf_counter() + 0.5 * (deadline - time.perf_counter())
        self.best: list[int] | None = self.heur.initial(warm, soft) if heuristics else None
        self.best_z = -problem.cycle_prize(self.best) if self.best is not None else math.inf
        self.lp = PctspLp(problem, initial_edges(problem, self.best))
        self.base_lo = self.lp.lower.copy()
        self.base_hi = self.lp.upper.copy()
        self.cur_lo = self.base_lo.copy()
        self.cur_hi = self.base_hi.copy()
        self.lp_solves = 0
        self.cuts = 0
        self.nodes = 0

    # --- bookkeeping -----------------------------------------------------------------------------
    def _offer(self, cycle: list[int] | None) -> bool:
        if cycle is None or not self.problem.is_feasible(cycle):
            return False
        z = -self.problem.cycle_prize(cycle)
        better = z < self.best_z - 1e-12 or (
            z <= self.best_z + 1e-12
            and self.best is not None
            and self.heur.length(cycle) < self.heur.length(self.best) - 1e-9
        )
        if better:
            self.best, self.best_z = list(cycle), z
        return better

    def _grow(self) -> None:
        """Bound arrays for columns added since the last call."""
        extra = self.lp.n_cols - self.base_lo.size
        if extra > 0:
            new_lo, new_hi = self.lp.lower[-extra:], self.lp.upper[-extra:]
            self.base_lo = np.r_[self.base_lo, new_lo]
            self.base_hi = np.r_[self.base_hi, new_hi]
            self.cur_lo = np.r_[self.cur_lo, new_lo]
            self.cur_hi = np.r_[self.cur_hi, new_hi]

    def _apply(self, decisions: tuple[Decision, ...]) -> None:
        lo, hi = self.base_lo.copy(), self.base_hi.copy()
        for col, a, b in decisions:
            lo[col] = max(lo[col], a)
            hi[col] = min(hi[col], b)
        changed = np.flatnonzero((lo != self.cur_lo) | (hi != self.cur_hi))
        self.lp.set_bounds(changed, lo[changed], hi[changed])
        self.cur_lo, self.cur_hi = lo, hi

    # --- separation ------------------------------------------------------------------------------
    def _separate(self, values: np.ndarray, exact: bool) -> list[Row]:
        lp, p = self.lp, self.problem
        y = lp.edge_values(values)
        xv = lp.node_values(values)
        rows: list[Row] = []
        e = lp.edges
        for end in (0, 1):  # logical cuts y_e <= x_i for optional ends
            nodes = e[:, end]
            viol = y - xv[nodes]
            cand = np.flatnonzero((viol > CUT_TOL) & ~p.mandatory[nodes])
            cand = cand[np.argsort(-viol[cand])][:MAX_LOGICAL]
            rows += [lp.logical_row(int(c) + lp.k, int(nodes[c])) for c in cand]
        # every LP column, so that the cut values are those of the rows at this point
        found = threshold_subtour_sets(SupportGraph(p.n, e, y, xv), 0, tol=CUT_TOL)
        if not found and exact:
            found = separate_subtour_sets(
                SupportGraph.from_edges(p.n, e, y, xv),
                0,
                tol=CUT_TOL,
                rooted=True,
                max_sets=MAX_GSECS,
                skip_covered=True,
            )
        rows += [lp.gsec_row(vs.nodes, vs.key_node) for vs in found]
        return rows

    def _root(self) -> LpResult | None:
        """Cut and price until no missing edge has a negative reduced cost."""
        while True:
            res = self._cut_loop(root=True)
            if res is None or res.status != "optimal":
                return res
            rc = self.lp.edge_reduced_costs(res)
            scale = max(1e-9, float(np.max(self.problem.prize, initial=0.0)))
            pairs = self.lp.missing_edges(rc < -1e-9 * scale)
            if pairs.shape[0] == 0:
                return res
            if pairs.shape[0] > _PRICE_LIMIT:
                order = np.argsort(rc[pairs[:, 0], pairs[:, 1]])[:_PRICE_LIMIT]
                pairs = pairs[order]
            self.lp.add_edges(pairs)
            self._grow()

    # --- primal side -----------------------------------------------------------------------------
    def _cycle_of(self, values: np.ndarray) -> list[int] | None:
        """The cycle of an integral LP solution without violated subtour constraints."""
        y = np.round(self.lp.edge_values(values)).astype(int)
        adjacency: dict[int, list[int]] = {}
        for (i, j), k in zip(self.lp.edges.tolist(), y.tolist(), strict=True):
            for _ in range(k):
                adjacency.setdefault(i, []).append(j)
                adjacency.setdefault(j, []).append(i)
        if 0 not in adjacency:
            return None
        cycle, prev = [0], -1
        while True:
            nbrs = adjacency[cycle[-1]]
            if len(nbrs) == 2 and nbrs[0] == nbrs[1]:  # the double edge: there and back
                nxt = nbrs[0]
            else:
                nxt = nbrs[0] if nbrs[0] != prev else nbrs[1]
            if nxt == 0:
                break
            if nxt in cycle:
                return None
            prev = cycle[-1]
            cycle.append(nxt)
        return cycle if len(cycle) == len(adjacency) else None

    def _visit(self, values: np.ndarray, depth: int) -> bool:
        """Offer the node's integral solution, or an LP-guided heuristic cycle."""
        if self._fractional(values).size == 0:
            return self._offer(self._cycle_of(values))
        if self.heuristics and (depth <= 2 or self.nodes % HEURISTIC_EVERY == 1):
            return self._offer(self.heur.from_lp(self.lp.node_values(values), deep=depth == 0))
        return False

    # --- branching -------------------------------------------------------------------------------
    def _branch(self, values: np.ndarray) -> tuple[int, float] | None:
        """(column, value) to branch on: the most fractional cell x, else edge y."""
        k = self.lp.k
        frac = np.abs(values - np.round(values))
        xs = frac[:k]
        if xs.size and xs.max() > INTEGRAL_TOL:
            prize = self.problem.prize[self.lp.optional]
            score = xs + 1e-6 * prize / max(1e-12, float(prize.max(initial=0.0)))
            col = int(np.argmax(score))
            return col, float(values[col])
        ys = frac[k:]
        if ys.size and ys.max() > INTEGRAL_TOL:
            col = k + int(np.argmax(ys))
            return col, float(values[col])
        return None

    def _fix_by_reduced_cost(self, z_root: float, rc_cols: np.ndarray, values: np.ndarray) -> None:
        """Columns at a bound whose reduced cost alone lifts z_root to the incumbent keep it
        (``rc_cols`` and ``values`` are the root's, for the columns it had)."""
        if not math.isfinite(self.best_z):
            return
        size = rc_cols.size
        slack = self._target() - z_root
        lo, hi = self.base_lo[:size], self.base_hi[:size]
        at_lo = (values <= lo + 1e-9) & (rc_cols > slack)
        at_hi = (values >= hi - 1e-9) & (-rc_cols > slack)
        hi[at_lo] = lo[at_lo]
        lo[at_hi] = hi[at_hi]

    def _add_promising_edges(self, z_root: float, rc_edges: np.ndarray) -> None:
        """Every missing edge whose root reduced cost does not rule it out becomes a column
        (held at 0 at the root's basis, so the root bound stays valid)."""
        if math.isfinite(self.best_z):
            keep = z_root + rc_edges <= self._target() + 1e-9
        else:
            keep = np.isfinite(rc_edges)
        self.lp.add_edges(self.lp.missing_edges(keep))
        self._grow()

    # --- the search ------------------------------------------------------------------------------
    def run(self) -> PrizeCycle:
        t0 = time.perf_counter()
        root = self._root()
        if root is None:
            return self._result(-math.inf, t0, [])
        if root.status == "infeasible" or root.values is None:
            return self._result(self.best_z, t0, [])  # nothing better than the incumbent exists
        self.nodes = 1
        self._visit(root.values, 0)
        assert root.reduced_costs is not None
        z_root = root.objective
        rc_root, x_root = root.reduced_costs, root.values
        rc_edges = self.lp.edge_reduced_costs(root)
        self._fix_by_reduced_cost(z_root, rc_root, x_root)
        self._add_promising_edges(z_root, rc_edges)
        heap = self._best_first(root, z_root, rc_root, x_root)
        return self._result(min(self._open_bound(heap), self.best_z), t0, heap)

    def _result(self, bound_z: float, t0: float, heap: list[SearchNode]) -> PrizeCycle:
        p = self.problem
        wall = time.perf_counter() - t0
        if self.best is None:
            # no cycle: proved infeasible when the search ran to the end, else out of time
            status = "time_limit" if heap or (math.isinf(bound_z) and bound_z < 0) else "infeasible"
            return PrizeCycle(
                (),
                math.nan,
                math.nan,
                math.nan,
                status,
                wall,
                self.nodes,
                self.cuts,
                self.lp_solves,
            )
        prize = p.cycle_prize(self.best)
        bound = max(prize, -bound_z) if math.isfinite(bound_z) else math.inf
        optimal = bound <= prize + max(self.abs_tol, self.rel_gap * abs(prize))
        status = "optimal" if optimal else ("time_limit" if self._remaining() <= 0 else "feasible")
        cycle = self.best
        start = cycle.index(0)
        cycle = cycle[start:] + cycle[:start]
        return PrizeCycle(
            cycle=tuple(int(i) for i in cycle),
            prize=prize,
            length_m=p.cycle_length(cycle),
            bound=prize if optimal else bound,
            status=status,
            wall_s=wall,
            nodes=self.nodes,
            cuts=self.cuts,
            lp_solves=self.lp_solves,
        )


def solve_prize_cycle(
    problem: PrizeCycleProblem,
    time_limit_s: float | None = None,
    warm: Sequence[int] | None = None,
    abs_tol: float = 1e-7,
    heuristics: bool = True,
    rel_gap: float = 0.0,
) -> PrizeCycle:
    """Solve ``problem`` exactly, or to ``time_limit_s`` (None: no limit), from the incumbent
    the heuristics build (``warm``: a previous cycle as node indices, repaired if needed).
    ``heuristics=False`` leaves every cycle to the LP search (for testing its exactness);
    ``rel_gap`` > 0 stops once the proven relative gap is that small (reported optimal then
    means optimal within it)."""
    t0 = time.perf_counter()
    deadline = t0 + (math.inf if time_limit_s is None else float(time_limit_s))
    result = PrizeCycleSearch(problem, deadline, warm, abs_tol, heuristics, rel_gap).run()
    return PrizeCycle(
        result.cycle,
        result.prize,
        result.length_m,
        result.bound,
        result.status,
        time.perf_counter() - t0,
        result.nodes,
        result.cuts,
        result.lp_solves,
    )
