"""The sensor's float arithmetic (FovSensor.scan and .measure work target by target in Python
floats) gives exactly the detections of the array formulas it replaces, written out here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.models.noise import BlockNoise
from sat_replay.models.sensor import FovSensor, SensorErrors
from sat_replay.types import NO_TARGET, Area, Detection

R = np.array([[5.0, 2.5], [2.5, 5.0]])
WRAPPING = Area(-300.0, 100.0, 1700.0, 1700.0, wrap=True)
FLAT = Area(0.0, 0.0, 2000.0, 1600.0)
FOV_M = 200.0


class _ArraySensor:
    """FovSensor.scan and .measure in numpy arrays, one array call per formula."""

    def __init__(self, area: Area, errors: SensorErrors) -> None:
        self.area, self.errors = area, errors
        self.noise = BlockNoise(np.linalg.cholesky(R))
        self.period = np.array([area.width_m, area.height_m]) if area.wrap else None

    def _offsets(self, uav_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
        d = target_xy - uav_xy
        if self.period is not None:
            d -= self.period * np.rint(d * (1.0 / self.period))
        return d

    def _wrapped(self, y: np.ndarray) -> np.ndarray:
        a = self.area
        if a.wrap:
            y[:, 0] = a.x_min_m + np.mod(y[:, 0] - a.x_min_m, a.width_m)
            y[:, 1] = a.y_min_m + np.mod(y[:, 1] - a.y_min_m, a.height_m)
        return y

    def measure(
        self, uav_xy: np.ndarray, ids: list[int], xy: np.ndarray, rng: np.random.Generator
    ) -> tuple[Detection, ...]:
        noise = self.noise.draw(rng, len(ids))
        d = self._offsets(uav_xy, xy)
        seen = np.einsum("ij,ij->i", d, d) <= FOV_M**2
        y = self._wrapped(xy[seen] + noise[seen]).tolist()
        seen_ids = [i for i, s in zip(ids, seen.tolist(), strict=True) if s]
        return tuple(Detection(i, px, py) for i, (px, py) in zip(seen_ids, y, strict=True))

    def scan(
        self,
        uav_xy: np.ndarray,
        ids: list[int],
        xy: np.ndarray,
        rngs: tuple[np.random.Generator, ...],
    ) -> tuple[tuple[Detection, ...], tuple[Detection, ...]]:
        noise_rng, detect_rng, clutter_rng = rngs
        e, n = self.errors, len(ids)
        noise = self.noise.draw(noise_rng, n)
        u = detect_rng.random((n, 2))
        k = int(clutter_rng.poisson(e.clutter_per_scan)) if e.clutter_per_scan > 0 else 0
        polar = clutter_rng.random((k, 2))
        keys = clutter_rng.random(n + k)
        d = self._offsets(uav_xy, xy)
        d2 = np.einsum("ij,ij->i", d, d)
        seen = (d2 <= FOV_M**2) & (u[:, 0] < e.detection_probability(d2, FOV_M))
        y_targets = xy[seen] + noise[seen]
        outlier = u[seen, 1] < e.outlier_probability
        y_targets[outlier] += (e.outlier_scale - 1.0) * noise[seen][outlier]
        radius = FOV_M * np.sqrt(polar[:, 0])
        angle = 2.0 * math.pi * polar[:, 1]
        y_clutter = uav_xy + radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        y = self._wrapped(np.concatenate([y_targets, y_clutter])).tolist()
        truth = [t for t, s in zip(ids, seen.tolist(), strict=True) if s] + [NO_TARGET] * k
        order = range(len(y)) if e.labelled else np.argsort(keys[: len(truth)]).tolist()
        origins = tuple(Detection(truth[i], y[i][0], y[i][1]) for i in order)
        observed_id = (lambda d: d.target_id) if e.labelled else (lambda d: NO_TARGET)
        return tuple(Detection(observed_id(d), d.x_m, d.y_m) for d in origins), origins


def _rngs(seed: int) -> tuple[np.random.Generator, ...]:
    return tuple(np.random.default_rng([seed, s]) for s in range(3))


ERRORS = {
    "misses-clutter-unlabelled": SensorErrors(p_detect=0.9, clutter_per_scan=5.0, labelled=False),
    "falloff-outliers-labelled": SensorErrors(
        p_detect=0.8, edge_falloff=0.5, outlier_probability=0.3, clutter_per_scan=2.0
    ),
    "ideal": SensorErrors(),
}


@pytest.mark.parametrize("area", [WRAPPING, FLAT], ids=["wrapping", "flat"])
@pytest.mark.parametrize("errors", ERRORS.values(), ids=ERRORS.keys())
def test_the_float_scan_is_the_array_scan(area: Area, errors: SensorErrors) -> None:
    rng = np.random.default_rng(1)
    sensor, reference = FovSensor(FOV_M, R, area, errors), _ArraySensor(area, errors)
    a, b = _rngs(2), _rngs(2)
    ids = list(range(12))
    for _ in range(300):
        # the UAV anywhere, the edges included; targets around it and across the area
        uav = np.array([rng.uniform(area.x_min_m, area.x_max_m), area.y_min_m + 5.0])
        xy = uav + rng.uniform(-300.0, 300.0, (12, 2))
        scan = sensor.scan(uav, ids, xy, a)  # type: ignore[arg-type]
        observed, origins = reference.scan(uav, ids, xy, b)
        assert scan.observed == observed
        assert scan.origins == origins


@pytest.mark.parametrize("area", [WRAPPING, FLAT], ids=["wrapping", "flat"])
def test_the_float_measure_is_the_array_measure(area: Area) -> None:
    rng = np.random.default_rng(3)
    sensor, reference = FovSensor(FOV_M, R, area), _ArraySensor(area, SensorErrors())
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    for _ in range(300):
        uav = np.array([area.x_max_m - 1.0, rng.uniform(area.y_min_m, area.y_max_m)])
        xy = uav + rng.uniform(-300.0, 300.0, (8, 2))
        assert sensor.measure(uav, list(range(8)), xy, a) == reference.measure(
            uav, list(range(8)), xy, b
        )
