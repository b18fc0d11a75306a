"""The sensor's errors (SensorErrors, FovSensor.scan): misses, fall-off, clutter, outliers and
unlabelled detections, against their definitions and Monte Carlo; the ideal setting is the
thesis's sensor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.mission.world import rng_stream
from sat_replay.models.sensor import FovSensor, SensorErrors
from sat_replay.types import NO_TARGET, Area

R = np.array([[5.0, 2.5], [2.5, 5.0]])
AREA = Area(0.0, 0.0, 2000.0, 1600.0, wrap=True)


def _rngs(seed: int) -> tuple[np.random.Generator, ...]:
    return tuple(rng_stream(seed, s) for s in ("sensor_noise", "detection", "clutter"))


def _targets(n: int, rng: np.random.Generator, spread_m: float = 180.0) -> np.ndarray:
    angle = rng.uniform(0, 2 * math.pi, n)
    radius = spread_m * np.sqrt(rng.uniform(0, 1, n))
    return np.column_stack([1000 + radius * np.cos(angle), 800 + radius * np.sin(angle)])


def test_the_ideal_scan_is_the_thesis_sensor_with_the_same_noise() -> None:
    xy = _targets(8, np.random.default_rng(0), spread_m=400.0)
    ids = list(range(8))
    ideal = FovSensor(200.0, R, AREA)
    errors = FovSensor(200.0, R, AREA, SensorErrors())
    a, b = _rngs(3)[0], _rngs(3)
    for _ in range(20):
        scan = errors.scan(np.array([1000.0, 800.0]), ids, xy, b)  # type: ignore[arg-type]
        assert scan.observed == ideal.measure(np.array([1000.0, 800.0]), ids, xy, a)
        assert scan.origins == scan.observed


def test_detection_probability_falls_off_to_the_edge() -> None:
    e = SensorErrors(p_detect=0.9, edge_falloff=0.5)
    p = e.detection_probability(np.array([0.0, 100.0**2, 200.0**2]), 200.0)
    np.testing.assert_allclose(p, [0.9, 0.9 * (1 - 0.5 / 4), 0.45])


def test_misses_and_clutter_have_their_rates() -> None:
    sensor = FovSensor(200.0, R, AREA, SensorErrors(p_detect=0.7, clutter_per_scan=3.0))
    rngs = _rngs(5)
    xy = _targets(10, np.random.default_rng(1))
    uav = np.array([1000.0, 800.0])
    hits, clutter = 0, []
    scans = 4000
    for _ in range(scans):
        scan = sensor.scan(uav, list(range(10)), xy, rngs)  # type: ignore[arg-type]
        origins = [d.target_id for d in scan.origins]
        hits += sum(o != NO_TARGET for o in origins)
        clutter.append(sum(o == NO_TARGET for o in origins))
    assert hits / (10 * scans) == pytest.approx(0.7, abs=0.01)
    assert np.mean(clutter) == pytest.approx(3.0, abs=0.08)
    assert np.var(clutter) == pytest.approx(3.0, abs=0.25)  # Poisson: variance = mean


def test_clutter_is_uniform_in_the_fov_and_wraps() -> None:
    sensor = FovSensor(200.0, R, AREA, SensorErrors(clutter_per_scan=50.0))
    uav = np.array([10.0, 10.0])  # the FOV overhangs the corner: clutter wraps into the area
    points = []
    for _ in range(200):
        scan = sensor.scan(uav, [], np.empty((0, 2)), _rngs(7))  # type: ignore[arg-type]
        points += [(d.x_m, d.y_m) for d in scan.observed]
    p = np.array(points)
    assert (p[:, 0] >= 0).all() and (p[:, 0] < 2000).all() and (p[:, 1] < 1600).all()
    d = p - uav
    d -= np.array([2000.0, 1600.0]) * np.rint(d / np.array([2000.0, 1600.0]))
    r2 = (d**2).sum(axis=1) / 200.0**2
    assert r2.max() <= 1.0
    assert np.mean(r2 <= 0.25) == pytest.approx(0.25, abs=0.03)  # uniform in the disc


def test_unlabelled_detections_have_no_ids_but_their_origins_do() -> None:
    sensor = FovSensor(200.0, R, AREA, SensorErrors(labelled=False, clutter_per_scan=2.0))
    xy = _targets(6, np.random.default_rng(2))
    scan = sensor.scan(np.array([1000.0, 800.0]), list(range(6)), xy, _rngs(9))  # type: ignore[arg-type]
    assert all(d.target_id == NO_TARGET for d in scan.observed)
    assert [(d.x_m, d.y_m) for d in scan.observed] == [(d.x_m, d.y_m) for d in scan.origins]
    assert sorted(d.target_id for d in scan.origins if d.target_id != NO_TARGET) == list(range(6))


def test_outliers_are_scaled_noise() -> None:
    sensor = FovSensor(200.0, R, AREA, SensorErrors(outlier_probability=1.0, outlier_scale=10.0))
    xy = _targets(1, np.random.default_rng(3), spread_m=10.0)
    errors = []
    rngs = _rngs(11)
    for _ in range(3000):
        scan = sensor.scan(np.array([1000.0, 800.0]), [0], xy, rngs)  # type: ignore[arg-type]
        errors.append(np.array([scan.origins[0].x_m, scan.origins[0].y_m]) - xy[0])
    np.testing.assert_allclose(np.cov(np.array(errors).T), 100.0 * R, rtol=0.1)


@pytest.mark.parametrize(
    ("field", "value"),
    [("p_detect", 0.0), ("p_detect", 1.5), ("clutter_per_scan", -1.0), ("edge_falloff", 1.0)],
)
def test_bad_errors_are_refused(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        SensorErrors(**{field: value})
