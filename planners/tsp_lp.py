"""One LP/MIP model, built with PuLP, solved repeatedly while rows are added.

:class:`HighsModel` hands the PuLP problem to a ``highspy.Highs`` object once (vectorised, in the
column order the caller gives) and then works on that object: cut rows are appended with
``addRows`` and the LP is re-solved warm by the dual simplex from the previous basis. HiGHS 1.16
has a ``kCallbackMipDefineLazyConstraints`` callback type, but its callback input offers no way to
pass constraints back (only ``user_interrupt`` and ``user_solution``), so lazy constraints are not
available; instead the improving-solution callback flags an integer solution that violates a lazy
constraint and the MIP is interrupted, the rows are added and the MIP re-solved
(see :mod:`planners.tsp_dfj`).

:class:`CbcModel` keeps the PuLP problem and re-solves it with ``pulp.PULP_CBC_CMD`` (a separate
process each time), adding the rows to the PuLP problem; slower but the same interface.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import highspy
import numpy as np
import pulp
from highspy import _core

INF = math.inf

#: Called with an improving MIP solution (column values); returns True to stop the MIP early.
SolutionHook = Callable[[np.ndarray], bool]


@dataclass(frozen=True)
class CutRow:
    """A row lower ≤ Σ coefs·x[cols] ≤ upper (use ±inf for a one-sided row)."""

    cols: np.ndarray
    coefs: np.ndarray
    lower: float
    upper: float


@dataclass(frozen=True)
class LpOutcome:
    """``status``: optimal, time_limit, infeasible or failed. ``reduced_costs`` (per column) and
    ``row_duals`` (per row, in the order rows were added) follow c − Aᵀy: for a minimisation a
    ≤ row has y ≤ 0."""

    status: str
    x: np.ndarray | None
    objective: float
    reduced_costs: np.ndarray | None
    row_duals: np.ndarray | None


@dataclass(frozen=True)
class MipOutcome:
    """``status``: optimal, time_limit, interrupted, infeasible or failed. ``bound`` is a proven
    lower bound for this model (−inf if the solver did not report one)."""

    status: str
    x: np.ndarray | None
    objective: float
    bound: float


@dataclass(frozen=True)
class NewColumn:
    """A column to append: objective ``cost``, bounds, and its entries ``coefs`` in ``rows``."""

    cost: float
    lower: float
    upper: float
    rows: np.ndarray
    coefs: np.ndarray


class LpMipModel(Protocol):
    """The operations the TSP solvers need from a solver back end. ``dual_precision`` is the
    relative accuracy of the duals it reports (reduced costs computed from them are trusted to
    this times the largest cost)."""

    n_cols: int
    dual_precision: float

    def add_rows(self, rows: Sequence[CutRow]) -> None: ...

    def add_cols(self, cols: Sequence[NewColumn]) -> None: ...

    def set_col_bounds(self, cols: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None: ...

    def delete_cols(self, cols: np.ndarray) -> None: ...

    def solve_lp(self, time_limit_s: float) -> LpOutcome: ...

    def solve_mip(
        self,
        time_limit_s: float,
        start: np.ndarray | None,
        abs_gap: float,
        on_solution: SolutionHook | None = None,
    ) -> MipOutcome: ...


def new_quiet_highs() -> highspy.Highs:
    """A ``highspy.Highs`` with ``output_flag`` off *before* anything can log.

    ``highspy.Highs()`` prints the HiGHS banner on stdout as it is built (its constructor enables
    callbacks before any option can be set), which would corrupt JSON printed on stdout. This
    repeats that constructor with the option set first; if highspy's internals change, it falls
    back to the plain constructor.
    """
    try:
        h = highspy.Highs.__new__(highspy.Highs)
        _core._Highs.__init__(h)
        h.setOptionValue("output_flag", False)
        h.callbacks = [
            highspy.highs.HighsCallback(highspy.cb.HighsCallbackType(i), h)
            for i in range(int(highspy.cb.HighsCallbackType.kCallbackMax) + 1)
        ]
        h.enableCallbacks()
        return h
    except (AttributeError, TypeError):  # pragma: no cover - depends on the highspy version
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        return h


def _model_status(status: highspy.HighsModelStatus) -> str:
    s = highspy.HighsModelStatus
    if status == s.kOptimal:
        return "optimal"
    if status == s.kTimeLimit:
        return "time_limit"
    if status == s.kInterrupt:
        return "interrupted"
    if status in (s.kInfeasible, s.kUnboundedOrInfeasible):
        return "infeasible"
    return "failed"


class HighsModel:
    """A PuLP problem living in one ``highspy.Highs`` object (see the module docstring)."""

    dual_precision = 1e-9  # duals in double precision, optimal to HiGHS's 1e-7 tolerance

    def __init__(self, prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable]) -> None:
        self.n_cols = len(variables)
        self._integer = np.array([v.cat == pulp.LpInteger for v in variables], dtype=bool)
        self._h = new_quiet_highs()
        self._h.passModel(_highs_lp(prob, variables))
        self._h.setOptionValue("mip_rel_gap", 0.0)
        self._integral_now = bool(self._integer.any())

    def set_threads(self, threads: int) -> None:
        self._h.setOptionValue("threads", threads)

    def add_rows(self, rows: Sequence[CutRow]) -> None:
        if not rows:
            return
        starts = np.cumsum([0] + [r.cols.size for r in rows[:-1]]).astype(np.int32)
        index = np.concatenate([r.cols for r in rows]).astype(np.int32)
        value = np.concatenate([r.coefs for r in rows]).astype(float)
        lower = np.array([r.lower for r in rows], dtype=float)
        upper = np.array([r.upper for r in rows], dtype=float)
        lower[np.isneginf(lower)] = -highspy.kHighsInf
        upper[np.isposinf(upper)] = highspy.kHighsInf
        self._h.addRows(len(rows), lower, upper, index.size, starts, index, value)

    def add_cols(self, cols: Sequence[NewColumn]) -> None:
        if not cols:
            return
        starts = np.cumsum([0] + [c.rows.size for c in cols[:-1]]).astype(np.int32)
        index = np.concatenate([c.rows for c in cols]).astype(np.int32)
        value = np.concatenate([c.coefs for c in cols]).astype(float)
        cost = np.array([c.cost for c in cols], dtype=float)
        lower = np.array([c.lower for c in cols], dtype=float)
        upper = np.array([c.upper for c in cols], dtype=float)
        self._h.addCols(len(cols), cost, lower, upper, index.size, starts, index, value)
        self._integer = np.r_[self._integer, np.zeros(len(cols), dtype=bool)]
        self.n_cols += len(cols)

    def set_col_bounds(self, cols: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        if cols.size == 0:
            return
        idx = cols.astype(np.int32)
        self._h.changeColsBounds(
            idx.size, idx, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        )

    def delete_cols(self, cols: np.ndarray) -> None:
        """Remove columns (later columns move down to close the gaps, order kept)."""
        if cols.size == 0:
            return
        idx = np.sort(cols).astype(np.int32)
        self._h.deleteCols(idx.size, idx)
        self._integer = np.delete(self._integer, idx)
        self.n_cols -= idx.size

    def _set_integrality(self, integral: bool) -> None:
        if integral == self._integral_now or not self._integer.any():
            return
        idx = np.flatnonzero(self._integer).astype(np.int32)
        kind = highspy.HighsVarType.kInteger if integral else highspy.HighsVarType.kContinuous
        self._h.changeColsIntegrality(idx.size, idx, np.array([kind] * idx.size))
        self._integral_now = integral

    def solve_lp(self, time_limit_s: float) -> LpOutcome:
        self._set_integrality(False)
        # Re-solves start from the last basis; presolve would only cost time (about a third).
        self._h.setOptionValue("presolve", "off")
        self._h.setOptionValue("time_limit", max(time_limit_s, 1e-3))
        self._h.run()
        status = _model_status(self._h.getModelStatus())
        if status != "optimal":
            return LpOutcome(status, None, INF, None, None)
        sol = self._h.getSolution()
        return LpOutcome(
            status,
            np.asarray(sol.col_value, dtype=float),
            float(self._h.getInfo().objective_function_value),
            np.asarray(sol.col_dual, dtype=float),
            np.asarray(sol.row_dual, dtype=float),
        )

    def solve_mip(
        self,
        time_limit_s: float,
        start: np.ndarray | None,
        abs_gap: float,
        on_solution: SolutionHook | None = None,
    ) -> MipOutcome:
        self._set_integrality(True)
        h = self._h
        h.setOptionValue("presolve", "choose")
        h.setOptionValue("time_limit", max(time_limit_s, 1e-3))
        h.setOptionValue("mip_abs_gap", abs_gap)
        if start is not None:
            sol = highspy.HighsSolution()
            sol.col_value = np.asarray(start, dtype=float).tolist()
            sol.value_valid = True
            h.setSolution(sol)
        stop = {"now": False}

        def improving(event: highspy.HighsCallbackEvent) -> None:
            if on_solution is not None and on_solution(np.array(event.data_out.mip_solution)):
                stop["now"] = True

        def interrupt(event: highspy.HighsCallbackEvent) -> None:
            # Always write the flag: HiGHS keeps it between runs once it has been set.
            event.interrupt(stop["now"])

        h.cbMipImprovingSolution.subscribe(improving)
        h.cbMipInterrupt.subscribe(interrupt)
        try:
            h.run()
        finally:
            h.cbMipImprovingSolution.unsubscribe(improving)
            h.cbMipInterrupt.unsubscribe(interrupt)
        status = _model_status(h.getModelStatus())
        info = h.getInfo()
        bound = float(info.mip_dual_bound) if math.isfinite(info.mip_dual_bound) else -INF
        if status == "infeasible":
            return MipOutcome(status, None, INF, INF)
        has_x = info.primal_solution_status == 2  # kSolutionStatusFeasible
        x = np.asarray(h.getSolution().col_value, dtype=float) if has_x else None
        objective = float(info.objective_function_value) if has_x else INF
        if status == "optimal" and x is not None and not math.isfinite(bound):
            bound = objective - abs_gap
        return MipOutcome(status, x, objective, bound)


def make_model(
    prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable], solver: str
) -> LpMipModel:
    """The back end named ``solver`` ("highs" or "cbc") holding ``prob``."""
    if solver == "highs":
        return HighsModel(prob, variables)
    if solver == "cbc":
        return CbcModel(prob, variables)
    raise ValueError(f"solver must be 'highs' or 'cbc', got {solver!r}")


def _highs_lp(prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable]) -> highspy.HighsLp:
    """The PuLP problem as a HighsLp, columns in the order of ``variables`` (vectorised)."""
    col_of = {id(v): k for k, v in enumerate(variables)}
    n = len(variables)
    sense = 1.0 if prob.sense == pulp.LpMinimize else -1.0
    cost = np.zeros(n)
    for var, coef in prob.objective.items():
        cost[col_of[id(var)]] = sense * coef
    lower = np.array([-INF if v.lowBound is None else v.lowBound for v in variables], dtype=float)
    upper = np.array([INF if v.upBound is None else v.upBound for v in variables], dtype=float)
    starts, index, value, row_lo, row_up = [0], [], [], [], []
    for con in prob.constraints():
        for var, coef in con.items():
            if coef != 0:
                index.append(col_of[id(var)])
                value.append(coef)
        starts.append(len(index))
        lo, up = con.getLb(), con.getUb()
        row_lo.append(-INF if lo is None else lo)
        row_up.append(INF if up is None else up)
    lp = highspy.HighsLp()
    lp.num_col_ = n
    lp.num_row_ = len(row_lo)
    lp.col_cost_ = cost
    lp.col_lower_ = np.where(np.isinf(lower), -highspy.kHighsInf, lower)
    lp.col_upper_ = np.where(np.isinf(upper), highspy.kHighsInf, upper)
    lp.row_lower_ = np.where(np.isneginf(row_lo), -highspy.kHighsInf, np.array(row_lo, dtype=float))
    lp.row_upper_ = np.where(np.isposinf(row_up), highspy.kHighsInf, np.array(row_up, dtype=float))
    lp.offset_ = sense * float(prob.objective.constant)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.num_col_ = n
    lp.a_matrix_.num_row_ = len(row_lo)
    lp.a_matrix_.start_ = np.array(starts, dtype=np.int32)
    lp.a_matrix_.index_ = np.array(index, dtype=np.int32)
    lp.a_matrix_.value_ = np.array(value, dtype=float)
    integer = [v.cat == pulp.LpInteger for v in variables]
    if any(integer):
        kind = highspy.HighsVarType
        lp.integrality_ = [kind.kInteger if flag else kind.kContinuous for flag in integer]
    return lp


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
        self,
        time_limit_s: float,
        start: np.ndarray | None,
        abs_gap: float,
        on_solution: SolutionHook | None = None,
    ) -> MipOutcome:
        # on_solution is ignored: the CBC command line offers no callbacks.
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
