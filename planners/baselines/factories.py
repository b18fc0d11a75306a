"""The entry points of the base cases (5.7.2) and the perfect-information case (5.7.3): light
to import, each loads its planner when called."""

from __future__ import annotations

from planners.base import LazyFactory
from planners.baselines.params import LawnmowerParams, LoopParams, OracleParams, RandomParams

LAWNMOWER = LazyFactory(
    name="lawnmower",
    version="1.1.0",
    description="Straight-line patrol along parallel lanes (base case 1, Fig. 5.8)",
    Params=LawnmowerParams,
    planner="planners.baselines.lawnmower:LawnmowerPlanner",
)
LOOP = LazyFactory(
    name="loop",
    version="1.1.0",
    description="Looping patrol of paired lanes, racetrack after racetrack (base case 2, Fig. 5.9)",
    Params=LoopParams,
    planner="planners.baselines.loop:LoopPlanner",
)
RANDOM = LazyFactory(
    name="random",
    version="1.0.0",
    description="Random waypoints in the area, renewed on arrival or after 50 s (base case 3)",
    Params=RandomParams,
    planner="planners.baselines.random_waypoints:RandomWaypointPlanner",
)
ORACLE = LazyFactory(
    name="oracle",
    version="1.1.0",
    description="Perfect-information case (5.7.3): all visiting orders by (5.36), sees the truth",
    Params=OracleParams,
    planner="planners.baselines.oracle:OraclePlanner",
    oracle=True,
)
