"""The observer stage of the loop: the Kalman bank, the probability map and the NVP windows,
built from a world's parameters and fed one step at a time by any source."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sat_replay.mission.world import World
from sat_replay.observers.kalman import KalmanBank
from sat_replay.observers.nvp_countdown import NvpCountdown, TrackKey
from sat_replay.observers.probability_map import ProbabilityMap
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
        self._nvp = NvpCountdown(
            world.q_filter, world.dt_s, world.fov_radius_m, world.nvp_probability
        )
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
        """Theorem 1 for every track, at the scenario's probability (solved once per update
        and counted down in between: :mod:`sat_replay.observers.nvp_countdown`)."""
        if not tracks.tracks:
            return NvpSet(t_s)
        periods = self._nvp.periods(
            t_s,
            self._nvp_keys(tracks),
            lambda rows: np.array([tracks.tracks[i].covariance_matrix for i in rows]),
        )
        p = self.world.nvp_probability
        return NvpSet(
            t_s,
            tuple(
                NvpWindow(tr.target_id, n, t_s + n, p)
                for tr, n in zip(tracks.tracks, periods.tolist(), strict=True)
            ),
        )

    def _nvp_keys(self, tracks: TrackSet) -> list[TrackKey | None]:
        """The tracks' countdown keys (None: not the bank's tracks at the bank's time)."""
        ids = [tr.target_id for tr in tracks.tracks]
        bank_t = self.bank.t_s
        if bank_t is None or abs(bank_t - tracks.t_s) > 1e-9 or tuple(ids) != self.bank.target_ids:
            return [None] * len(ids)
        return list(zip(ids, self.bank.revisions().tolist(), strict=True))
