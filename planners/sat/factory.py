"""The ``sat`` planners' entry points: light to import, each loads its pipeline (the
prize-collecting branch-and-cut, CasADi's OCP) when called. ``SAT`` is the improved planner for
one or several UAVs, the newest version and so ``sat``; ``SAT_V1`` the thesis's (Fig. 5.4),
``sat@1``."""

from __future__ import annotations

from planners.base import LazyFactory
from planners.sat.params import SatParams
from planners.sat.params2 import Sat2Params

SAT = LazyFactory(
    name="sat",
    version="2.2.0",
    description=(
        "Ch. 5 search and track, improved and for several UAVs: search belief, team mPCTSP, "
        "trail + OCP per UAV"
    ),
    Params=Sat2Params,
    planner="planners.sat.planner2:Sat2Planner",
)
SAT_V1 = LazyFactory(
    name="sat",
    version="1.0.0",
    description="Ch. 5 search and track: mPCTSP + cycle traversal + trail + OCP (Fig. 5.4)",
    Params=SatParams,
    planner="planners.sat.planner:SatPlanner",
)
