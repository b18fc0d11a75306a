"""The ``visitation`` planner's entry point: light to import, it loads the MILP back ends
(HiGHS, PuLP) when called."""

from __future__ import annotations

from planners.base import LazyFactory
from planners.visitation.params import VisitationParams

VISITATION = LazyFactory(
    name="visitation",
    version="1.0.0",
    description="Ch. 3 MILP target visitation (MTZ) for several UAVs, Dubins first legs",
    Params=VisitationParams,
    planner="planners.visitation.planner:VisitationPlanner",
)
