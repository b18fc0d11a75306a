"""The track manager's float paths against the array forms they stand for: the innovations and
gates in floats (association.inverse_2x2, .mahalanobis2) give the floats of
association.innovations_of; GNN from the gated pairs is GNN on the matrix; the periodic
difference in floats is Torus.delta; and the manager with its distance screens and its sweep
of the candidates keeps exactly the tracks of a manager that gates every track against every
detection in arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sat_replay.observers.association import (
    gate_threshold,
    gnn,
    gnn_of_gated,
    innovations_of,
    inverse_2x2,
    mahalanobis2,
)
from sat_replay.observers.tracker import TrackerSettings, TrackManager
from sat_replay.observers.wrap import Torus
from sat_replay.types import Area

Q = 1e-4 * np.diag([10.0, 10.0, 50.0, 50.0])
R = np.array([[5.0, 2.5], [2.5, 5.0]])
DT = 0.1
GAMMA = gate_threshold(0.99)
WRAPPING = Area(-300.0, 100.0, 1700.0, 1700.0, wrap=True)


@pytest.mark.parametrize("seed", range(10))
def test_float_innovations_are_the_array_ones(seed: int) -> None:
    rng = np.random.default_rng(seed)
    nu = rng.normal(0.0, 30.0, (6, 9, 2))
    A = rng.normal(0.0, 3.0, (6, 2, 2))
    P = A @ A.transpose(0, 2, 1)
    inn = innovations_of(nu, P, R)
    for t in range(6):
        S = (P[t] + R).ravel().tolist()
        s_inv = inverse_2x2(*S)
        assert s_inv == tuple(inn.s_inv[t].ravel().tolist())
        for j in range(9):
            assert mahalanobis2(*nu[t, j].tolist(), s_inv) == inn.d2[t, j]


@pytest.mark.parametrize("seed", range(30))
def test_gnn_of_the_gated_pairs_is_gnn(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d2 = rng.uniform(0.0, 3.0 * GAMMA, (rng.integers(1, 6), rng.integers(1, 6)))
    gated = [(t, j, float(d2[t, j])) for t, j in zip(*np.nonzero(d2 <= GAMMA), strict=True)]
    expected = gnn(d2, GAMMA)
    assert (gnn_of_gated(gated, GAMMA) if gated else []) == expected


def test_the_float_periodic_difference_is_the_array_one() -> None:
    torus = Torus.from_area(WRAPPING)
    rng = np.random.default_rng(0)
    period = np.array([WRAPPING.width_m, WRAPPING.height_m])
    # around 0, the 0.4-period shortcut and half a period, and far beyond
    d = np.concatenate(
        [
            rng.normal(0.0, 100.0, (2000, 2)),
            period * rng.choice([-0.5, -0.4, 0.4, 0.5], (2000, 2)) + rng.normal(0, 1e-9, (2000, 2)),
            rng.uniform(-3.0, 3.0, (2000, 2)) * period,
        ]
    )
    expected = torus.delta(d).tolist()
    assert [list(torus.delta_xy(dx, dy)) for dx, dy in d.tolist()] == expected


class _ArrayManager(TrackManager):
    """The manager without its shortcuts: every track gated against every detection by the
    array innovations, every candidate against every detection."""

    def _reach(self, blocks, uavs, detections):  # type: ignore[no-untyped-def]
        in_fov, _ = super()._reach(blocks, uavs, detections)
        return in_fov, list(range(len(blocks))) if detections else []

    def _gated(self, blocks, near, detections):  # type: ignore[no-untyped-def]
        if not (near and detections):
            return []
        b, z = np.array(blocks), np.array(detections, dtype=float).reshape(-1, 2)
        nu = z[None, :, :] - b[:, None, :2]
        if self._torus is not None:
            nu = self._torus.delta(nu)
        d2 = innovations_of(nu, b[:, 2:].reshape(-1, 2, 2), R).d2
        rows, cols = np.nonzero(d2 <= GAMMA)
        return [(t, j, float(d2[t, j])) for t, j in zip(rows.tolist(), cols.tolist(), strict=True)]

    def _candidate_pairs(self, previous, z, radius_m):  # type: ignore[no-untyped-def]
        for c, (cx, cy) in enumerate(previous):
            for j, (zx, zy) in enumerate(z):
                yield c, j, *self._delta(zx - cx, zy - cy)


def _managers(association: str, area: Area | None) -> tuple[TrackManager, TrackManager]:
    settings = TrackerSettings(association=association, p_detect=0.9, clutter_per_scan=8.0)
    return tuple(  # type: ignore[return-value]
        cls(settings, Q, R, DT, (-3.0, 3.0), area, 200.0) for cls in (TrackManager, _ArrayManager)
    )


@pytest.mark.parametrize("association", ["gnn", "jpda"])
@pytest.mark.parametrize("area", [None, WRAPPING], ids=["plane", "wrapping"])
def test_the_shortcuts_keep_the_tracks_of_the_array_manager(
    association: str, area: Area | None
) -> None:
    """Targets in a ring crossing the FOV (and, wrapping, the area's edge) with misses and
    clutter: both managers hold the same tracks, to the last bit, at every scan."""
    rng = np.random.default_rng(7)
    fast, reference = _managers(association, area)
    uav = np.array([[1690.0, 105.0]]) if area is not None else np.array([[0.0, 0.0]])
    angles = np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
    for k in range(600):
        t_s = round((k + 1) * DT, 9)
        phase = angles + 0.002 * k
        targets = uav + np.column_stack([150 * np.cos(phase), 250 * np.sin(phase)])
        seen = rng.random(len(targets)) < 0.9
        z = targets[seen] + rng.multivariate_normal([0, 0], R, size=int(seen.sum()))
        n = rng.poisson(8.0)
        radius, angle = 200.0 * np.sqrt(rng.random(n)), 2 * math.pi * rng.random(n)
        clutter = uav + np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
        z = rng.permutation(np.vstack([z, clutter]))
        if area is not None:
            z = Torus.from_area(area).wrap(z)
        fast.scan(t_s, uav, z)
        reference.scan(t_s, uav, z)
        assert fast.tracks() == reference.tracks()
    assert fast.n_confirmed >= 4  # the ring was tracked, not only clutter


def test_a_few_rows_wrap_in_floats_as_many_rows_in_arrays() -> None:
    torus = Torus.from_area(WRAPPING)
    rng = np.random.default_rng(1)
    lower, period = np.array([WRAPPING.x_min_m, WRAPPING.y_min_m]), torus.period_m
    positions = np.concatenate(
        [
            lower + rng.uniform(-2.0, 3.0, (200, 2)) * period,
            lower
            + rng.choice([-1e-12, 0.0, 1e-12], (200, 2))
            + rng.integers(-1, 2, (200, 2)) * period,
        ]
    )
    many = torus.wrap(positions)  # the array formulas
    for start in range(0, len(positions), 7):
        np.testing.assert_array_equal(
            torus.wrap(positions[start : start + 7]), many[start : start + 7]
        )


@pytest.mark.parametrize("area", [Area(0.0, 0.0, 1700.0, 1500.0, wrap=True), WRAPPING])
@pytest.mark.parametrize("rows", [3, 40], ids=["floats", "arrays"])
def test_positions_said_to_wrap_to_themselves_do(area: Area, rows: int) -> None:
    torus = Torus.from_area(area)
    rng = np.random.default_rng(2)
    lower, period = np.array([area.x_min_m, area.y_min_m]), torus.period_m
    inside = 0
    for trial in range(300):
        positions = lower + rng.uniform(0.0, 1.0, (rows, 2)) ** 3 * period
        if trial % 3 == 1:  # one row outside, or on the corner
            positions[rng.integers(rows)] = rng.choice([0.0, -1e-12, 1.0 + 1e-12]) * period
        if torus.wraps_to_itself(positions):
            inside += 1
            assert torus.wrap(positions).tobytes() == positions.tobytes()
    assert (inside > 0) == (area.x_min_m == 0.0)


def test_one_uav_is_the_nearest_of_it_twice() -> None:
    manager = TrackManager(TrackerSettings(), Q, R, DT, (-3.0, 3.0), WRAPPING, 200.0)
    rng = np.random.default_rng(3)
    points = (rng.uniform(-1.0, 2.0, (50, 2)) * 1700.0).tolist()
    uav = [(1690.0, 105.0)]
    assert manager._nearest2(points, uav) == manager._nearest2(points, uav * 2)


@pytest.mark.parametrize("area", [None, WRAPPING], ids=["plane", "wrapping"])
def test_the_candidate_sweep_finds_every_pair_within_the_gate(area: Area | None) -> None:
    """Candidates and detections around a corner (and, wrapping, across both edges): the
    sweep yields every pair within the radius, with the shortest differences."""
    manager = TrackManager(TrackerSettings(), Q, R, DT, (-3.0, 3.0), area, 200.0)
    torus = Torus.from_area(area) if area is not None else None
    rng = np.random.default_rng(4)
    corner = np.array([WRAPPING.x_max_m, WRAPPING.y_max_m])
    for _ in range(200):
        previous = corner + rng.uniform(-40.0, 40.0, (6, 2))
        z = np.vstack(
            [previous[:3] + rng.normal(0.0, 8.0, (3, 2)), corner + rng.uniform(-40, 40, (4, 2))]
        )
        if torus is not None:
            previous, z = torus.wrap(previous), torus.wrap(z)
        radius = 15.0
        pairs = list(manager._candidate_pairs(previous.tolist(), z.tolist(), radius))
        within = [(c, j, dx, dy) for c, j, dx, dy in pairs if dx * dx + dy * dy <= radius**2]
        expected = []
        for c, p in enumerate(previous):
            for j, q in enumerate(z):
                d = q - p if torus is None else torus.delta(q - p)
                if d @ d <= radius**2:
                    expected.append((c, j, *d.tolist()))
        assert within == expected
