"""The HiGHS back end of :mod:`planners.lp.model`: one ``highspy.Highs`` object per model."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import highspy
import numpy as np
import pulp
from highspy import _core

from planners.lp.model import INF, CutRow, LpOutcome, MipOutcome, NewColumn
from sat_replay import stop


class SparseRow(Protocol):
    """lower <= coefs . x[cols] <= upper (CutRow here, the PCTSP's Row)."""

    @property
    def cols(self) -> np.ndarray: ...
    @property
    def coefs(self) -> np.ndarray: ...
    @property
    def lower(self) -> float: ...
    @property
    def upper(self) -> float: ...


def add_highs_rows(h: highspy.Highs, rows: Sequence[SparseRow]) -> None:
    """Append sparse rows (each with ``cols``, ``coefs``, ``lower``, ``upper``) to a HiGHS
    model in one call; infinite bounds become HiGHS's infinity."""
    if not rows:
        return
    starts = np.cumsum([0] + [r.cols.size for r in rows[:-1]]).astype(np.int32)
    index = np.concatenate([r.cols for r in rows]).astype(np.int32)
    value = np.concatenate([r.coefs for r in rows]).astype(float)
    lower = np.array([r.lower for r in rows], dtype=float)
    upper = np.array([r.upper for r in rows], dtype=float)
    lower[np.isneginf(lower)] = -highspy.kHighsInf
    upper[np.isposinf(upper)] = highspy.kHighsInf
    h.addRows(len(rows), lower, upper, index.size, starts, index, value)


def change_highs_col_bounds(
    h: highspy.Highs, cols: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> None:
    """Set the bounds of columns ``cols`` of a HiGHS model (nothing for no columns)."""
    if cols.size == 0:
        return
    idx = cols.astype(np.int32)
    h.changeColsBounds(
        idx.size, idx, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    )


def new_quiet_highs() -> highspy.Highs:
    """A ``highspy.Highs`` with ``output_flag`` off *before* anything can log, whose solves
    end on a stop request (:func:`interrupt_on_stop`).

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
    except (AttributeError, TypeError):  # pragma: no cover - depends on the highspy version
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    for interrupts in (h.cbSimplexInterrupt, h.cbIpmInterrupt, h.cbMipInterrupt):
        interrupts.subscribe(interrupt_on_stop)
    return h


def interrupt_on_stop(event: highspy.highs.HighsCallbackEvent) -> None:
    """HiGHS's interrupt callback (simplex, interior point, MIP): ends the solve (model status
    kInterrupt) once a stop is requested (:mod:`sat_replay.stop`: Ctrl-C, SIGTERM). Python
    runs inside it, so a signal's handler runs during a long solve too."""
    if stop.requested():
        event.interrupt()


def run_lp(h: highspy.Highs, time_limit_s: float) -> str:
    """Solve the LP in ``h`` within ``time_limit_s`` more seconds: "optimal", "infeasible",
    "time_limit" (a stop request ends a solve as time would) or "failed"."""
    # HiGHS's time limit counts the object's whole run time, so add what has been used
    h.setOptionValue("time_limit", h.getRunTime() + max(time_limit_s, 1e-3))
    h.run()
    status = _model_status(h.getModelStatus())
    return "time_limit" if status == "interrupted" else status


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
        add_highs_rows(self._h, rows)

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
        change_highs_col_bounds(self._h, cols, lower, upper)

    def delete_cols(self, cols: np.ndarray) -> None:
        """Remove columns (later columns move down to close the gaps, order kept)."""
        if cols.size == 0:
            return
        idx = np.sort(cols).astype(np.int32)
        self._h.deleteCols(idx.size, idx)
        self._integer = np.delete(self._integer, idx)
        self.n_cols -= idx.size

    def inactive_rows(self) -> np.ndarray | None:
        basis = self._h.getBasis()
        if not basis.valid:
            return None
        status = np.array([int(v) for v in basis.row_status])
        return np.asarray(status == int(highspy.HighsBasisStatus.kBasic))

    def delete_rows(self, rows: np.ndarray) -> None:
        """Remove rows (later rows move down); with basic slacks the basis stays valid."""
        if rows.size == 0:
            return
        idx = np.sort(rows).astype(np.int32)
        self._h.deleteRows(idx.size, idx)

    def _set_time_limit(self, time_limit_s: float) -> None:
        """HiGHS compares ``time_limit`` with its run clock, which adds up every ``run()`` of
        this object: the limit for one more solve is that clock plus the time allowed."""
        self._h.setOptionValue("time_limit", self._h.getRunTime() + max(time_limit_s, 1e-3))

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
        self._set_time_limit(time_limit_s)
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
        self, time_limit_s: float, start: np.ndarray | None, abs_gap: float
    ) -> MipOutcome:
        self._set_integrality(True)
        h = self._h
        h.setOptionValue("presolve", "choose")
        self._set_time_limit(time_limit_s)
        h.setOptionValue("mip_abs_gap", abs_gap)
        if start is not None:
            sol = highspy.HighsSolution()
            sol.col_value = np.asarray(start, dtype=float).tolist()
            sol.value_valid = True
            h.setSolution(sol)
        h.run()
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
