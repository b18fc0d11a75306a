"""The models a planner's snapshot carries (platform, sensor, observers), for hand-made
snapshots: Table 5.1's by default."""

from __future__ import annotations

from typing import Any

import numpy as np

from sat_replay.scenarios.sat import Q_TABLE_5_1, R_TABLE_5_1
from sat_replay.types import ObserverModel, Platform, SensorModel


def snapshot_models(
    *,
    speed_mps: float = 22.0,
    turn_radius_m: float = 105.8,
    fov_radius_m: float = 200.0,
    q: np.ndarray = Q_TABLE_5_1,
    dt_s: float = 0.1,
    n_objects: int = 5,
) -> dict[str, Any]:
    """``platform``, ``sensor`` and ``observer`` keyword arguments of a WorldSnapshot."""
    r = tuple(float(v) for v in R_TABLE_5_1.ravel())
    return {
        "platform": Platform(speed_mps, speed_mps / turn_radius_m),
        "sensor": SensorModel(fov_radius_m, 0.1, (r[0], r[1], r[2], r[3])),
        "observer": ObserverModel(
            q=tuple(float(v) for v in np.asarray(q).ravel()),
            dt_s=dt_s,
            nvp_probability=0.85,
            k0_per_m2=5e-4,
            map_q_per_s=0.01,
            n_objects=n_objects,
        ),
    }
