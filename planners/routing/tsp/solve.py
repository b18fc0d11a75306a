"""Exact symmetric TSP: the integer (MTZ) and binary (DFJ) MILP formulations of thesis §3.4.

``solve_tsp`` takes (n, 2) points (Euclidean distances) or an (n, n) symmetric distance matrix and
returns a :class:`TspResult`. ``method="dfj"`` (default) is the binary formulation (3.13a)–(3.13c)
with subtour elimination (3.13e) separated on fractional LP solutions and added to one warm model
(:mod:`planners.routing.tsp.dfj`); ``method="mtz"`` is the integer formulation (3.13a)–(3.13d) in
one MILP (:mod:`planners.routing.tsp.mtz`). ``solver`` picks HiGHS (highspy, in process, default) or
CBC (``pulp.PULP_CBC_CMD``, a subprocess per solve). Both formulations start from the same heuristic
incumbent (:mod:`planners.routing.tsp.heuristics`).

A result is reported optimal only when its bound proves it (see :mod:`planners.routing.tsp.bounds`:
with integer distances, bound > length − 1; otherwise bound ≥ length·(1 − 1e−7)).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from planners.lp import make_model
from planners.routing.tsp.bounds import ProofRule, one_tree_bound
from planners.routing.tsp.branch_cut import BranchAndCut
from planners.routing.tsp.heuristics import heuristic_tour, rotate_to_start, tour_length
from planners.routing.tsp.mtz import build_mtz_problem, mtz_start, mtz_tour

Method = Literal["dfj", "mtz"]
Solver = Literal["highs", "cbc"]
InputKind = Literal["auto", "points", "distances"]


@dataclass(frozen=True)
class TspResult:
    """A TSP solution.

    ``tour``: node order starting at node 0, each node once (the return to 0 implied);
    ``length``: its length in the input's unit; ``optimal``: True only when proved;
    ``bound``: a proven lower bound on the optimal length (≤ ``length``; −inf if none);
    ``wall_s``: wall time of the whole call; ``rounds``: LP solves (DFJ, strong-branching probes
    included) or MILP solves (MTZ); ``cuts``: rows added (DFJ: subtour rows (3.13e) and
    blossoms); ``status``: optimal, time_limit, or feasible (stopped unproved for another reason,
    e.g. a solver failure).
    """

    tour: tuple[int, ...]
    length: float
    optimal: bool
    bound: float
    wall_s: float
    rounds: int
    cuts: int
    status: str

    @property
    def gap(self) -> float:
        """(length − bound) / length, 0 when proved, nan if the length is 0 and unproved."""
        if self.optimal:
            return 0.0
        if self.length == 0:
            return math.nan
        return (self.length - self.bound) / self.length


def distance_matrix(points_or_distances: np.ndarray, input_kind: InputKind = "auto") -> np.ndarray:
    """The (n, n) distance matrix of the input.

    ``auto``: an (n, 2) array with n ≠ 2 is points; an (n, n) array is a matrix; a (2, 2) array is
    a matrix when it is symmetric with a zero diagonal, else two points. Pass ``input_kind`` to
    decide explicitly.
    """
    a = np.asarray(points_or_distances, dtype=float)
    if a.ndim != 2 or a.shape[0] == 0:
        raise ValueError(f"expected (n, 2) points or an (n, n) matrix, got shape {a.shape}")
    kind = input_kind
    if kind == "auto":
        square = a.shape[0] == a.shape[1]
        looks_matrix = square and np.allclose(a, a.T) and np.all(np.diag(a) == 0)
        if a.shape[1] == 2 and not (a.shape[0] == 2 and looks_matrix):
            kind = "points"
        elif square:
            kind = "distances"
        else:
            raise ValueError(f"expected (n, 2) points or an (n, n) matrix, got shape {a.shape}")
    if kind == "points":
        if a.shape[1] != 2 or not np.all(np.isfinite(a)):
            raise ValueError(f"points must be finite with shape (n, 2), got {a.shape}")
        diff = a[:, None, :] - a[None, :, :]
        return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"a distance matrix must be square, got {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ValueError("distances must be finite and non-negative")
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-12):
        raise ValueError("the distance matrix must be symmetric (this is a symmetric TSP)")
    d = 0.5 * (a + a.T)
    np.fill_diagonal(d, 0.0)
    return d


def _start_tour(
    d: np.ndarray, warm_start: np.ndarray | list[int] | None, method: Method
) -> np.ndarray:
    """``warm_start`` (checked), else a heuristic tour: for DFJ greedy + 2-opt/Or-opt only (the
    branch-and-cut improves it from its LP solutions at once, an iterated local search costs more
    than it saves), for MTZ with an iterated local search as well (its bound is weak, so the
    returned tour under a time cap is mostly the incumbent)."""
    n = d.shape[0]
    if warm_start is None:
        return heuristic_tour(d, n_kicks=0 if method == "dfj" else None)
    tour = np.asarray(warm_start, dtype=np.int64).reshape(-1)
    if tour.size != n or not np.array_equal(np.sort(tour), np.arange(n)):
        raise ValueError(f"warm_start must be a permutation of 0..{n - 1}")
    return rotate_to_start(tour, 0)


def _trivial(d: np.ndarray, t0: float) -> TspResult:
    """n ≤ 3: the only tour (up to direction) is 0, 1, …, n − 1."""
    tour = np.arange(d.shape[0], dtype=np.int64)
    length = tour_length(d, tour) if d.shape[0] > 1 else 0.0
    return TspResult(
        tuple(tour.tolist()), length, True, length, time.perf_counter() - t0, 0, 0, "optimal"
    )


def solve_tsp(
    points_or_distances: np.ndarray,
    method: Method = "dfj",
    time_limit_s: float | None = None,
    solver: Solver = "highs",
    warm_start: np.ndarray | list[int] | None = None,
    *,
    input_kind: InputKind = "auto",
) -> TspResult:
    """Solve the symmetric TSP exactly (or to the time limit, returning the best tour found and a
    proven bound). ``time_limit_s`` bounds the whole call (None: no limit); ``warm_start`` is a
    tour (permutation of 0..n−1) used as the first incumbent instead of the heuristic."""
    t0 = time.perf_counter()
    if method not in ("dfj", "mtz"):
        raise ValueError(f"method must be 'dfj' or 'mtz', got {method!r}")
    if solver not in ("highs", "cbc"):
        raise ValueError(f"solver must be 'highs' or 'cbc', got {solver!r}")
    if time_limit_s is not None and not time_limit_s > 0:
        raise ValueError(f"time_limit_s must be positive, got {time_limit_s}")
    d = distance_matrix(points_or_distances, input_kind)
    if d.shape[0] <= 3:
        return _trivial(d, t0)
    deadline = t0 + (math.inf if time_limit_s is None else time_limit_s)
    start = _start_tour(d, warm_start, method)
    rule = ProofRule.for_matrix(d)
    fallback_bound = one_tree_bound(d)
    if method == "dfj":
        out = BranchAndCut(d, start, deadline, solver).run()
        tour, length, bound, status = out.tour, out.length, out.bound, out.status
        rounds, cuts = out.rounds, out.cuts
    else:
        tour, length, bound, status = _solve_mtz(d, start, deadline, solver, rule)
        rounds, cuts = 1, 0
    bound = rule.tidy(max(bound, fallback_bound), length)
    optimal = rule.proves(bound, length)
    if optimal:
        status = "optimal"
    elif status == "optimal":
        status = "feasible"
    return TspResult(
        tour=tuple(rotate_to_start(tour, 0).tolist()),
        length=tour_length(d, tour),
        optimal=optimal,
        bound=bound,
        wall_s=time.perf_counter() - t0,
        rounds=rounds,
        cuts=cuts,
        status=status,
    )


def _solve_mtz(
    d: np.ndarray, start: np.ndarray, deadline: float, solver: Solver, rule: ProofRule
) -> tuple[np.ndarray, float, float, str]:
    """One MILP of (3.13a)–(3.13d) from the start tour; returns (tour, length, bound, status)."""
    n = d.shape[0]
    prob, variables, arcs = build_mtz_problem(d)
    model = make_model(prob, variables, solver)
    best, best_len = start, tour_length(d, start)
    remaining = deadline - time.perf_counter()
    if remaining <= 0:
        return best, best_len, -math.inf, "time_limit"
    mip = model.solve_mip(remaining, mtz_start(start, arcs), rule.gap(best_len))
    if mip.x is not None:
        found = mtz_tour(mip.x, arcs, n)
        if found is not None and tour_length(d, found) < best_len:
            best, best_len = found, tour_length(d, found)
    if mip.status in ("optimal", "time_limit"):
        return best, best_len, mip.bound, mip.status
    # "infeasible" cannot happen for a TSP with n ≥ 4 (the start tour is feasible): treat it,
    # like any other solver failure, as no proof.
    return best, best_len, -math.inf, "feasible"
