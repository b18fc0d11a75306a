"""A circular field-of-view sensor (5.2)-(5.3) at a set rate, with Gaussian measurement noise R.

The thesis's sensor detects every target inside the FOV and reports its unique identity (no
data association). :class:`SensorErrors` adds what a real sensor does (the thesis's future
work, 3.9 and the final chapter): a probability of detection ``p_detect`` that may fall off
towards the FOV edge, Poisson false alarms uniform in the FOV, outliers, and detections without
identities. With the default errors (none) :meth:`FovSensor.measure` is the thesis's sensor.

With a periodic area (5.7.1, Fig. 5.7) the sensor sees across the edges: a target counts as
inside the FOV when its shortest periodic distance to the UAV is within the radius, and the
measurement is reported in the area (wrapped)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from sat_replay.models.noise import BlockNoise
from sat_replay.types import NO_TARGET, Area, Detection, new_detection

_Squared = TypeVar("_Squared", np.ndarray, float)


@dataclass(frozen=True)
class SensorErrors:
    """What separates a real sensor from the thesis's: ``p_detect`` at the FOV centre, falling
    to ``p_detect (1 - edge_falloff)`` at the edge, quadratically in the distance; on average
    ``clutter_per_scan`` false alarms per scan, their number Poisson and their positions uniform
    in the FOV; a detection is an outlier with ``outlier_probability``, its noise then
    ``outlier_scale`` times the measurement noise; ``labelled=False`` reports no identities."""

    p_detect: float = 1.0
    edge_falloff: float = 0.0
    clutter_per_scan: float = 0.0
    outlier_probability: float = 0.0
    outlier_scale: float = 10.0
    labelled: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.p_detect <= 1.0:
            raise ValueError(f"p_detect must be in (0, 1], got {self.p_detect!r}")
        if not 0.0 <= self.edge_falloff < 1.0:
            raise ValueError(f"edge_falloff must be in [0, 1), got {self.edge_falloff!r}")
        if not (math.isfinite(self.clutter_per_scan) and self.clutter_per_scan >= 0.0):
            raise ValueError(f"clutter_per_scan must be >= 0, got {self.clutter_per_scan!r}")
        if not 0.0 <= self.outlier_probability <= 1.0:
            raise ValueError(
                f"outlier_probability must be in [0, 1], got {self.outlier_probability!r}"
            )

    @property
    def ideal(self) -> bool:
        """The thesis's sensor: every target in the FOV detected, no clutter, identities."""
        return (
            self.p_detect == 1.0
            and self.edge_falloff == 0.0
            and self.clutter_per_scan == 0.0
            and self.outlier_probability == 0.0
            and self.labelled
        )

    def detection_probability(self, d2_m2: _Squared, fov_radius_m: float) -> _Squared:
        """P_D at squared distances ``d2_m2`` from the UAV (inside the FOV): an array, or
        one float."""
        return self.p_detect * (1.0 - self.edge_falloff * d2_m2 / fov_radius_m**2)


@dataclass(frozen=True)
class Scan:
    """One scan as the observers get it (``observed``: an unlabelled or false detection has
    target id ``NO_TARGET``) and, in ``origin_ids``, the id of the target each detection came
    from (``NO_TARGET`` for a false alarm)."""

    observed: tuple[Detection, ...]
    origin_ids: tuple[int, ...]

    @property
    def origins(self) -> tuple[Detection, ...]:
        """The detections as the truth knows them: ``observed`` with their origins' ids (built
        when asked: only a recorded mission keeps them)."""
        return tuple(
            new_detection(i, d.x_m, d.y_m)
            for i, d in zip(self.origin_ids, self.observed, strict=True)
        )


