"""One LP/MIP model, built with PuLP, changed and re-solved many times: the interface
(:class:`LpMipModel`) and its row, column and outcome types; :func:`make_model` picks a back end.

:class:`planners.tsp_highs.HighsModel` hands the PuLP problem to a ``highspy.Highs`` object once
(vectorised, in the column order the caller gives) and then works on that object: rows and
columns are appended (``addRows``, ``addCols``), bounds changed, inactive rows and useless columns
deleted, and the LP re-solved warm by the dual simplex from the previous basis (presolve off).

Lazy constraints: HiGHS 1.16 (highspy) lists a ``kCallbackMipDefineLazyConstraints`` callback
type, but the callback input (``HighsCallbackInput``) only carries ``user_interrupt`` and a user
solution, so a callback cannot add a row and HiGHS's MIP cannot take lazy subtour constraints
(HiGHS issues #1837, #3078). Interrupting its MIP at each integer solution with subtours and
re-solving restarts its search every time (tried: 11–37 s for 120 cities, no faster than solving
each round's MIP to the end), so the binary formulation is searched by our own branch-and-cut on
this LP (:mod:`planners.tsp_branch_cut`).

:class:`planners.tsp_cbc.CbcModel` keeps the PuLP problem and re-solves it with
``pulp.PULP_CBC_CMD`` (a separate process each time), changing the PuLP problem instead; slower,
same interface.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import highspy
import numpy as np
import pulp
from highspy import _core

INF = math.inf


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
    """``status``: optimal, time_limit, infeasible or failed. ``bound`` is a proven lower bound
    for this model (−inf if the solver did not report one)."""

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

    def inactive_rows(self) -> np.ndarray | None:
        """Rows whose slack is basic in the last LP (safe to delete), None if not known."""
        ...

    def delete_rows(self, rows: np.ndarray) -> None: ...

    def solve_lp(self, time_limit_s: float) -> LpOutcome: ...

    def solve_mip(
        self, time_limit_s: float, start: np.ndarray | None, abs_gap: float
    ) -> MipOutcome:
        """Solve with integrality; ``start`` is a feasible column vector to begin from."""
        ...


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


def make_model(
    prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable], solver: str
) -> LpMipModel:
    """The back end named ``solver`` ("highs" or "cbc") holding ``prob``."""
    # Imported here: the back ends import the row and outcome types above.
    from planners.tsp_cbc import CbcModel
    from planners.tsp_highs import HighsModel

    if solver == "highs":
        return HighsModel(prob, variables)
    if solver == "cbc":
        return CbcModel(prob, variables)
    raise ValueError(f"solver must be 'highs' or 'cbc', got {solver!r}")
