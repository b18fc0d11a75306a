"""Planner plug-ins for sat_replay (registered through the ``sat_replay.planners`` entry points)."""
