"""The estimated time horizon of 4.5.

T_est = (n sqrt(sigma_E^2 + sigma_N^2) + sqrt(mu_E^2 + mu_N^2)) / U, where mu and sigma are the
mean and spread of the icebergs' east and north offsets from the UAV.

The thesis calls sigma "the variance", but sigma^2 appearing under a square root beside a mean
only has units of metres if sigma is the standard deviation, so sigma is read as the standard
deviation. It is the sample standard deviation (n - 1 in the denominator, MATLAB's ``std``, the
tool the thesis used), and 0 for a single iceberg, so T_est is then the time to fly straight to it.
"""

from __future__ import annotations

import numpy as np


def estimated_horizon_s(uav_xy_m: np.ndarray, iceberg_xy_m: np.ndarray, speed_mps: float) -> float:
    """T_est in seconds (4.5) for icebergs at ``iceberg_xy_m`` (n, 2), the UAV at ``uav_xy_m``."""
    offsets = np.asarray(iceberg_xy_m, dtype=float).reshape(-1, 2) - np.asarray(uav_xy_m)[:2]
    n = offsets.shape[0]
    if n == 0:
        raise ValueError("the horizon estimate needs at least one iceberg")
    sigma = offsets.std(axis=0, ddof=1) if n > 1 else np.zeros(2)
    mean = offsets.mean(axis=0)
    return float((n * np.hypot(*sigma) + np.hypot(*mean)) / speed_mps)
