"""The CBC back end of :mod:`planners.lp.model`: the PuLP problem re-solved by
``pulp.PULP_CBC_CMD``, a separate process per solve."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import pulp

from planners.lp.model import INF, CutRow, LpOutcome, MipOutcome, NewColumn


class CbcModel:
    """The PuLP problem re-solved by CBC (``pulp.PULP_CBC_CMD``) after each change."""

    dual_precision = 1e-6  # CBC's solution file prints about eight significant digits

    def __init__(self, prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable]) -> None:
        self.n_cols = len(variables)
        self._prob = prob
        self._vars = list(variables)
        self._n_rows = 0

    def add_rows(self, rows: Sequence[CutRow]) -> None:
        for row in rows:
            expr = pulp.LpAffineExpression(
                zip((self._vars[k] for k in row.cols.tolist()), row.coefs.tolist(), strict=True)
            )
            self._n_rows += 1
            name = f"cut_{self._n_rows}"
            if row.lower == row.upper:
                self._prob += (expr == row.upper), name
            elif math.isfinite(row.upper) and not math.isfinite(row.lower):
                self._prob += (expr <= row.upper), name
            elif math.isfinite(row.lower) and not math.isfinite(row.upper):
                self._prob += (expr >= row.lower), name
            else:  # one PuLP constraint per row keeps row indices equal to HiGHS's
                raise ValueError("CbcModel rows must be one-sided or equalities")

    def add_cols(self, cols: Sequence[NewColumn]) -> None:
        rows = self._prob.constraints()
        for col in cols:
            var = self._prob.add_variable(f"c_{len(self._vars)}", col.lower, col.upper)
            self._prob.objective.addterm(var, col.cost)
            for r, coef in zip(col.rows.tolist(), col.coefs.tolist(), strict=True):
                rows[r].expr.addterm(var, coef)
            self._vars.append(var)
        self.n_cols = len(self._vars)

    def set_col_bounds(self, cols: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        for k, lo, up in zip(
            cols.tolist(), np.asarray(lower).tolist(), np.asarray(upper).tolist(), strict=True
        ):
            self._vars[k].lowBound = lo
            self._vars[k].upBound = up

    def delete_cols(self, cols: np.ndarray) -> None:
        """Drop columns from this model's numbering; the PuLP variables stay in the problem,
        fixed at 0 (the same LP; PuLP has no way to remove a variable it has written)."""
        gone = set(np.asarray(cols).tolist())
        for k in gone:
            self._vars[k].lowBound = self._vars[k].upBound = 0
        self._vars = [v for k, v in enumerate(self._vars) if k not in gone]
        self.n_cols = len(self._vars)

    def inactive_rows(self) -> np.ndarray | None:
        return None  # PuLP does not report a basis; rows are never purged with CBC

    def delete_rows(self, rows: np.ndarray) -> None:
        raise NotImplementedError("CbcModel keeps every row (no basis information)")

    def _values(self) -> np.ndarray:
        return np.array([v.varValue or 0.0 for v in self._vars], dtype=float)

    def solve_lp(self, time_limit_s: float) -> LpOutcome:
        solver = pulp.PULP_CBC_CMD(mip=False, msg=False, timeLimit=max(time_limit_s, 1.0))
        self._prob.solve(solver)
        if self._prob.status != pulp.LpStatusOptimal:
            status = "infeasible" if self._prob.status == pulp.LpStatusInfeasible else "time_limit"
            return LpOutcome(status, None, INF, None, None)
        x = self._values()
        rc = np.array([v.dj or 0.0 for v in self._vars], dtype=float)
        duals = np.array([c.pi or 0.0 for c in self._prob.constraints()], dtype=float)
        return LpOutcome("optimal", x, float(pulp.value(self._prob.objective)), rc, duals)

    def solve_mip(
        self, time_limit_s: float, start: np.ndarray | None, abs_gap: float
    ) -> MipOutcome:
        if start is not None:
            for var, val in zip(self._vars, start.tolist(), strict=True):
                var.setInitialValue(val)
        solver = pulp.PULP_CBC_CMD(
            mip=True,
            msg=False,
            timeLimit=max(time_limit_s, 1.0),
            gapRel=0.0,
            gapAbs=abs_gap,
            warmStart=start is not None,
        )
        t0 = time.perf_counter()
        self._prob.solve(solver)
        elapsed = time.perf_counter() - t0
        status, sol_status = self._prob.status, self._prob.sol_status
        if status == pulp.LpStatusInfeasible:
            return MipOutcome("infeasible", None, INF, INF)
        if status != pulp.LpStatusOptimal:
            return MipOutcome("failed" if elapsed < time_limit_s else "time_limit", None, INF, -INF)
        x = self._values()
        # CBC's integer values carry its tolerance (0.9999999): round them before pricing the
        # solution, so the bound below is the incumbent's exact objective minus the gap.
        integer = np.array([v.cat == pulp.LpInteger for v in self._vars])
        x[integer] = np.round(x[integer])
        cost = np.array([self._prob.objective.get(v, 0.0) for v in self._vars], dtype=float)
        objective = float(cost @ x + self._prob.objective.constant)
        if sol_status == pulp.LpSolutionOptimal:
            return MipOutcome("optimal", x, objective, objective - abs_gap)
        # "Stopped on time": a feasible solution, no bound reported through PuLP.
        return MipOutcome("time_limit", x, objective, -INF)
