"""The binary (DFJ) formulation of thesis §3.4 as a growing LP relaxation.

Undirected form of (3.13a)–(3.13c) and (3.13e): one binary x_e per edge e = {i, j}, i < j,

    min Σ_e d_e x_e                              (3.13a)
    Σ_{e∈δ(i)} x_e = 2            for all i      (3.13b)+(3.13c): enter once and leave once
    Σ_{e∈E(S)} x_e ≤ |S| − 1      for S ⊂ V      (3.13e), added only when violated.

The thesis writes (3.13) with a directed y(i, j); for a symmetric TSP x_e = y(i, j) + y(j, i)
gives this form with half the variables, and (3.13e) over both directions of E(S) is the same
inequality. Blossom inequalities x(E(H)) + x(F) ≤ |H| + (|F| − 1)/2, valid for every tour, are
added too (not in the thesis; they only tighten the LP, so the search is smaller).

:class:`DfjRelaxation` holds the model in one solver object (built once with PuLP) over a subset
of the edges (columns) and a pool of rows. Missing edges are priced: with degree duals u_i and
row duals π_r (≤ 0 for ≤ rows), the reduced cost of edge {i, j} is

    rc_ij = d_ij − u_i − u_j − Σ_r π_r [i ∈ H_r and j ∈ H_r],

so the LP over the columns is optimal over all edges when no missing edge has rc < 0, and an edge
with z_LP + rc_ij above the incumbent cannot be in a better tour (reduced-cost argument). Reduced
costs computed from a solver's duals are trusted only to ``dual_error`` (CBC prints its duals with
about eight digits), so pricing and fixing keep that much margin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pulp

from planners.lp import make_model
from planners.lp.model import CutRow, LpMipModel, LpOutcome, NewColumn


@dataclass(frozen=True)
class HandleRow:
    """A row Σ_{e∈E(H)} x_e + Σ_{e∈T} x_e ≤ rhs: a subtour row (3.13e) has no teeth and
    rhs = |H| − 1; a blossom has teeth T, an odd number (≥ 3) of edges leaving H."""

    handle: np.ndarray
    teeth: np.ndarray
    rhs: float


def build_dfj_problem(
    d: np.ndarray, edges: np.ndarray
) -> tuple[pulp.LpProblem, list[pulp.LpVariable]]:
    """PuLP model of (3.13a)–(3.13c), undirected, over the columns ``edges`` ((m, 2), i < j)."""
    n = d.shape[0]
    prob = pulp.LpProblem("tsp_dfj", pulp.LpMinimize)
    x = [prob.add_variable(f"x_{i}_{j}", 0, 1, pulp.LpBinary) for i, j in edges.tolist()]
    costs = d[edges[:, 0], edges[:, 1]].astype(float).tolist()
    prob += pulp.LpAffineExpression(zip(x, costs, strict=True))  # (3.13a)
    incident: list[list[tuple[pulp.LpVariable, float]]] = [[] for _ in range(n)]
    for var, (i, j) in zip(x, edges.tolist(), strict=True):
        incident[i].append((var, 1.0))
        incident[j].append((var, 1.0))
    for i in range(n):  # (3.13b)+(3.13c), undirected: every city has two tour edges
        prob += pulp.LpAffineExpression(incident[i]) == 2, f"degree_{i}"
    return prob, x


def candidate_edges(d: np.ndarray, tour: np.ndarray, k: int = 10) -> np.ndarray:
    """The first columns: each node's k nearest neighbours and the edges of ``tour``."""
    n = d.shape[0]
    k = min(k, n - 1)
    masked = d + np.diag(np.full(n, np.inf))
    near = np.argpartition(masked, k - 1, axis=1)[:, :k]
    rows = np.repeat(np.arange(n), k)
    pairs = np.concatenate(
        [np.stack([rows, near.ravel()], axis=1), np.stack([tour, np.roll(tour, -1)], axis=1)]
    )
    pairs = np.sort(pairs, axis=1)
    return np.unique(pairs, axis=0)


