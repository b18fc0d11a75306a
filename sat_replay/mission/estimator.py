"""The observer stage of the loop: the Kalman bank, the probability map and the NVP windows,
built from a world's parameters and fed one step at a time by any source."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sat_replay.observers.kalman import KalmanBank
from sat_replay.observers.nvp import necessary_visitation_periods
from sat_replay.observers.probability_map import ProbabilityMap
from sat_replay.scenarios.base import World
from sat_replay.types import DetectionSet, NvpSet, NvpWindow, ProbabilityGrid, TrackSet, UavState


class Estimator:
    def __init__(self, world: World, n_objects: int) -> None:
        self.world = world
        self.n_objects = n_objects
        self.bank = KalmanBank(world.q_filter, world.r, world.dt_s, world.v_range_mps, world.area)
        for known in world.known_tracks:
            self.bank.add_track(known.target_id, known.mean, known.covariance, 0.0)
        self.map: ProbabilityMap | None = None
        self._map_every = max(1, round(world.map_step_s / world.dt_s))
        self._steps = 0
        if world.use_probability_map:
            self.map = ProbabilityMap(
                world.area,
                world.fov_radius_m,
                n_objects,
                k0_per_m2=world.k0_per_m2,
                q=world.map_q,
            )

    def add_known_track(
        self, target_id: int, mean: np.ndarray, cov: np.ndarray, t_s: float
    ) -> None:
        self.bank.add_track(target_id, mean, cov, t_s)

    def step(self, t_s: float, uavs: Sequence[UavState], scans: Sequence[DetectionSet]) -> None:
        """Predict every track one step, update the detected ones (5.4)-(5.5), integrate the map
        (5.7) under the UAVs' positions."""
        detections = [d for scan in scans for d in scan.detections]
        self.bank.step(t_s, detections)
        self._steps += 1
        if self.map is not None and self._steps % self._map_every == 0:
            xy = np.array([[u.x_m, u.y_m] for u in uavs])
            n_unknown = max(0, self.n_objects - len(self.bank))
            self.map.step(self._map_every * self.world.dt_s, xy, n_unknown)

    def tracks(self, t_s: float) -> TrackSet:
        return TrackSet(t_s, self.bank.tracks())

    def grid(self, t_s: float) -> ProbabilityGrid | None:
        return None if self.map is None else self.map.grid(t_s)

    def nvp(self, t_s: float, tracks: TrackSet) -> NvpSet:
        """Theorem 1 for every track, at the scenario's probability."""
        if not tracks.tracks:
            return NvpSet(t_s)
        covs = np.array([tr.covariance_matrix for tr in tracks.tracks])
        p = self.world.nvp_probability
        periods = necessary_visitation_periods(
            covs, self.world.q_filter, self.world.dt_s, self.world.fov_radius_m, p
        )
        return NvpSet(
            t_s,
            tuple(
                NvpWindow(tr.target_id, float(n), t_s + float(n), p)
                for tr, n in zip(tracks.tracks, periods, strict=True)
            ),
        )
