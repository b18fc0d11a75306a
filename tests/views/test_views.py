"""Rerun views of mission logs: geometry against independent formulas, planned visit times
against root finding, and recordings read back (rerun.chunk.RrdReader) against the log itself
(read with MissionReader, not with the views' own loader)."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from collections import defaultdict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import scipy.optimize
import scipy.stats
from hypothesis import given, settings
from hypothesis import strategies as st
from rerun.chunk import RrdReader

from sat_replay.log.reader import MissionReader
from sat_replay.metrics import metrics_from_pairs, score_h
from sat_replay.types import Area, Plan, SolverStats, TrackSet, TruthSet, UavPlan, Waypoint
from sat_replay.views import entities as ent
from sat_replay.views import geometry as geo
from sat_replay.views.compare import RootNameError, comparison_notes, mission_roots
from sat_replay.views.recording import RecordingError, write_recording
from sat_replay.views.style import viridis
from sat_replay.views.visits import intercept_time_s, planned_visits
from tests.support.paths import REPO
from tests.support.synthetic_mission import SAT_LIKE, write_mission

RERUN_CLI = REPO / ".venv" / "bin" / "rerun"
SCALARS = "Scalars:scalars"

# --- geometry ---------------------------------------------------------------------------------


def test_chi2_2_quantile_matches_scipy() -> None:
    for p in (0.5, 0.85, 0.95, 0.99):
        assert geo.chi2_2_quantile(p) == pytest.approx(scipy.stats.chi2.ppf(p, 2), rel=1e-12)
    assert abs(geo.CHI2_2_95 - 5.991) < 5e-4


def _spd(a: float, b: float, rho: float) -> np.ndarray:
    return np.array([[a * a, rho * a * b], [rho * a * b, b * b]])


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(0.5, 500.0),
    b=st.floats(0.5, 500.0),
    rho=st.floats(-0.95, 0.95),
    mx=st.floats(-1e4, 1e4),
    my=st.floats(-1e4, 1e4),
)
def test_ellipse_points_lie_on_the_chi2_contour(a, b, rho, mx, my) -> None:
    cov = _spd(a, b, rho)
    strip = geo.covariance_ellipses(np.array([[mx, my]]), cov[None], samples=64)[0]
    d = strip - (mx, my)
    mahalanobis = np.einsum("si,ij,sj->s", d, np.linalg.inv(cov), d)
    np.testing.assert_allclose(mahalanobis, geo.CHI2_2_95, rtol=1e-8)
    assert np.array_equal(strip[0], strip[-1])


def test_ellipse_area_is_pi_chi2_sqrt_det() -> None:
    """The sampled polygon's area (shoelace) tends to pi * chi2 * sqrt(det P)."""
    cov = _spd(30.0, 8.0, 0.7)
    strip = geo.covariance_ellipses(np.zeros((1, 2)), cov[None], samples=2000)[0]
    x, y = strip[:-1, 0], strip[:-1, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    exact = math.pi * geo.CHI2_2_95 * math.sqrt(np.linalg.det(cov))
    assert area == pytest.approx(exact, rel=1e-4)


def test_ellipse_holds_95_percent_of_samples() -> None:
    """Monte Carlo: the fraction of N(mu, P) samples inside the drawn polygon is 0.95."""
    rng = np.random.default_rng(3)
    cov = _spd(40.0, 10.0, -0.6)
    strip = geo.covariance_ellipses(np.array([[5.0, -3.0]]), cov[None], samples=400)[0]
    samples = rng.multivariate_normal([5.0, -3.0], cov, size=40_000)
    inside = _inside_polygon(samples, strip[:-1])
    assert inside.mean() == pytest.approx(0.95, abs=0.004)


def _inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd ray casting."""
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = ((y0 > y) != (y1 > y)) & (x < (x1 - x0) * (y - y0) / (y1 - y0 + 1e-300) + x0)
    return crosses.sum(axis=1) % 2 == 1


def test_degenerate_covariance_gives_a_line_not_nan() -> None:
    cov = np.array([[[4.0, 0.0], [0.0, 0.0]]])
    strip = geo.covariance_ellipses(np.zeros((1, 2)), cov)[0]
    assert np.all(np.isfinite(strip))
    assert np.allclose(strip[:, 1], 0.0)
    assert np.max(np.abs(strip[:, 0])) == pytest.approx(2.0 * math.sqrt(geo.CHI2_2_95))


AREA = Area(0.0, 0.0, 2000.0, 1600.0, wrap=True)


def _copies_brute_force(x: float, y: float, r: float, area: Area) -> set[tuple[int, int]]:
    """Shifts (i, j) whose disc has a sample point strictly inside the area."""
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    rr, tt = np.meshgrid(np.linspace(0, r * 0.9999, 60), t)
    px, py = x + (rr * np.cos(tt)).ravel(), y + (rr * np.sin(tt)).ravel()
    out = set()
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            qx, qy = px + i * area.width_m, py + j * area.height_m
            inside = (qx > area.x_min_m) & (qx < area.x_max_m)
            inside &= (qy > area.y_min_m) & (qy < area.y_max_m)
            if inside.any():
                out.add((i, j))
    return out


@pytest.mark.parametrize(
    "x, y", [(1000.0, 800.0), (50.0, 800.0), (1990.0, 20.0), (100.0, 1550.0), (1000.0, 1599.0)]
)
def test_fov_copies_across_periodic_edges(x: float, y: float) -> None:
    r = 200.0
    centres, counts = geo.fov_centres(np.array([[x, y]]), r, AREA)
    assert counts.tolist() == [len(centres)]
    assert tuple(centres[0]) == (x, y)
    shifts = {
        (round((cx - x) / AREA.width_m), round((cy - y) / AREA.height_m)) for cx, cy in centres
    }
    assert shifts == _copies_brute_force(x, y, r, AREA)


def test_fov_single_circle_without_wrap() -> None:
    xy = np.array([[0.0, 0.0], [10.0, 10.0]])
    centres, counts = geo.fov_centres(xy, 200.0, Area(0, 0, 100, 100, wrap=False))
    assert counts.tolist() == [1, 1] and np.array_equal(centres, xy)


def test_trail_segments_match_a_loop() -> None:
    rng = np.random.default_rng(1)
    n_rows = 40
    rows, ids = [], []
    for k in range(n_rows):
        for i in range(4):
            if rng.random() < 0.8:
                rows.append(k)
                ids.append(i)
    rows_a, ids_a = np.array(rows), np.array(ids)
    xy = rng.uniform(0, 1000, (len(rows), 2))
    segments, seg_ids, counts = geo.trail_segments(rows_a, ids_a, xy, n_rows, (300.0, 300.0))
    expected: list[tuple[int, int, tuple[float, ...]]] = []
    where = {(r, i): j for j, (r, i) in enumerate(zip(rows, ids, strict=True))}
    for k in range(1, n_rows):
        for i in range(4):
            a, b = where.get((k - 1, i)), where.get((k, i))
            if a is None or b is None or np.any(np.abs(xy[b] - xy[a]) > 300.0):
                continue
            expected.append((k, i, (*xy[a], *xy[b])))
    got = [
        (int(k), int(i), tuple(s.ravel()))
        for k, i, s in zip(np.repeat(np.arange(n_rows), counts), seg_ids, segments, strict=True)
    ]
    assert sorted(got) == sorted(expected)


def test_nearest_image_is_the_periodic_distance() -> None:
    start = np.array([[10.0, 10.0]])
    end = geo.nearest_image(start, np.array([[1990.0, 1590.0]]), AREA)
    np.testing.assert_allclose(end, [[-10.0, -10.0]])


def test_viridis_ends_and_monotone_lightness() -> None:
    rgb = viridis(np.linspace(0, 1, 50), 0.0, 1.0).astype(float)
    assert tuple(rgb[0]) == (68, 1, 84) and tuple(rgb[-1]) == (253, 231, 37)
    luma = rgb @ [0.299, 0.587, 0.114]
    assert np.all(np.diff(luma) > 0)


# --- planned visits ---------------------------------------------------------------------------


@settings(max_examples=80, deadline=None)
@given(
    px=st.floats(-2000, 2000),
    py=st.floats(-2000, 2000),
    sx=st.floats(-2000, 2000),
    sy=st.floats(-2000, 2000),
    vx=st.floats(-5, 5),
    vy=st.floats(-5, 5),
)
def test_intercept_time_is_the_first_meeting(px, py, sx, sy, vx, vy) -> None:
    speed = 22.0
    tau = intercept_time_s((px, py), (sx, sy), (vx, vy), speed)

    def gap(t: float) -> float:
        return math.hypot(sx + vx * t - px, sy + vy * t - py) - speed * t

    assert gap(tau) == pytest.approx(0.0, abs=1e-6 * (1 + speed * tau))
    if tau > 1e-9:  # independent root of the same meeting condition
        root = scipy.optimize.brentq(gap, 0.0, tau * 1.5 + 1.0)
        assert tau == pytest.approx(root, rel=1e-7, abs=1e-9)


def test_intercept_of_a_faster_target_running_away_is_inf() -> None:
    assert intercept_time_s((0, 0), (100, 0), (30, 0), 22.0) == math.inf


def _plan(uav: UavPlan, t_s: float = 10.0) -> Plan:
    return Plan(t_s, "p", "1", (uav,), SolverStats("optimal"))


def test_planned_visits_along_waypoints() -> None:
    uav = UavPlan(0, (Waypoint(300, 0, 20.0, 5), Waypoint(300, 400, 0.0, 7)))
    visits = planned_visits(_plan(uav), {0: (0.0, 0.0)}, {0: 20.0}, {})
    assert visits == pytest.approx({5: 10.0 + 300 / 20, 7: 10.0 + 700 / 20 + 20.0})


def test_planned_visits_along_a_path_follow_its_arc_length() -> None:
    path = ((0.0, 0.0), (0.0, 100.0), (200.0, 100.0), (200.0, 0.0))
    uav = UavPlan(0, (Waypoint(200.0, 0.0, 0.0, 3),), path)
    visits = planned_visits(_plan(uav, 0.0), {0: (0.0, 0.0)}, {0: 10.0}, {})
    assert visits == pytest.approx({3: 40.0})  # 100 + 200 + 100 m at 10 m/s


def test_planned_visits_from_an_order_intercept_moving_tracks() -> None:
    from sat_replay.types import TrackEstimate

    cov = tuple(float(v) for v in np.eye(4).ravel())
    tracks = {
        1: TrackEstimate(1, (100.0, 0.0, 2.0, 0.0), cov),
        2: TrackEstimate(2, (100.0, 300.0, 0.0, -1.0), cov),
    }
    uav = UavPlan(0, order=(1, 2))
    visits = planned_visits(_plan(uav, 0.0), {0: (0.0, 0.0)}, {0: 20.0}, tracks)
    t1 = 100.0 / 18.0  # closing at 20 - 2 m/s
    meet1 = (100.0 + 2.0 * t1, 0.0)
    t2 = t1 + intercept_time_s(meet1, (100.0, 300.0 - t1), (0.0, -1.0), 20.0)
    assert visits == pytest.approx({1: t1, 2: t2})


# --- roots ------------------------------------------------------------------------------------


def test_mission_roots() -> None:
    assert mission_roots(1) == [""]
    assert mission_roots(3) == ["/a", "/b", "/c"]
    assert mission_roots(28)[26:] == ["/aa", "/ab"]
    assert mission_roots(2, ["orig", "re play"]) == ["/orig", "/re_play"]
    with pytest.raises(RootNameError):
        mission_roots(2, ["x"])
    with pytest.raises(RootNameError):
        mission_roots(2, ["a b", "a_b"])


# --- recordings read back ---------------------------------------------------------------------


@dataclass
class Entity:
    """One entity read back from an .rrd: its temporal rows as (time ns, value) per component
    (rows where the component is set), and its static components."""

    columns: dict[str, list[tuple[int, object]]] = field(default_factory=lambda: defaultdict(list))
    static: dict[str, list] = field(default_factory=dict)

    def times(self, component: str) -> list[int]:
        return [t for t, _ in self.columns[component]]

    def values(self, component: str) -> list:
        return [v for _, v in self.columns[component]]


def read_rrd(path: Path) -> dict[str, Entity]:
    out: dict[str, Entity] = defaultdict(Entity)
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if ":" in n]
        entity = out[chunk.entity_path]
        if chunk.is_static:
            for n in names:
                entity.static[n] = batch.column(n).to_pylist()
            continue
        times = batch.column(ent.TIMELINE).cast(pa.int64()).to_pylist()
        for n in names:
            values = batch.column(n).to_pylist()
            entity.columns[n] += [
                (t, v) for t, v in zip(times, values, strict=True) if v is not None
            ]
    for entity in out.values():
        for column in entity.columns.values():
            column.sort(key=lambda row: row[0])
    return dict(out)


def _rows(entities: dict[str, Entity], path: str, component: str) -> int:
    return len(entities[path].columns[component])


@pytest.fixture(scope="module")
def sample(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("views") / "sample.mcap"
    mission = replace(SAT_LIKE, duration_s=90.0, replan_s=30.0, seed=11)
    write_mission(path, mission, write_foxglove_grid=False)
    return path


@pytest.fixture(scope="module")
def recording(sample: Path) -> tuple[Path, dict[str, Entity]]:
    rrd = sample.with_suffix(".rrd")
    write_recording([sample], rrd)
    return rrd, read_rrd(rrd)


def _log_messages(path: Path) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    with MissionReader(path) as reader:
        for topic, _, obj in reader.messages():
            out[topic].append(obj)
    return out


def test_rrd_verify_passes(recording: tuple[Path, dict[str, Entity]]) -> None:
    if not RERUN_CLI.exists() and shutil.which("rerun") is None:
        pytest.skip("no rerun CLI")
    cli = str(RERUN_CLI) if RERUN_CLI.exists() else "rerun"
    env = {**os.environ, "CI": "1", "RERUN_ANALYTICS": "0"}
    done = subprocess.run(
        [cli, "rrd", "verify", str(recording[0])], capture_output=True, text=True, env=env
    )
    assert done.returncode == 0, done.stderr
    assert RrdReader(recording[0]).blueprints(), "the default blueprint is in the file"


def test_entities_have_one_row_per_message(sample, recording) -> None:
    _, entities = recording
    messages = _log_messages(sample)
    states = messages["/uav/0/state"]
    for part, component in (
        ("position", "Points2D:positions"),
        ("heading", "Arrows2D:vectors"),
        ("fov", "Ellipses2D:centers"),
        ("trail", "LineStrips2D:strips"),
        ("detections", "Points2D:positions"),
    ):
        assert _rows(entities, f"/world/uav/0/{part}", component) == len(states), part
    assert _rows(entities, "/geo/uav/0", "GeoPoints:positions") == len(states)
    truth = len(messages["/truth/targets"])
    assert _rows(entities, "/world/truth/targets", "Points2D:positions") == truth
    assert _rows(entities, "/world/truth/trails", "LineStrips2D:strips") == truth
    tracks = messages["/estimate/tracks"]
    for part, component in (
        ("estimates", "Points2D:positions"),
        ("ellipses", "LineStrips2D:strips"),
        ("velocity", "Arrows2D:vectors"),
        ("error", "LineStrips2D:strips"),
    ):
        assert _rows(entities, f"/world/tracks/{part}", component) == len(tracks), part
    assert _rows(entities, "/world/grid", "Image:buffer") == len(messages["/estimate/grid"])
    plans = messages["/plan"]
    assert _rows(entities, "/world/plan/uav/0/path", "LineStrips2D:strips") == len(plans)
    for stage in ("mpctsp", "traversal", "trail", "ocp"):
        assert _rows(entities, f"/world/plan/stages/{stage}", "LineStrips2D:strips") == len(plans)
    assert _rows(entities, "/log/plans", "TextLog:text") == len(plans)
    assert _rows(entities, "/log/events", "TextLog:text") == len(messages["/events"])
    assert _rows(entities, "/metrics/planner/wall_s", SCALARS) == len(plans)
    per_target: dict[int, int] = defaultdict(int)
    for nvp in messages["/estimate/nvp"]:
        for w in nvp.windows:
            per_target[w.target_id] += 1
    assert per_target
    for target_id, n in per_target.items():
        assert _rows(entities, f"/nvp/T{target_id}/deadline_in_s", SCALARS) == n


def test_uav_positions_and_times_are_the_logged_states(sample, recording) -> None:
    _, entities = recording
    states = _log_messages(sample)["/uav/0/state"]
    position = entities["/world/uav/0/position"]
    assert position.times("Points2D:positions") == [round(s.t_s * 1e9) for s in states]
    got = np.array([row[0] for row in position.values("Points2D:positions")])
    np.testing.assert_allclose(got, [(s.x_m, s.y_m) for s in states], atol=1e-3)


def test_track_ellipses_are_95_percent_contours_of_the_logged_covariance(sample, recording) -> None:
    _, entities = recording
    tracks = _log_messages(sample)["/estimate/tracks"]
    ellipses = entities["/world/tracks/ellipses"].values("LineStrips2D:strips")
    k = max(range(len(tracks)), key=lambda i: len(tracks[i].tracks))
    assert len(ellipses[k]) == len(tracks[k].tracks) > 0
    for strip, track in zip(ellipses[k], tracks[k].tracks, strict=True):
        d = np.array(strip) - track.position
        p_inv = np.linalg.inv(track.covariance_matrix[:2, :2])
        m = np.einsum("si,ij,sj->s", d, p_inv, d)
        np.testing.assert_allclose(m, geo.CHI2_2_95, rtol=1e-3)  # float32 on disk


def test_error_lines_end_at_the_truth(sample, recording) -> None:
    _, entities = recording
    messages = _log_messages(sample)
    truth_by_t = {round(s.t_s * 1e9): s for s in messages["/truth/targets"]}
    error = entities["/world/tracks/error"]
    for (t_ns, strips), ids in zip(
        error.columns["LineStrips2D:strips"], error.values("LineStrips2D:class_ids"), strict=True
    ):
        truth = {t.target_id: (t.x_m, t.y_m) for t in truth_by_t[t_ns].targets}
        for strip, target_id in zip(strips or [], ids or [], strict=True):
            end = geo.nearest_image(np.array([strip[0]]), np.array([truth[target_id]]), AREA)
            np.testing.assert_allclose(strip[1], end[0], atol=1e-3)


def test_h_so_far_ends_at_the_mission_score(sample, recording) -> None:
    _, entities = recording
    messages = _log_messages(sample)
    truth = {round(s.t_s * 1e9): s for s in messages["/truth/targets"]}
    pairs: list[tuple[TruthSet, TrackSet]] = [
        (truth[round(t.t_s * 1e9)], t) for t in messages["/estimate/tracks"]
    ]
    expected = score_h(metrics_from_pairs(pairs, 200.0, AREA))
    h = entities["/metrics/score/h_so_far"].values(SCALARS)
    assert h[-1][0] == pytest.approx(expected, rel=1e-12)


def test_grid_image_follows_the_probability_map(sample, recording) -> None:
    """Each map on its own scale: its least likely cell is viridis' first colour, its most
    likely the last, and brightness grows with p; the absolute level is a series."""
    _, entities = recording
    grids = _log_messages(sample)["/estimate/grid"]
    buffers = entities["/world/grid"].values("Image:buffer")
    assert len(buffers) == len(grids)
    for g, buffer in zip(grids, buffers, strict=True):
        rgb = np.array(buffer[0], dtype=np.uint8).reshape(g.ny, g.nx, 3)
        p = g.array
        if p.max() == p.min():
            continue
        assert tuple(rgb[np.unravel_index(p.argmin(), p.shape)]) == (68, 1, 84)
        assert tuple(rgb[np.unravel_index(p.argmax(), p.shape)]) == (253, 231, 37)
        luma = (rgb.astype(float) @ [0.299, 0.587, 0.114]).ravel()
        order = np.argsort(p.ravel(), kind="stable")
        assert np.all(np.diff(luma[order]) >= -1.0)  # rounding to uint8
    p_max = entities["/metrics/grid/p_max"].values(SCALARS)
    np.testing.assert_allclose([v[0] for v in p_max], [max(g.values) for g in grids])
    flip = entities["/world"].static["Transform3D:scale"][0]
    np.testing.assert_allclose(flip, [[1.0, -1.0, 1.0]])


def test_planned_visit_series_uses_the_latest_plan(sample, recording) -> None:
    """Time to the planned visit = (plan time + waypoint distance / speed) - t."""
    _, entities = recording
    messages = _log_messages(sample)
    plans: list[Plan] = messages["/plan"]
    states = messages["/uav/0/state"]
    series = [p for p in entities if p.endswith("/visit_in_s")]
    assert series
    for path in series:
        target_id = int(path.split("/")[2][1:])
        e = entities[path]
        for t_ns, value in e.columns[SCALARS]:
            plan = max((p for p in plans if round(p.t_s * 1e9) <= t_ns), key=lambda p: p.t_s)
            state = max((s for s in states if s.t_s <= plan.t_s), key=lambda s: s.t_s)
            wps = plan.uavs[0].waypoints
            points = [(state.x_m, state.y_m)] + [(w.x_m, w.y_m) for w in wps]
            upto = next(i for i, w in enumerate(wps) if w.target_id == target_id) + 1
            dist = sum(math.dist(points[i], points[i + 1]) for i in range(upto))
            assert value[0] == pytest.approx(plan.t_s + dist / state.speed_mps - t_ns / 1e9)


def test_comparison_puts_each_log_under_its_root(sample, tmp_path) -> None:
    other = tmp_path / "other.mcap"
    write_mission(other, replace(SAT_LIKE, duration_s=40.0, seed=12), write_foxglove_grid=False)
    rrd = tmp_path / "cmp.rrd"
    result = write_recording([sample, other], rrd, names=["orig", "replay"])
    entities = read_rrd(rrd)
    assert not any(p.startswith("/world") for p in entities)
    n_orig = len(_log_messages(sample)["/uav/0/state"])
    n_replay = len(_log_messages(other)["/uav/0/state"])
    assert _rows(entities, "/orig/world/uav/0/position", "Points2D:positions") == n_orig
    assert _rows(entities, "/replay/world/uav/0/position", "Points2D:positions") == n_replay
    assert [m.root for m in result.missions] == ["/orig", "/replay"]
    assert any("seed" in note for note in result.notes)
    default = write_recording([sample, other], tmp_path / "ab.rrd")
    assert [m.root for m in default.missions] == ["/a", "/b"]


def test_comparison_notes_for_the_same_mission_are_empty(sample) -> None:
    with MissionReader(sample) as reader:
        config = reader.config
    assert comparison_notes([config, config]) == []


def test_bad_output_is_a_clear_error(sample, tmp_path) -> None:
    with pytest.raises(RecordingError, match=r"\.rrd"):
        write_recording([sample], tmp_path / "out.txt")
    with pytest.raises(RecordingError, match="does not exist"):
        write_recording([sample], tmp_path / "missing" / "out.rrd")


def test_view_command(sample, tmp_path, capsys) -> None:
    import sat_replay.cli.planner_commands  # a second command, as in the app
    import sat_replay.cli.view_commands  # noqa: F401  (registers the command)
    from sat_replay.cli.app import app

    rrd = tmp_path / "cli.rrd"
    with pytest.raises(SystemExit) as done:
        app(args=["view", str(sample), "--rrd", str(rrd), "--json"], standalone_mode=True)
    assert done.value.code in (0, None)
    assert rrd.exists() and '"rrd"' in capsys.readouterr().out


def _field_log(path: Path, with_messages: bool = True) -> None:
    """A real-flight-like log: UAV states, tracks and events, no truth, grid, plans or
    scenario parameters."""
    from sat_replay.log.writer import MissionWriter
    from sat_replay.types import Event, GeoOrigin, MissionConfig, TrackEstimate, UavState

    config = MissionConfig(
        "field", 0, 60.0, "none", "0", GeoOrigin(78.9, 11.9), source="import:px4"
    )
    cov = tuple(float(v) for v in np.diag([25.0, 9.0, 1.0, 1.0]).ravel())
    with MissionWriter(path, config) as writer:
        if not with_messages:
            return
        for k in range(50):
            t = k * 0.2
            writer.write_uav_state(UavState(3, t, 100.0 + 20 * t, -50.0, 0.0, 20.0))
            if k % 5 == 0:
                track = TrackEstimate(9, (300.0, 40.0, 0.5, 0.0), cov)
                writer.write_tracks(TrackSet(t, (track,)))
        writer.write_event(Event(1.0, "loiter_start", "over target 9", "warning"))


def test_a_field_log_without_truth_grid_or_plans(tmp_path) -> None:
    log = tmp_path / "field.mcap"
    _field_log(log)
    rrd = tmp_path / "field.rrd"
    write_recording([log], rrd)
    entities = read_rrd(rrd)
    assert _rows(entities, "/world/uav/3/position", "Points2D:positions") == 50
    assert _rows(entities, "/world/tracks/ellipses", "LineStrips2D:strips") == 10
    assert not any("truth" in p or p.startswith("/world/grid") for p in entities)
    assert "/metrics/score/h_so_far" not in entities  # no truth: no score
    assert "/world/uav/3/fov" not in entities  # no FOV radius in the log
    # the area is the extent of the data: the UAV's x from 100 to 296 m and the track at 300 m
    strip = np.array(entities["/world/area"].static["LineStrips2D:strips"][0][0])
    assert strip[:, 0].min() < 100.0 and strip[:, 0].max() > 300.0
    levels = entities["/log/events"].values("TextLog:level")
    assert levels == [["WARN"]]
    # without truth, the tracks carry the labels
    assert entities["/world/tracks/estimates"].static["Points2D:show_labels"] == [[True]]


def test_an_empty_log_still_gives_a_valid_recording(tmp_path) -> None:
    log = tmp_path / "empty.mcap"
    _field_log(log, with_messages=False)
    rrd = tmp_path / "empty.rrd"
    result = write_recording([log], rrd)
    assert result.missions[0].uav_states == {}
    assert "/world/area" in read_rrd(rrd)


@pytest.mark.slow
def test_a_simulated_mission_converts(tmp_path) -> None:
    """The simulator's own log (sat, lawnmower, 60 s): every state and track set is drawn."""
    from sat_replay.mission.run import prepare, run_prepared

    log = tmp_path / "sim.mcap"
    run_prepared(prepare("sat", "lawnmower", 3, {}, {}, 60.0), log)
    rrd = tmp_path / "sim.rrd"
    write_recording([log], rrd)
    entities = read_rrd(rrd)
    messages = _log_messages(log)
    n_states = len(messages["/uav/0/state"])
    assert n_states > 500
    assert _rows(entities, "/world/uav/0/position", "Points2D:positions") == n_states
    n_tracks = len(messages["/estimate/tracks"])
    assert _rows(entities, "/world/tracks/ellipses", "LineStrips2D:strips") == n_tracks
    assert _rows(entities, "/world/grid", "Image:buffer") == len(messages["/estimate/grid"])
    assert _rows(entities, "/metrics/score/h_so_far", SCALARS) > 0


def test_false_alarms_and_tentative_tracks_are_drawn_apart(tmp_path: Path) -> None:
    from sat_replay.mission.run import prepare, run_prepared
    from sat_replay.scenarios.base import parse_assignments
    from sat_replay.types import NO_TARGET

    log = tmp_path / "clutter.mcap"
    # estimates at every scan: a tentative track lives a few scans, a 1 Hz sample rarely holds one
    sets = parse_assignments(
        ["clutter_per_scan=3", "labelled=false", "p_detect=0.9", "estimate_rate_hz=10"]
    )
    run_prepared(prepare("sat", "lawnmower", 4, sets, {}, 60.0), log)
    rrd = tmp_path / "clutter.rrd"
    write_recording([log], rrd)
    entities = read_rrd(rrd)
    messages = _log_messages(log)
    false_alarms = [
        (d.x_m, d.y_m)
        for scan in messages["/truth/detections"]
        for d in scan.detections
        if d.target_id == NO_TARGET
    ]
    drawn = entities["/world/uav/0/false_alarms"].values("Points2D:positions")
    assert false_alarms and sum(len(v) for v in drawn) == len(false_alarms)
    np.testing.assert_allclose(
        np.array([p for v in drawn for p in v]), np.array(false_alarms), atol=1e-3
    )
    tentative = sum(len(s.tentative) for s in messages["/estimate/tracks"])
    points = entities["/world/tracks/tentative/points"].values("Points2D:positions")
    assert tentative and sum(len(v) for v in points) == tentative
    confirmed = sum(len(s.tracks) for s in messages["/estimate/tracks"])
    estimates = entities.get("/world/tracks/estimates")
    drawn_confirmed = estimates.values("Points2D:positions") if estimates else []
    assert sum(len(v) for v in drawn_confirmed) == confirmed  # no tentative track among them
    assert "Points2D:colors" in entities["/world/tracks/tentative/points"].static
