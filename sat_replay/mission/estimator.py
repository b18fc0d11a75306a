"""The observer stage of the loop: the Kalman bank, the probability map and the NVP windows,
built from a world's parameters and fed one step at a time by any source.

Detections with a target's identity go to the Kalman bank as in the thesis (5.3); detections
without one (an unlabelled sensor, false alarms) go to the track manager
(:mod:`sat_replay.observers.tracker`), which associates them and confirms and deletes its
tracks. The tracks the loop hands on are the bank's and the manager's confirmed ones; the
manager's tentative tracks ride beside them (``TrackSet.tentative``). With labelled detections
only, the manager never holds a track and the estimates are the bank's alone."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sat_replay.mission.world import World
from sat_replay.observers.kalman import KalmanBank
from sat_replay.observers.nvp_countdown import NvpCountdown, TrackKey
from sat_replay.observers.probability_map import ProbabilityMap
from sat_replay.observers.tracker import TrackManager
from sat_replay.types import (
    NO_TARGET,
    DetectionSet,
    NvpSet,
    NvpWindow,
    ProbabilityGrid,
    TrackSet,
    UavState,
)

MANAGED_ID_BASE = 1_000_000
"""The first id of a track started from unlabelled detections when labelled tracks exist too
(known tracks, or a labelled sensor's false alarms), so the two never share an id."""


class Estimator:
    def __init__(self, world: World, n_objects: int) -> None:
        self.world = world
        self.n_objects = n_objects
        self.bank = KalmanBank(world.q_filter, world.r, world.dt_s, world.v_range_mps, world.area)
        for known in world.known_tracks:
            self.bank.add_track(known.target_id, known.mean, known.covariance, 0.0)
        labelled_ids = (
            world.sensor_errors.labelled
            or world.known_tracks
            or any(late.known_covariance is not None for late in world.late_targets)
        )
        self.manager = TrackManager(
            world.tracker,
            world.q_filter,
            world.r,
            world.dt_s,
            world.v_range_mps,
            world.area,
            world.fov_radius_m,
            first_track_id=MANAGED_ID_BASE if labelled_ids else 0,
        )
        self.map: ProbabilityMap | None = None
        self._map_every = max(1, round(world.map_step_s / world.dt_s))
        self._steps = 0
        self._nvp = NvpCountdown(
            world.q_filter, world.dt_s, world.fov_radius_m, world.nvp_probability
        )
        if world.use_probability_map:
            errors = world.sensor_errors
            self.map = ProbabilityMap(
                world.area,
                world.fov_radius_m,
                n_objects,
                k0_per_m2=world.k0_per_m2,
                q=world.map_q,
                p_detect=errors.p_detect,
                edge_falloff=errors.edge_falloff,
            )

    def add_known_track(
        self, target_id: int, mean: np.ndarray, cov: np.ndarray, t_s: float
    ) -> None:
        self.bank.add_track(target_id, mean, cov, t_s)

    def step(self, t_s: float, uavs: Sequence[UavState], scans: Sequence[DetectionSet]) -> None:
        """Predict every track one step, update the detected ones (5.4)-(5.5), associate the
        unlabelled detections, integrate the map (5.7) under the UAVs' positions."""
        detections = [d for scan in scans for d in scan.detections]
        unlabelled = [d for d in detections if d.target_id == NO_TARGET]
        if unlabelled:
            detections = [d for d in detections if d.target_id != NO_TARGET]
        self.bank.step(t_s, detections)
        if unlabelled or (scans and self.manager.active):
            z = [(d.x_m, d.y_m) for d in unlabelled]
            self.manager.scan(t_s, [(u.x_m, u.y_m) for u in uavs], z)
        elif len(self.manager):
            self.manager.predict(t_s)
        self._steps += 1
        if self.map is not None and self._steps % self._map_every == 0:
            xy = np.array([[u.x_m, u.y_m] for u in uavs])
            n_unknown = max(0, self.n_objects - self.n_found)
            self.map.step(self._map_every * self.world.dt_s, xy, n_unknown)

    @property
    def n_found(self) -> int:
        """Targets found: the labelled tracks and the confirmed managed ones (a tentative
        track may be a false alarm, so it leaves the map's unknown objects (5.6) as they are)."""
        return len(self.bank) + self.manager.n_confirmed

    def tracks(self, t_s: float) -> TrackSet:
        if not len(self.manager):
            return TrackSet(t_s, self.bank.tracks())
        confirmed, tentative = self.manager.tracks()
        merged = tuple(sorted(self.bank.tracks() + confirmed, key=lambda tr: tr.target_id))
        return TrackSet(t_s, merged, tentative)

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
            lambda rows: [tracks.tracks[i].covariance for i in rows],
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
        """The tracks' countdown keys (None: not the observers' tracks at their time)."""
        ids = [tr.target_id for tr in tracks.tracks]
        bank_t = self.bank.t_s
        if bank_t is None or abs(bank_t - tracks.t_s) > 1e-9:
            return [None] * len(ids)
        if not len(self.manager):
            if tuple(ids) != self.bank.target_ids:
                return [None] * len(ids)
            return list(zip(ids, self.bank.revisions().tolist(), strict=True))
        revisions = dict(zip(self.bank.target_ids, self.bank.revisions().tolist(), strict=True))
        managed = self.manager.bank
        # the managed bank counts its revisions apart: offset them so keys never collide
        offset = 1 << 40
        revisions.update(
            zip(managed.target_ids, (managed.revisions() + offset).tolist(), strict=True)
        )
        return [(i, revisions[i]) if i in revisions else None for i in ids]
