"""Random cases of the Chapter 4 simulation study (4.5, Table 4.1).

Iceberg positions xi0 ~ U[-500, 500]^2 m, velocities v ~ U[-0.2, 0.2]^2 m/s, initial variances
p0 ~ U[100, 300] m^2; the UAV starts at z0 = (0, -500, pi/2) in the area [-500, 500]^2 m; the
horizon is T_est (4.5) and the grid the desired 2 s step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.ocp.dubins_model import PathBounds
from planners.ocp.horizon import estimated_horizon_s
from planners.ocp.problem import OcpInstance, TrackingParams, tracking_instance

AREA_HALF_WIDTH_M = 500.0
Z0 = (0.0, -500.0, math.pi / 2.0)


@dataclass(frozen=True)
class TrackingCase:
    """One random case: iceberg data and the instance built from it."""

    seed: int
    xi0_m: np.ndarray
    v_mps: np.ndarray
    p0_m2: np.ndarray
    instance: OcpInstance


def table_4_1_bounds(params: TrackingParams | None = None) -> PathBounds:
    """E, N in [-500, 500] m and |u| <= g/U tan(25 deg) (Table 4.1)."""
    prm = params or TrackingParams()
    a = AREA_HALF_WIDTH_M
    return PathBounds(-a, a, -a, a, prm.u_max_rps)


def random_case(
    n_icebergs: int,
    rng: np.random.Generator,
    *,
    seed: int = -1,
    params: TrackingParams | None = None,
    horizon_s: float | None = None,
) -> TrackingCase:
    """Draw one case of Table 4.1 with ``n_icebergs`` icebergs from ``rng``."""
    prm = params or TrackingParams()
    a = AREA_HALF_WIDTH_M
    xi0 = rng.uniform(-a, a, size=(n_icebergs, 2))
    v = rng.uniform(-0.2, 0.2, size=(n_icebergs, 2))
    p0 = rng.uniform(100.0, 300.0, size=n_icebergs)
    z0 = np.asarray(Z0)
    horizon = horizon_s if horizon_s is not None else estimated_horizon_s(z0, xi0, prm.speed_mps)
    inst = tracking_instance(
        xi0, v, p0, z0=z0, bounds=table_4_1_bounds(prm), horizon_s=horizon, params=prm
    )
    return TrackingCase(seed=seed, xi0_m=xi0, v_mps=v, p0_m2=p0, instance=inst)


def seeded_case(n_icebergs: int, seed: int, **kwargs: object) -> TrackingCase:
    """Case ``seed`` of ``n_icebergs``: the same seed always gives the same case."""
    rng = np.random.default_rng([n_icebergs, seed])
    return random_case(n_icebergs, rng, seed=seed, **kwargs)  # type: ignore[arg-type]
