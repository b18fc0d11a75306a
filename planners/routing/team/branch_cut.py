"""Exact solution of the team problem (:mod:`planners.routing.team.problem`) by branch-and-cut
on one warm HiGHS LP, the method of :mod:`planners.routing.pctsp.branch_cut` over several legs:

1. an incumbent from the heuristics (:mod:`planners.routing.team.heuristics`): the best of a
   fresh greedy solution and the previous solution's cells re-inserted (the warm start),
   improved by local search for at most half the time limit;
2. the root LP (:mod:`planners.routing.team.lp`): the logical bounds y^l_e <= x^l_i and the
   generalized subtour elimination constraints (GSEC) violated by the fractional point are
   added leg by leg (exact separation rooted at the leg's start:
   :func:`planners.routing.subtours.separate_subtour_sets`) and the LP re-solved warm until no
   cut is violated or the bound stalls;
3. reduced-cost fixing against the incumbent: a column whose reduced cost alone lifts the root
   bound past the incumbent keeps its bound;
4. best-first branching (deepest first among equal bounds) on the most fractional x^l_i, then
   on the most fractional edge, up first. At each node the cut loop runs with the cheap
   separation (threshold components) and a few exact rounds; an integral point is separated
   to the end, so an integral node is a solution. An LP-guided heuristic runs at the first
   nodes and every few after.

A solution is reported optimal when no open node can beat the incumbent by more than
``abs_tol`` (1e-7 by default) or, if asked, by ``rel_gap`` of it; with a deadline the best
solution is returned with the largest open bound as its proven bound. Cuts are valid globally.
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
from planners.routing.subtours import (
    SupportGraph,
    separate_subtour_sets,
    threshold_subtour_sets,
)
from planners.routing.team.heuristics import Paths, TeamHeuristics
from planners.routing.team.lp import LpResult, Row, TeamLp
from planners.routing.team.problem import (
    TeamProblem,
    TeamSolution,
    is_feasible,
    route_lengths,
    solution_prize,
)


class TeamSearch(CutLoopSearch[LpResult, Row]):
    """One branch-and-cut run (module docstring)."""

    lp: TeamLp

    def __init__(
        self,
        problem: TeamProblem,
        deadline: float,
        warm: Sequence[Sequence[int]] | None,
        abs_tol: float,
        heuristics: bool,
        rel_gap: float,
        max_nodes: int | None = None,
    ) -> None:
        self.p = problem
        self.max_nodes = max_nodes
        self.deadline = deadline
        self.abs_tol = abs_tol
        self.rel_gap = rel_gap
        self.heuristics = heuristics
        self.heur = TeamHeuristics(problem)
        soft = time.perf_counter() + 0.5 * (deadline - time.perf_counter())
        self.best: Paths | None = self.heur.initial(warm, soft) if heuristics else None
        self.best_z = -solution_prize(problem, self.best) if self.best is not None else math.inf
        self.lp = TeamLp(problem)
        self.base_lo = self.lp.lower.copy()
        self.base_hi = self.lp.upper.copy()
        self.cur_lo = self.base_lo.copy()
        self.cur_hi = self.base_hi.copy()
        self.lp_solves = self.cuts = self.nodes = 0

    # --- bookkeeping -----------------------------------------------------------------------------
    def _node_limit(self) -> bool:
        return self.max_nodes is not None and self.nodes >= self.max_nodes

    def _offer(self, paths: Paths | None) -> bool:
        if paths is None or not is_feasible(self.p, paths):
            return False
        z = -solution_prize(self.p, paths)
        shorter = (
            self.best is not None
            and sum(route_lengths(self.p, paths)) < sum(route_lengths(self.p, self.best)) - 1e-9
        )
        if z < self.best_z - 1e-12 or (z <= self.best_z + 1e-12 and shorter):
            self.best, self.best_z = [list(p) for p in paths], z
            return True
        return False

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
        rows: list[Row] = []
        for li, leg in enumerate(self.p.legs):
            x, y = self.lp.leg_values(values, li)
            e = leg.edges
            for end in (0, 1):  # y_e <= x_i for an edge at a cell
                nodes = e[:, end]
                viol = y - x[nodes]
                cand = np.flatnonzero((viol > CUT_TOL) & ~leg.mandatory[nodes])
                cand = cand[np.argsort(-viol[cand])][:MAX_LOGICAL]
                rows += [self.lp.logical_row(li, int(c), int(nodes[c])) for c in cand]
            found = threshold_subtour_sets(SupportGraph(leg.n, e, y, x), 0, tol=CUT_TOL)
            if not found and exact:
                found = separate_subtour_sets(
                    SupportGraph.from_edges(leg.n, e, y, x),
                    0,
                    tol=CUT_TOL,
                    rooted=True,
                    max_sets=MAX_GSECS,
                    skip_covered=True,
                )
            rows += [self.lp.gsec_row(li, vs.nodes, vs.key_node) for vs in found]
        return rows

    # --- primal side -----------------------------------------------------------------------------
    def _paths_of(self, values: np.ndarray) -> Paths | None:
        """The legs' paths of an integral point that violates no GSEC."""
        out = []
        for li, leg in enumerate(self.p.legs):
            _, y = self.lp.leg_values(values, li)
            adjacency: dict[int, list[int]] = {}
            for (i, j), k in zip(leg.edges.tolist(), np.round(y).astype(int).tolist(), strict=True):
                for _ in range(k):
                    adjacency.setdefault(i, []).append(j)
                    adjacency.setdefault(j, []).append(i)
            z = leg.dummy
            first = [j for j in adjacency.get(0, []) if j != z]
            path = [0]
            prev = 0
            nxt = first[0] if first else None
            while nxt is not None and nxt != z:
                path.append(nxt)
                if not leg.open_end and nxt == 1:
                    break
                options = [j for j in adjacency[nxt] if j != prev]
                prev, nxt = nxt, (options[0] if options else None)
                if len(path) > leg.n:
                    return None
            out.append([int(leg.nodes[k]) for k in path])
        return out

    def _visit(self, values: np.ndarray, depth: int) -> bool:
        if self._fractional(values).size == 0:
            return self._offer(self._paths_of(values))
        if self.heuristics and (depth <= 2 or self.nodes % HEURISTIC_EVERY == 1):
            leg_x = [self.lp.leg_values(values, li) for li in range(len(self.p.legs))]
            soft = time.perf_counter() + 0.1 * max(0.0, self._remaining())
            return self._offer(self.heur.from_lp(leg_x, soft))
        return False

    # --- branching -------------------------------------------------------------------------------
    def _branch(self, values: np.ndarray) -> tuple[int, float] | None:
        frac = np.abs(values - np.round(values))
        x_cols = (
            np.concatenate(
                [
                    c.x0 + np.arange(leg.cells.size)
                    for leg, c in zip(self.p.legs, self.lp.cols, strict=True)
                ]
            )
            if self.p.legs
            else np.zeros(0, dtype=np.int64)
        )
        fx = frac[x_cols]
        if fx.size and fx.max() > INTEGRAL_TOL:
            col = int(x_cols[int(np.argmax(fx))])
            return col, float(values[col])
        if frac.size and frac.max() > INTEGRAL_TOL:
            col = int(np.argmax(frac))
            return col, float(values[col])
        return None

    def _fix_by_reduced_cost(self, z_root: float, rc: np.ndarray, values: np.ndarray) -> None:
        if not math.isfinite(self.best_z):
            return
        slack = self._target() - z_root
        lo, hi = self.base_lo, self.base_hi
        at_lo = (values <= lo + 1e-9) & (rc > slack)
        at_hi = (values >= hi - 1e-9) & (-rc > slack)
        hi[at_lo] = lo[at_lo]
        lo[at_hi] = hi[at_hi]

    # --- the search ------------------------------------------------------------------------------
    def run(self) -> TeamSolution:
        t0 = time.perf_counter()
        root = self._cut_loop(root=True)
        if root is None:
            return self._result(-math.inf, t0, [])
        if root.status == "infeasible" or root.values is None:
            return self._result(self.best_z, t0, [])
        self.nodes = 1
        self._visit(root.values, 0)
        assert root.reduced_costs is not None
        z_root = root.objective
        rc_root, x_root = root.reduced_costs, root.values
        self._fix_by_reduced_cost(z_root, rc_root, x_root)
        heap = self._best_first(root, z_root, rc_root, x_root)
        return self._result(min(self._open_bound(heap), self.best_z), t0, heap)

    def _result(self, bound_z: float, t0: float, heap: list[SearchNode]) -> TeamSolution:
        wall = time.perf_counter() - t0
        stats = (wall, self.nodes, self.cuts, self.lp_solves)
        if self.best is None:
            status = "time_limit" if heap or (math.isinf(bound_z) and bound_z < 0) else "infeasible"
            return TeamSolution((), math.nan, math.nan, status, (), *stats)
        prize = solution_prize(self.p, self.best)
        bound = max(prize, -bound_z) if math.isfinite(bound_z) else math.inf
        optimal = bound <= prize + max(self.abs_tol, self.rel_gap * abs(prize))
        if optimal:
            status = "optimal"
        elif self._remaining() <= 0:
            status = "time_limit"
        else:
            status = "node_limit" if self._node_limit() else "feasible"
        return TeamSolution(
            tuple(tuple(p) for p in self.best),
            prize,
            prize if optimal else bound,
            status,
            tuple(route_lengths(self.p, self.best)),
            *stats,
        )


def solve_team(
    problem: TeamProblem,
    time_limit_s: float | None = None,
    warm: Sequence[Sequence[int]] | None = None,
    abs_tol: float = 1e-7,
    heuristics: bool = True,
    rel_gap: float = 0.0,
    max_nodes: int | None = None,
) -> TeamSolution:
    """Solve ``problem`` exactly, or to ``time_limit_s`` (None: no limit) or ``max_nodes``
    branch-and-bound nodes (None: no limit; the status then says ``node_limit``, a
    deterministic stop), from the heuristics' incumbent (``warm``: a previous solution's legs
    as problem nodes; its cells seed it). ``heuristics=False`` leaves every solution to the LP
    search (for testing its exactness)."""
    t0 = time.perf_counter()
    deadline = t0 + (math.inf if time_limit_s is None else float(time_limit_s))
    search = TeamSearch(problem, deadline, warm, abs_tol, heuristics, rel_gap, max_nodes)
    result = search.run()
    return TeamSolution(
        result.paths,
        result.prize,
        result.bound,
        result.status,
        result.lengths_m,
        time.perf_counter() - t0,
        result.nodes,
        result.cuts,
        result.lp_solves,
    )
