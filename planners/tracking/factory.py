"""The ``tracking-ocp`` planner's entry point: light to import, it loads CasADi when called."""

from __future__ import annotations

from planners.base import LazyFactory
from planners.tracking.params import TrackingOcpParams

TRACKING_OCP = LazyFactory(
    name="tracking-ocp",
    version="1.0.0",
    description=(
        "Chapter 4 tracking OCP (4.4)-(4.7) in a receding horizon: one UAV reduces the "
        "position uncertainty of every track; CasADi/IPOPT, warm-started"
    ),
    Params=TrackingOcpParams,
    planner="planners.tracking.planner:TrackingOcpPlanner",
)
