"""Observers of the mission loop (thesis 5.3-5.5): the Kalman bank, the probability map and the
necessary visitation period of each track."""

from sat_replay.observers.kalman import KalmanBank, initial_covariance, ncv_transition
from sat_replay.observers.nvp import (
    necessary_visitation_period,
    necessary_visitation_periods,
    nvp_set,
    position_variance_threshold_m2,
)
from sat_replay.observers.probability_map import (
    GridGeometry,
    ProbabilityMap,
    default_probability,
    probability_map_rhs,
)
from sat_replay.observers.wrap import Torus, periodic_delta, periodic_distance_m, wrap_position

__all__ = [
    "GridGeometry",
    "KalmanBank",
    "ProbabilityMap",
    "Torus",
    "default_probability",
    "initial_covariance",
    "ncv_transition",
    "necessary_visitation_period",
    "necessary_visitation_periods",
    "nvp_set",
    "periodic_delta",
    "periodic_distance_m",
    "position_variance_threshold_m2",
    "probability_map_rhs",
    "wrap_position",
]
