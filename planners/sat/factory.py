"""The ``sat`` planner's entry point: light to import, it loads the pipeline (the PCTSP's
branch-and-cut, CasADi's OCP) when called."""

from __future__ import annotations

from planners.base import LazyFactory
from planners.sat.params import SatParams

SAT = LazyFactory(
    name="sat",
    version="1.0.0",
    description="Ch. 5 search and track: mPCTSP + cycle traversal + trail + OCP (Fig. 5.4)",
    Params=SatParams,
    planner="planners.sat.planner:SatPlanner",
)
