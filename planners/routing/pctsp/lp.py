"""The LP relaxation of the mPCTSP (5.24), held in one HiGHS object and re-solved warm.

Columns: first x_i for every optional (cell) node (bounds [0, 1]), then y_e for the edges in
the LP so far (bounds [0, 1], [1, 1] locked, [0, 2] for the double edge). Edges are added as
columns when they are priced in (:meth:`PctspLp.edge_reduced_costs`), so the LP starts sparse.
Objective: minimise -sum p_i x_i (5.24a). Rows, in order:

    y(delta(i)) - 2 x_i = 0  (cell)   or   y(delta(i)) = 2  (object)       (5.24c), (5.24d)
    sum_e d_e y_e <= d_max                                                  (5.24b)

followed by the cuts added while solving: generalized subtour elimination constraints (GSEC)
and the logical bounds y_e <= x_i (valid for every cycle: an edge used means its cell is
visited; they tighten the relaxation, where the degree rows alone allow y_e = 2 x_i).

Each GSEC for a set S (root not in S) and key node k is written in the sparser of its two
equivalent forms: y(delta(S)) >= 2 x_k, or sum_{e in E(S)} y_e <= sum_{i in S \\ {k}} x_i.
Every row remembers its set, so a new edge column gets its entries in the old rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np

from planners.lp.highs import (
    add_highs_rows,
    change_highs_col_bounds,
    new_quiet_highs,
    run_lp,
)
from planners.routing.pctsp.problem import PrizeCycleProblem

_INF = highspy.kHighsInf


@dataclass(frozen=True)
class LpResult:
    """``status``: optimal, infeasible, time_limit or failed; ``values`` all columns;
    ``objective`` = -(prize bound); ``reduced_costs`` per column, ``row_duals`` per row
    (HiGHS's convention: reduced cost = c - A^T row_duals)."""

    status: str
    values: np.ndarray | None
    objective: float
    reduced_costs: np.ndarray | None = None
    row_duals: np.ndarray | None = None


@dataclass(frozen=True)
class Row:
    """A row lower <= coefs . x[cols] <= upper; ``kind`` (delta, inside, logical) and ``mask``
    (the set S) say which entries a new edge column gets in it."""

    cols: np.ndarray
    coefs: np.ndarray
    lower: float
    upper: float
    kind: str
    mask: np.ndarray | None = None


class PctspLp:
    """The relaxation of one :class:`PrizeCycleProblem` over a growing set of edge columns."""

    def __init__(self, problem: PrizeCycleProblem, edges: np.ndarray) -> None:
        self.problem = problem
        n = problem.n
        self.optional = np.flatnonzero(~problem.mandatory)
        self.k = int(self.optional.size)
        self.x_col = np.full(n, -1, dtype=np.int64)  # column of node i's x (-1: mandatory)
        self.x_col[self.optional] = np.arange(self.k)
        self.edges = np.zeros((0, 2), dtype=np.int64)
        self.edge_col = np.full((n, n), -1, dtype=np.int64)
        self.lower = np.zeros(self.k)
        self.upper = np.ones(self.k)
        self.n_rows = n + 1
        self._delta_masks: list[np.ndarray] = []
        self._delta_rows: list[int] = []
        self._inside_masks: list[np.ndarray] = []
        self._inside_rows: list[int] = []
        self._upper_all = problem.edge_upper()
        self._lower_all = problem.edge_lower()
        self._all_index = np.full((n, n), -1, dtype=np.int64)
        pe = problem.edges
        self._all_index[pe[:, 0], pe[:, 1]] = np.arange(pe.shape[0])
        self._h = new_quiet_highs()
        self._h.passModel(self._base_lp())
        self._h.setOptionValue("presolve", "off")
        self.add_edges(edges)

    @property
    def n_cols(self) -> int:
        return self.k + int(self.edges.shape[0])

    @property
    def m(self) -> int:
        return int(self.edges.shape[0])

    def _base_lp(self) -> highspy.HighsLp:
        p = self.problem
        n = p.n
        lp = highspy.HighsLp()
        lp.num_col_ = self.k
        lp.num_row_ = n + 1
        lp.col_cost_ = -p.prize[self.optional]
        lp.col_lower_ = np.zeros(self.k)
        lp.col_upper_ = np.ones(self.k)
        row_lo = np.where(p.mandatory, 2.0, 0.0)
        lp.row_lower_ = np.r_[row_lo, -_INF]
        lp.row_upper_ = np.r_[row_lo, p.budget_m]
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.num_col_ = self.k
        lp.a_matrix_.num_row_ = n + 1
        lp.a_matrix_.start_ = np.arange(self.k + 1, dtype=np.int32)
        lp.a_matrix_.index_ = self.optional.astype(np.int32)
        lp.a_matrix_.value_ = np.full(self.k, -2.0)
        return lp

    # --- columns ------------------------------------------------------------------------------
    def add_edges(self, pairs: np.ndarray) -> None:
        """Append edge columns for ``pairs`` ((r, 2), i < j, edges of the problem not yet in
        the LP) with their entries in the degree, budget and cut rows."""
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        if pairs.shape[0] == 0:
            return
        p = self.problem
        i, j = pairs[:, 0], pairs[:, 1]
        idx = self._all_index[i, j]
        if np.any(idx < 0) or np.any(self.edge_col[i, j] >= 0):
            raise ValueError("add_edges takes problem edges (i < j) not yet in the LP")
        cols: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        d_rows = np.array(self._delta_rows, dtype=np.int64)
        i_rows = np.array(self._inside_rows, dtype=np.int64)
        dm = np.array(self._delta_masks) if self._delta_masks else np.zeros((0, p.n), bool)
        im = np.array(self._inside_masks) if self._inside_masks else np.zeros((0, p.n), bool)
        for a, b in pairs.tolist():
            rows = [a, b, p.n]
            coefs = [1.0, 1.0, float(p.cost[a, b])]
            if d_rows.size:
                hit = d_rows[dm[:, a] != dm[:, b]]
                rows += hit.tolist()
                coefs += [1.0] * hit.size
            if i_rows.size:
                hit = i_rows[im[:, a] & im[:, b]]
                rows += hit.tolist()
                coefs += [1.0] * hit.size
            cols.append(np.array(rows, dtype=np.int32))
            vals.append(np.array(coefs))
        starts = np.cumsum([0] + [c.size for c in cols[:-1]]).astype(np.int32)
        index = np.concatenate(cols).astype(np.int32)
        value = np.concatenate(vals)
        lower = self._lower_all[idx]
        upper = self._upper_all[idx]
        count = pairs.shape[0]
        self._h.addCols(count, np.zeros(count), lower, upper, index.size, starts, index, value)
        first = self.n_cols
        self.edges = np.concatenate([self.edges, pairs])
        new = np.arange(first, first + count)
        self.edge_col[i, j] = new
        self.edge_col[j, i] = new
        self.lower = np.r_[self.lower, lower]
        self.upper = np.r_[self.upper, upper]

    def missing_edges(self, mask: np.ndarray) -> np.ndarray:
        """Problem edges selected by the (n, n) boolean ``mask`` that are not LP columns."""
        sel = np.triu(mask, 1) & (self.edge_col < 0) & (self._all_index >= 0)
        i, j = np.nonzero(sel)
        return np.stack([i, j], axis=1)

    def edge_reduced_costs(self, res: LpResult) -> np.ndarray:
        """(n, n) reduced cost c - a^T pi of every edge's column, in the LP or not (inf where
        the problem has no edge): the degree, budget and cut rows' entries of the edge."""
        assert res.row_duals is not None and res.reduced_costs is not None
        p = self.problem
        n = p.n
        pi = res.row_duals
        length = np.where(np.isfinite(p.cost), p.cost, 0.0)
        rc = -(pi[:n][:, None] + pi[:n][None, :]) - pi[n] * length
        if self._delta_rows:
            h = np.array(self._delta_masks, dtype=float)
            w = pi[np.array(self._delta_rows)]
            single = (w[:, None] * h).sum(axis=0)
            rc -= single[:, None] + single[None, :] - 2.0 * (h.T * w) @ h
        if self._inside_rows:
            h = np.array(self._inside_masks, dtype=float)
            w = pi[np.array(self._inside_rows)]
            rc -= (h.T * w) @ h
        rc = np.where(self._all_index >= 0, rc, np.inf)
        # columns in the LP: the solver's own values (they include the logical rows)
        e = self.edges
        rc[e[:, 0], e[:, 1]] = res.reduced_costs[self.k :]
        rc[e[:, 1], e[:, 0]] = res.reduced_costs[self.k :]
        np.fill_diagonal(rc, np.inf)
        return rc

    # --- rows ---------------------------------------------------------------------------------
    def gsec_row(self, nodes: np.ndarray, key: int) -> Row:
        """The GSEC for set ``nodes`` (root not in it) and key node ``key``, sparser form."""
        p = self.problem
        in_set = np.zeros(p.n, dtype=bool)
        in_set[nodes] = True
        e = self.edges
        crossing = np.flatnonzero(in_set[e[:, 0]] != in_set[e[:, 1]]) + self.k
        inside = np.flatnonzero(in_set[e[:, 0]] & in_set[e[:, 1]]) + self.k
        others = nodes[nodes != key]
        opt_others = others[~p.mandatory[others]]
        if crossing.size + 1 <= inside.size + opt_others.size:
            # y(delta(S)) - 2 x_k >= 0, or y(delta(S)) >= 2 for a mandatory k
            if p.mandatory[key]:
                return Row(crossing, np.ones(crossing.size), 2.0, _INF, "delta", in_set)
            cols = np.r_[crossing, self.x_col[key]]
            coefs = np.r_[np.ones(crossing.size), -2.0]
            return Row(cols, coefs, 0.0, _INF, "delta", in_set)
        # sum_{E(S)} y - sum_{S\k, optional} x <= #mandatory in S \ k
        cols = np.r_[inside, self.x_col[opt_others]]
        coefs = np.r_[np.ones(inside.size), -np.ones(opt_others.size)]
        upper = float(np.count_nonzero(p.mandatory[others]))
        return Row(cols, coefs, -_INF, upper, "inside", in_set)

    def logical_row(self, col: int, node: int) -> Row:
        """y_e - x_i <= 0 for the edge column ``col`` and its optional end ``node``."""
        return Row(np.array([col, self.x_col[node]]), np.array([1.0, -1.0]), -_INF, 0.0, "logical")

    def add_rows(self, rows: list[Row]) -> None:
        add_highs_rows(self._h, rows)
        for offset, r in enumerate(rows):
            if r.kind == "delta" and r.mask is not None:
                self._delta_masks.append(r.mask)
                self._delta_rows.append(self.n_rows + offset)
            elif r.kind == "inside" and r.mask is not None:
                self._inside_masks.append(r.mask)
                self._inside_rows.append(self.n_rows + offset)
        self.n_rows += len(rows)

    # --- bounds and solves ----------------------------------------------------------------------
    def set_bounds(self, cols: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        change_highs_col_bounds(self._h, cols, lower, upper)

    def solve(self, time_limit_s: float) -> LpResult:
        status = run_lp(self._h, time_limit_s)
        if status != "optimal":
            return LpResult(status, None, np.inf)
        sol = self._h.getSolution()
        return LpResult(
            "optimal",
            np.asarray(sol.col_value, dtype=float),
            float(self._h.getInfo().objective_function_value),
            np.asarray(sol.col_dual, dtype=float),
            np.asarray(sol.row_dual, dtype=float),
        )

    def node_values(self, values: np.ndarray) -> np.ndarray:
        """(n,) x_i of every node (1 for mandatory ones) from the column values."""
        xv = np.ones(self.problem.n)
        xv[self.optional] = values[: self.k]
        return xv

    def edge_values(self, values: np.ndarray) -> np.ndarray:
        return values[self.k :]
