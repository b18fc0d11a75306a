"""One LP/MIP model, built with PuLP, changed and re-solved many times: the interface
(:class:`LpMipModel`) and its row, column and outcome types; :func:`planners.lp.make_model`
picks a back end.

:class:`planners.lp.highs.HighsModel` hands the PuLP problem to a ``highspy.Highs`` object once
(vectorised, in the column order the caller gives) and then works on that object: rows and
columns are appended (``addRows``, ``addCols``), bounds changed, inactive rows and useless columns
deleted, and the LP re-solved warm by the dual simplex from the previous basis (presolve off).

Lazy constraints: HiGHS 1.16 (highspy) lists a ``kCallbackMipDefineLazyConstraints`` callback
type, but the callback input (``HighsCallbackInput``) only carries ``user_interrupt`` and a user
solution, so a callback cannot add a row and HiGHS's MIP cannot take lazy subtour constraints
(HiGHS issues #1837, #3078). Interrupting its MIP at each integer solution with subtours and
re-solving restarts its search every time (tried: 11–37 s for 120 cities, no faster than solving
each round's MIP to the end), so the binary formulation is searched by our own branch-and-cut on
this LP (:mod:`planners.routing.tsp.branch_cut`).

:class:`planners.lp.cbc.CbcModel` keeps the PuLP problem and re-solves it with
``pulp.PULP_CBC_CMD`` (a separate process each time), changing the PuLP problem instead; slower,
same interface.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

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