class DfjRelaxation:
    """The LP relaxation over a growing set of edge columns and a growing pool of rows."""

    def __init__(self, d: np.ndarray, edges: np.ndarray, solver: str) -> None:
        self.d = d
        self.n = int(d.shape[0])
        prob, variables = build_dfj_problem(d, edges)
        self.model: LpMipModel = make_model(prob, variables, solver)
        self.cols = edges.copy()
        self.col_index = np.full((self.n, self.n), -1, dtype=np.int64)
        self._index_cols(0)
        self.rows: list[HandleRow] = []
        self._handles = np.zeros((0, self.n), dtype=bool)

    @property
    def n_cols(self) -> int:
        return int(self.cols.shape[0])

    def _index_cols(self, first: int) -> None:
        new = self.cols[first:]
        ids = np.arange(first, self.n_cols)
        self.col_index[new[:, 0], new[:, 1]] = ids
        self.col_index[new[:, 1], new[:, 0]] = ids

    def add_rows(self, rows: Sequence[HandleRow]) -> None:
        cut_rows = []
        for row in rows:
            sub = self.col_index[np.ix_(row.handle, row.handle)]
            inside = sub[np.triu_indices(row.handle.size, 1)]
            cols = np.concatenate(
                [inside[inside >= 0], self.col_index[row.teeth[:, 0], row.teeth[:, 1]]]
            )
            cut_rows.append(CutRow(cols, np.ones(cols.size), -np.inf, row.rhs))
        self.model.add_rows(cut_rows)
        masks = np.zeros((len(rows), self.n), dtype=bool)
        for k, row in enumerate(rows):
            masks[k, row.handle] = True
        self._handles = np.concatenate([self._handles, masks])
        self.rows.extend(rows)

    def add_edges(self, edges: np.ndarray) -> None:
        """Append edge columns with bounds [0, 1] and their entries in every existing row."""
        if edges.shape[0] == 0:
            return
        columns = []
        for i, j in edges.tolist():
            in_rows = np.flatnonzero(self._handles[:, i] & self._handles[:, j]) + self.n
            rows = np.r_[i, j, in_rows]
            columns.append(NewColumn(float(self.d[i, j]), 0.0, 1.0, rows, np.ones(rows.size)))
        self.model.add_cols(columns)
        first = self.n_cols
        self.cols = np.concatenate([self.cols, edges])
        self._index_cols(first)

    def drop_rows(self, cuts: np.ndarray) -> None:
        """Delete pool rows ``cuts`` (indices into ``rows``; degree rows are never dropped)."""
        if cuts.size == 0:
            return
        self.model.delete_rows(cuts + self.n)
        keep = np.ones(len(self.rows), dtype=bool)
        keep[cuts] = False
        self.rows = [r for r, k in zip(self.rows, keep.tolist(), strict=True) if k]
        self._handles = self._handles[keep]

    def drop_edges(self, cols: np.ndarray) -> None:
        """Delete the columns ``cols`` (they stay out: only used for edges proved useless)."""
        if cols.size == 0:
            return
        self.model.delete_cols(cols)
        gone = self.cols[cols]
        self.col_index[gone[:, 0], gone[:, 1]] = -1
        self.col_index[gone[:, 1], gone[:, 0]] = -1
        self.cols = np.delete(self.cols, cols, axis=0)
        self._index_cols(0)

    def reduced_costs(self, lp: LpOutcome) -> np.ndarray:
        """(n, n) reduced cost of every edge from the row duals (teeth entries, which only
        columns have, are taken from the solver's reduced costs)."""
        assert lp.row_duals is not None and lp.reduced_costs is not None
        if lp.row_duals.size != self.n + len(self.rows) or lp.reduced_costs.size != self.n_cols:
            raise ValueError("reduced costs need the LP solved with the current rows and columns")
        u = lp.row_duals[: self.n]
        pi = lp.row_duals[self.n : self.n + len(self.rows)]
        h = self._handles.astype(float)
        rc = self.d - u[:, None] - u[None, :] - h.T @ (pi[:, None] * h)
        rc[self.cols[:, 0], self.cols[:, 1]] = lp.reduced_costs[: self.n_cols]
        rc[self.cols[:, 1], self.cols[:, 0]] = lp.reduced_costs[: self.n_cols]
        np.fill_diagonal(rc, np.inf)
        return rc

    def missing_edges(self, mask: np.ndarray) -> np.ndarray:
        """Edges {i, j}, i < j, selected by the (n, n) boolean ``mask`` that are not columns."""
        sel = np.triu(mask, 1) & (self.col_index < 0)
        i, j = np.nonzero(sel)
        return np.stack([i, j], axis=1)

    @property
    def dual_error(self) -> float:
        """How far a reduced cost computed from the solver's duals may be off (absolute)."""
        return self.model.dual_precision * max(1.0, float(np.max(self.d))) * 4.0

    def price(self, lp: LpOutcome, limit: int) -> int:
        """Add up to ``limit`` missing edges whose reduced cost may be negative (below
        ``dual_error``), most negative first; returns how many were added. When none is added,
        every missing edge has a true reduced cost ≥ 0: the LP is optimal over all edges."""
        rc = self.reduced_costs(lp)
        edges = self.missing_edges(rc < self.dual_error)
        if edges.shape[0] > limit:
            order = np.argsort(rc[edges[:, 0], edges[:, 1]])[:limit]
            edges = edges[order]
        self.add_edges(edges)
        return int(edges.shape[0])


def subtour_handle(n: int, nodes: np.ndarray) -> HandleRow:
    """(3.13e) for S or its complement, whichever is smaller (the same inequality given the
    degree equations): Σ_{e∈E(S)} x_e ≤ |S| − 1."""
    if 2 * nodes.size > n:
        mask = np.ones(n, dtype=bool)
        mask[nodes] = False
        nodes = np.flatnonzero(mask)
    return HandleRow(np.sort(nodes), np.zeros((0, 2), dtype=np.int64), nodes.size - 1.0)


def cycles_of(n: int, chosen: np.ndarray) -> list[np.ndarray]:
    """The cycles formed by ``chosen`` edges ((k, 2), a 2-regular graph), each as a node order."""
    adjacency: list[list[int]] = [[] for _ in range(n)]
    for i, j in chosen.tolist():
        adjacency[i].append(j)
        adjacency[j].append(i)
    seen = np.zeros(n, dtype=bool)
    cycles = []
    for s in range(n):
        if seen[s]:
            continue
        order, cur = [], s
        while not seen[cur]:
            seen[cur] = True
            order.append(cur)
            nxt = [v for v in adjacency[cur] if not seen[v]]
            if not nxt:
                break
            cur = nxt[0]
        cycles.append(np.array(order, dtype=np.int64))
    return cycles
