"""A circular field-of-view sensor (5.2)-(5.3): perfect detection inside the FOV, Gaussian
measurement noise R, unique identities (no data association), at a set rate.

With a periodic area (5.7.1, Fig. 5.7) the sensor sees across the edges: a target counts as
inside the FOV when its shortest periodic distance to the UAV is within the radius, and the
measurement is reported in the area (wrapped)."""

from __future__ import annotations

import numpy as np

from sat_replay.models.noise import BlockNoise
from sat_replay.types import Area, Detection


class FovSensor:
    def __init__(self, fov_radius_m: float, r: np.ndarray, area: Area | None) -> None:
        self.fov_radius_m = float(fov_radius_m)
        self._noise = BlockNoise(np.linalg.cholesky(np.asarray(r, dtype=float)))
        self.area = area
        self._radius2 = self.fov_radius_m**2
        self._period: np.ndarray | None = None
        if area is not None and area.wrap:
            self._period = np.array([area.width_m, area.height_m])
            self._inverse_period = 1.0 / self._period

    def visible(self, uav_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
        """Boolean mask of targets within the FOV radius of one UAV."""
        d = target_xy - uav_xy
        if self._period is not None:  # the shortest periodic difference
            d -= self._period * np.rint(d * self._inverse_period)
        return np.einsum("ij,ij->i", d, d) <= self._radius2

    def measure(
        self,
        uav_xy: np.ndarray,
        target_ids: list[int],
        target_xy: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        """y = C xi + v, v ~ N(0, R) (5.2)-(5.3) for every target in the FOV.

        One noise draw per target in the area is made whether or not it is seen, so the noise
        stream does not depend on the flight (keeping worlds equal across planners)."""
        noise = self._noise.draw(rng, len(target_ids))
        seen = self.visible(uav_xy, target_xy)
        if not seen.any():
            return ()
        y = target_xy[seen] + noise[seen]
        area = self.area
        if area is not None and area.wrap:
            y[:, 0] = area.x_min_m + np.mod(y[:, 0] - area.x_min_m, area.width_m)
            y[:, 1] = area.y_min_m + np.mod(y[:, 1] - area.y_min_m, area.height_m)
        ids = [tid for tid, s in zip(target_ids, seen.tolist(), strict=True) if s]
        return tuple(
            Detection(tid, float(px), float(py))
            for tid, (px, py) in zip(ids, y.tolist(), strict=True)
        )
