"""Regenerate the simulated sample logs in logs/ (the imported real flight is made by
``sat-replay import``; see logs/README.md). Each is small: a few minutes of mission.

    .venv/bin/python -m tools.make_sample_logs
"""

from __future__ import annotations

import json
from pathlib import Path

from sat_replay.mission.run import prepare, run_prepared

LOGS = Path(__file__).resolve().parents[1] / "logs"

# name, scenario, planner, seed, overrides, duration
SAMPLES = [
    ("boat-3uav-visitation.mcap", "boat", "visitation", 1, {"uavs": "3"}, 200.0),
    ("boat-1uav-visitation.mcap", "boat", "visitation", 1, {"uavs": "1"}, 200.0),
    ("golden-sat-random.mcap", "sat", "random", 5, {"area_x": "1400"}, 180.0),
    ("golden-ny-alesund-visitation.mcap", "ny-alesund", "visitation", 2, {}, 240.0),
]


def main() -> None:
    LOGS.mkdir(exist_ok=True)
    for name, scenario, planner, seed, overrides, duration in SAMPLES:
        result = run_prepared(
            prepare(scenario, planner, seed, overrides, {}, duration), LOGS / name
        )
        summary = result.summary()
        print(json.dumps({"log": name, "bytes": (LOGS / name).stat().st_size, **summary}))


if __name__ == "__main__":
    main()
