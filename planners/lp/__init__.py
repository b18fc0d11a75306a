"""LP/MIP models built with PuLP and re-solved many times (:mod:`planners.lp.model`), held by
the HiGHS back end (:mod:`planners.lp.highs`) or the CBC one (:mod:`planners.lp.cbc`);
:func:`make_model` picks one by name."""

from __future__ import annotations

from collections.abc import Sequence

import pulp

from planners.lp.cbc import CbcModel
from planners.lp.highs import HighsModel
from planners.lp.model import LpMipModel


def make_model(
    prob: pulp.LpProblem, variables: Sequence[pulp.LpVariable], solver: str
) -> LpMipModel:
    """The back end named ``solver`` ("highs" or "cbc") holding ``prob``."""
    if solver == "highs":
        return HighsModel(prob, variables)
    if solver == "cbc":
        return CbcModel(prob, variables)
    raise ValueError(f"solver must be 'highs' or 'cbc', got {solver!r}")