class FovSensor:
    def __init__(
        self,
        fov_radius_m: float,
        r: np.ndarray,
        area: Area | None,
        errors: SensorErrors | None = None,
    ) -> None:
        self.fov_radius_m = float(fov_radius_m)
        self._noise = BlockNoise(np.linalg.cholesky(np.asarray(r, dtype=float)))
        self.area = area
        self.errors = errors or SensorErrors()
        self._radius2 = self.fov_radius_m**2
        self._period: np.ndarray | None = None
        if area is not None and area.wrap:
            self._period = np.array([area.width_m, area.height_m])
            self._inverse_period = 1.0 / self._period
            self._period_xy = (area.width_m, area.height_m)
            self._inverse_period_xy = (1.0 / area.width_m, 1.0 / area.height_m)

    def _offsets(self, uav_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
        d = target_xy - uav_xy
        if self._period is not None:  # the shortest periodic difference
            d -= self._period * np.rint(d * self._inverse_period)
        return d

    def visible(self, uav_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
        """Boolean mask of targets within the FOV radius of one UAV."""
        d = self._offsets(uav_xy, target_xy)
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
        return tuple(
            new_detection(target_ids[i], *self._wrapped_xy(tx + vx, ty + vy))
            for i, tx, ty, _ in self._in_fov(uav_xy, target_xy)
            for vx, vy in [noise[i].tolist()]
        )

    def scan(
        self,
        uav_xy: np.ndarray,
        target_ids: list[int],
        target_xy: np.ndarray,
        rngs: tuple[np.random.Generator, np.random.Generator, np.random.Generator],
    ) -> Scan:
        """:meth:`measure` with the sensor's errors; ``rngs`` are the noise, detection and
        clutter streams. Each stream draws the same amount whatever the flight (the noise as in
        :meth:`measure`; per target a detection and an outlier uniform; a Poisson count of
        false alarms, their positions, and one ordering key per detection), so the world stays
        the same across planners, and the noise is that of the ideal sensor for the same seed."""
        noise_rng, detect_rng, clutter_rng = rngs
        e = self.errors
        n = len(target_ids)
        noise = self._noise.draw(noise_rng, n)
        u = detect_rng.random(2 * n).tolist()  # (n, 2) row-major: detection, outlier
        k = int(clutter_rng.poisson(e.clutter_per_scan)) if e.clutter_per_scan > 0 else 0
        polar = clutter_rng.random(2 * k)  # (k, 2) row-major: radius, angle
        keys = clutter_rng.random(n + k).tolist()
        ids, y = [], []
        for i, tx, ty, d2 in self._in_fov(uav_xy, target_xy):
            if u[2 * i] < (
                e.detection_probability(d2, self.fov_radius_m) if e.edge_falloff else e.p_detect
            ):
                ids.append(target_ids[i])
                y.append(self._detected(tx, ty, noise[i].tolist(), u[2 * i + 1]))
        if k:
            ux, uy = uav_xy.tolist()
            y += self._clutter(ux, uy, polar)
            ids += [NO_TARGET] * k
        area = self.area
        if area is not None and area.wrap:  # into the area; Python's % rounds as np.mod
            x0, y0, width, height = area.x_min_m, area.y_min_m, area.width_m, area.height_m
            y = [(x0 + (px - x0) % width, y0 + (py - y0) % height) for px, py in y]
        if not e.labelled:
            order = sorted(range(len(ids)), key=keys.__getitem__)  # argsort
            ids, y = [ids[i] for i in order], [y[i] for i in order]
        observed_ids = ids if e.labelled else [NO_TARGET] * len(ids)
        observed = tuple(
            new_detection(i, px, py) for i, (px, py) in zip(observed_ids, y, strict=True)
        )
        return Scan(observed, tuple(ids))

    def _in_fov(
        self, uav_xy: np.ndarray, target_xy: np.ndarray
    ) -> Iterator[tuple[int, float, float, float]]:
        """(row, x, y, squared distance to the UAV) of the targets in the FOV, in floats: a
        scan sees a few targets, and numpy calls on arrays of a few rows cost more than the
        arithmetic. Each step rounds as its array form does (the offsets as :meth:`_offsets`,
        the wrap as ``np.mod``), so the detections are those of the array formulas."""
        ux, uy = uav_xy.tolist()
        radius2 = self._radius2
        if self._period is None:
            for i, (tx, ty) in enumerate(target_xy.tolist()):
                dx, dy = tx - ux, ty - uy
                d2 = dx * dx + dy * dy
                if d2 <= radius2:
                    yield i, tx, ty, d2
            return
        (px, py), (ix, iy) = self._period_xy, self._inverse_period_xy
        for i, (tx, ty) in enumerate(target_xy.tolist()):
            dx, dy = tx - ux, ty - uy  # the shortest periodic difference; round is rint
            dx, dy = dx - px * round(dx * ix), dy - py * round(dy * iy)
            d2 = dx * dx + dy * dy
            if d2 <= radius2:
                yield i, tx, ty, d2

    def _detected(
        self, tx_m: float, ty_m: float, noise: list[float], u_outlier: float
    ) -> tuple[float, float]:
        """y = C xi + v (5.2)-(5.3) of one detected target; an outlier's noise is scaled."""
        vx, vy = noise
        px, py = tx_m + vx, ty_m + vy
        e = self.errors
        if e.outlier_probability and u_outlier < e.outlier_probability:
            scale = e.outlier_scale - 1.0
            px, py = px + scale * vx, py + scale * vy
        return px, py

    def _clutter(self, ux_m: float, uy_m: float, polar: np.ndarray) -> list[tuple[float, float]]:
        """False alarms uniform in the FOV disc around the UAV (ux, uy), from the uniforms
        (k, 2) row-major, flat: radius R sqrt(v), angle 2 pi a."""
        angle = 2.0 * math.pi * polar[1::2]
        # numpy's cos and sin: a platform's libm may round differently
        cosines, sines = np.cos(angle).tolist(), np.sin(angle).tolist()
        fov = self.fov_radius_m
        return [
            (ux_m + radius * c, uy_m + radius * s)
            for radius, c, s in zip(
                [fov * math.sqrt(v) for v in polar[0::2].tolist()], cosines, sines, strict=True
            )
        ]

    def _wrapped_xy(self, x_m: float, y_m: float) -> tuple[float, float]:
        """A measurement mapped into a wrapping area (Python's % rounds as ``np.mod``)."""
        area = self.area
        if area is None or not area.wrap:
            return x_m, y_m
        return (
            area.x_min_m + (x_m - area.x_min_m) % area.width_m,
            area.y_min_m + (y_m - area.y_min_m) % area.height_m,
        )
