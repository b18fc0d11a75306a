"""The LP relaxation of the team problem (:mod:`planners.routing.team.problem`), held in one
HiGHS object and re-solved warm.

Columns, leg after leg: x^l_i for each cell of leg l (bounds [0, 1]), then y^l_e for each edge
of leg l (bounds from the leg: locked edges [1, 1], the open leg's {start, Z} [1, 2]). All of a
leg's edges are columns from the start (the legs are pruned to what their caps allow). The
objective minimises -sum p_i x^l_i (5.24a). Rows:

    y^l(delta(i)) = 2  (the leg's start, end and Z),  y^l(delta(i)) - 2 x^l_i = 0  (its cells)
    sum_l x^l_i <= 1                                      (a cell in two or more legs)
    sum_{l in cap} sum_e d_e y^l_e <= cap                 (5.24b), one row per cap
    sum_{l in cap} sum_i x^l_i <= floor((cap - sum_l c_l) / d_min)     (cardinality)

The cardinality rows are the caps rounded: cells are at least d_min apart, so a leg from a to
b through k >= 1 cells is at least d(a, first) + (k - 1) d_min + d(last, b) long, and
k d_min + c_l with c_l = min(d(a, b), min_i d(a, i) + min_i d(i, b) - d_min) bounds every leg's
length from below for every k (the open leg has no b: its terms are 0). On a grid of cells of
equal prize they are what makes the bound tight (the LP alone spreads the budget over fractional
cells).

followed by the cuts added while solving: per leg, the generalized subtour elimination
constraints (GSEC) in the sparser of their two forms, y^l(delta(S)) >= 2 x^l_k or
sum_{E(S)} y^l_e <= sum_{S \\ k} x^l_i, and the logical bounds y^l_e <= x^l_i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import highspy
import numpy as np

from planners.lp.highs import (
    add_highs_rows,
    change_highs_col_bounds,
    new_quiet_highs,
    run_lp,
)
from planners.routing.team.problem import Leg, TeamProblem

_INF = highspy.kHighsInf


@dataclass(frozen=True)
class LpResult:
    """``status``: optimal, infeasible, time_limit or failed; ``values`` every column;
    ``objective`` = -(prize bound); ``reduced_costs`` per column."""

    status: str
    values: np.ndarray | None
    objective: float
    reduced_costs: np.ndarray | None = None


@dataclass(frozen=True)
class Row:
    """lower <= coefs . x[cols] <= upper."""

    cols: np.ndarray
    coefs: np.ndarray
    lower: float
    upper: float


@dataclass(frozen=True, eq=False)
class LegColumns:
    """Where leg l's columns are: x of its local cell k at ``x0 + k``, y of its edge e at
    ``y0 + e``; ``x_col`` (n_l,) the x column of each local node (-1: mandatory)."""

    x0: int
    y0: int
    x_col: np.ndarray


class TeamLp:
    """The relaxation of one :class:`TeamProblem`."""

    def __init__(self, problem: TeamProblem) -> None:
        self.problem = problem
        self.cols: list[LegColumns] = []
        cost, lower, upper = [], [], []
        offset = 0
        for leg in problem.legs:
            cells = leg.cells
            x_col = np.full(leg.n, -1, dtype=np.int64)
            x_col[cells] = offset + np.arange(cells.size)
            self.cols.append(LegColumns(offset, offset + cells.size, x_col))
            cost += [-problem.prize[leg.nodes[cells]], np.zeros(leg.edges.shape[0])]
            lower += [np.zeros(cells.size), leg.lower]
            upper += [np.ones(cells.size), leg.upper]
            offset += cells.size + leg.edges.shape[0]
        self.n_cols = offset
        self.lower = np.concatenate(lower) if lower else np.zeros(0)
        self.upper = np.concatenate(upper) if upper else np.zeros(0)
        self._h = new_quiet_highs()
        self._h.passModel(self._model(np.concatenate(cost) if cost else np.zeros(0)))
        self._h.setOptionValue("presolve", "off")

    # --- the model ----------------------------------------------------------------------------
    def _model(self, cost: np.ndarray) -> highspy.HighsLp:
        rows: list[Row] = []
        for leg, cols in zip(self.problem.legs, self.cols, strict=True):
            rows += self._degree_rows(leg, cols)
        rows += self._cell_rows()
        rows += self._cap_rows()
        rows += self._cardinality_rows()
        lp = highspy.HighsLp()
        lp.num_col_ = self.n_cols
        lp.num_row_ = len(rows)
        lp.col_cost_ = cost
        lp.col_lower_ = self.lower
        lp.col_upper_ = self.upper
        lp.row_lower_ = np.array([r.lower for r in rows])
        lp.row_upper_ = np.array([r.upper for r in rows])
        starts = np.cumsum([0] + [r.cols.size for r in rows]).astype(np.int32)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.num_col_ = self.n_cols
        lp.a_matrix_.num_row_ = len(rows)
        lp.a_matrix_.start_ = starts
        lp.a_matrix_.index_ = np.concatenate([r.cols for r in rows]).astype(np.int32)
        lp.a_matrix_.value_ = np.concatenate([r.coefs for r in rows]).astype(float)
        self.n_rows = len(rows)
        return lp

    @staticmethod
    def _degree_rows(leg: Leg, cols: LegColumns) -> list[Row]:
        rows = []
        e = leg.edges
        for i in range(leg.n):
            at = np.flatnonzero((e[:, 0] == i) | (e[:, 1] == i)) + cols.y0
            if leg.mandatory[i]:
                rows.append(Row(at, np.ones(at.size), 2.0, 2.0))
            else:
                c = np.r_[at, cols.x_col[i]]
                rows.append(Row(c, np.r_[np.ones(at.size), -2.0], 0.0, 0.0))
        return rows

    def _cell_rows(self) -> list[Row]:
        """sum_l x^l_i <= 1 for the cells two or more legs may visit."""
        where: dict[int, list[int]] = {}
        for leg, cols in zip(self.problem.legs, self.cols, strict=True):
            for k in leg.cells.tolist():
                where.setdefault(int(leg.nodes[k]), []).append(int(cols.x_col[k]))
        return [Row(np.array(c), np.ones(len(c)), -_INF, 1.0) for c in where.values() if len(c) > 1]

    def _cap_rows(self) -> list[Row]:
        rows = []
        for ids, cap in self.problem.caps():
            cs, vs = [], []
            for i in ids:
                leg, cols = self.problem.legs[i], self.cols[i]
                length = leg.cost[leg.edges[:, 0], leg.edges[:, 1]]
                real = length > 0.0
                cs.append(cols.y0 + np.flatnonzero(real))
                vs.append(length[real])
            c = np.concatenate(cs) if cs else np.zeros(0, dtype=np.int64)
            rows.append(Row(c, np.concatenate(vs) if vs else np.zeros(0), -_INF, cap))
        return rows

    def _cardinality_rows(self) -> list[Row]:
        """sum of x over a cap's legs <= floor((cap - sum_l c_l) / d_min) (module docstring)."""
        p = self.problem
        cells = np.arange(p.n_uavs + p.n_objects, p.n)
        if cells.size < 2:
            return []
        sub = p.d[np.ix_(cells, cells)]
        d_min = float(np.min(sub[~np.eye(cells.size, dtype=bool)]))
        if not d_min > 0.0:
            return []
        rows = []
        for ids, cap in p.caps():
            cols, fixed = [], 0.0
            for i in ids:
                leg, lc = p.legs[i], self.cols[i]
                own = leg.nodes[leg.cells]
                start = int(leg.nodes[0])
                if own.size == 0:
                    fixed += 0.0 if leg.open_end else float(p.d[start, leg.nodes[1]])
                    continue
                first = float(p.d[start, own].min())
                last = 0.0 if leg.open_end else float(p.d[own, leg.nodes[1]].min())
                direct = 0.0 if leg.open_end else float(p.d[start, leg.nodes[1]])
                fixed += min(direct, first + last - d_min)
                cols.append(lc.x_col[leg.cells])
            if not cols:
                continue
            c = np.concatenate(cols)
            most = math.floor((cap - fixed) / d_min + 1e-9)
            if most < c.size:
                rows.append(Row(c, np.ones(c.size), -_INF, float(max(0, most))))
        return rows

    # --- cuts ---------------------------------------------------------------------------------
    def gsec_row(self, leg_index: int, nodes: np.ndarray, key: int) -> Row:
        """The GSEC of leg ``leg_index`` for local set ``nodes`` (root not in it) and key node
        ``key``, in its sparser form."""
        leg, cols = self.problem.legs[leg_index], self.cols[leg_index]
        in_set = np.zeros(leg.n, dtype=bool)
        in_set[nodes] = True
        e = leg.edges
        crossing = np.flatnonzero(in_set[e[:, 0]] != in_set[e[:, 1]]) + cols.y0
        inside = np.flatnonzero(in_set[e[:, 0]] & in_set[e[:, 1]]) + cols.y0
        others = nodes[nodes != key]
        opt_others = others[~leg.mandatory[others]]
        if crossing.size + 1 <= inside.size + opt_others.size:
            if leg.mandatory[key]:
                return Row(crossing, np.ones(crossing.size), 2.0, _INF)
            c = np.r_[crossing, cols.x_col[key]]
            return Row(c, np.r_[np.ones(crossing.size), -2.0], 0.0, _INF)
        c = np.r_[inside, cols.x_col[opt_others]]
        coefs = np.r_[np.ones(inside.size), -np.ones(opt_others.size)]
        upper = float(np.count_nonzero(leg.mandatory[others]))
        return Row(c, coefs, -_INF, upper)

    def logical_row(self, leg_index: int, edge: int, node: int) -> Row:
        """y^l_e - x^l_i <= 0 for edge ``edge`` of leg ``leg_index`` and its cell ``node``."""
        cols = self.cols[leg_index]
        return Row(np.array([cols.y0 + edge, cols.x_col[node]]), np.array([1.0, -1.0]), -_INF, 0.0)

    def add_rows(self, rows: list[Row]) -> None:
        add_highs_rows(self._h, rows)
        self.n_rows += len(rows)

    # --- solving ------------------------------------------------------------------------------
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
        )

    # --- reading a point ----------------------------------------------------------------------
    def leg_values(self, values: np.ndarray, leg_index: int) -> tuple[np.ndarray, np.ndarray]:
        """(x (n_l,) with 1 for mandatory nodes, y (m_l,)) of one leg."""
        leg, cols = self.problem.legs[leg_index], self.cols[leg_index]
        x = np.ones(leg.n)
        cells = leg.cells
        x[cells] = values[cols.x0 : cols.x0 + cells.size]
        y = values[cols.y0 : cols.y0 + leg.edges.shape[0]]
        return x, y
