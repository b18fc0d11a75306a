"""Fig. 3.6 from the recorded boat logs: three UAVs keep the mean position uncertainty bounded
over the 200 s, one UAV does not."""

from __future__ import annotations

import numpy as np
import pytest

from sat_replay.replay.compare import read_mission
from tests.support.paths import LOGS


def uncertainty(name: str) -> tuple[np.ndarray, np.ndarray]:
    path = LOGS / name
    if not path.exists():
        pytest.fail(f"{path} is missing: run tools/make_sample_logs.py")
    samples = read_mission(path).samples
    return samples["t_s"].to_numpy(), samples["mean_position_uncertainty_m2"].to_numpy()


def test_three_uavs_bound_the_uncertainty_one_does_not() -> None:
    t3, u3 = uncertainty("boat-3uav-visitation.mcap")
    t1, u1 = uncertainty("boat-1uav-visitation.mcap")
    late3, late1 = u3[t3 >= 150].mean(), u1[t1 >= 150].mean()
    assert late1 > 4 * late3
    # bounded: the last 50 s are no worse than the middle of the mission for 3 UAVs ...
    assert late3 < 2 * u3[(t3 >= 50) & (t3 < 150)].max()
    # ... while one UAV's uncertainty keeps growing
    assert u1[t1 >= 150].mean() > 1.5 * u1[(t1 >= 50) & (t1 < 150)].mean()
