"""``sat`` 2: the search-and-track planner of chapter 5, rebuilt where it lost the score H, and
for several UAVs. ``sat@1`` (:mod:`planners.sat.planner`) is the thesis's Fig. 5.4 as printed.

At each replan, for all UAVs together:

1. **belief** (:mod:`planners.sat.belief`): where the objects not located yet may be, cleared
   by the sensor's real footprint along the paths flown since the last replan and carried by
   the objects' motion; lost tracks join it as Gaussians. (The thesis's map (5.7) clears a
   cell only near its centre, so a plan on it sweeps lanes one cell apart instead of two.)
2. **object nodes** (5.6.1, :mod:`planners.sat.nodes`): p_ideal (5.32) from the snapshot's
   map, t_ideal of every located track from Theorem 1, the node where its estimate will be
   then; a node is *due* when t_ideal is within the routing horizon ``horizon_s``.
3. **traversal** (5.6.3 for paths, :mod:`planners.sat.sequence`): which UAV meets which due
   node in which order, by the lateness of straight flights (5.27) then their length.
4. **mpctsp** (5.24 for several UAVs, :mod:`planners.sat.routes`): one path per UAV through
   its due nodes in that order and through search blocks (:mod:`planners.sat.blocks`, one
   sensor swath wide, prize: the belief's mass), each block at most once, each UAV within its
   budgets (an object by U t_ideal, the route by U ``horizon_s``); exact branch-and-cut
   (:mod:`planners.routing.team`) to ``route_max_nodes`` nodes, warm-started.
5. **trail** (5.6.4, :mod:`planners.sat.steer`): each UAV's route timed by the intercept (5.27)
   and flown by the P-controller (5.28) for t_end.
6. **ocp** (5.6.5, :mod:`planners.sat.refine`): (5.29) over the nodes the trail used,
   initialised from it; the UAVs one after the other, each kept ``min_separation_m`` from the
   paths of those before it (several UAVs). A failed or late OCP leaves the UAV on its trail.

The plan's paths are then checked pairwise: closer than ``min_separation_m`` at a common time
within the OCP horizon and the plan is a ``fallback`` that says so (the term ``separation_m``
is the smallest distance planned). Stages are recorded per UAV as in ``sat@1``: object_nodes,
traversal, mpctsp (nodes: an object by its target id, a block i as -1 - i), trail, ocp; the
terms: p_ideal, t_ideal.<id>, t_visit.<id>, prize, prize_bound, unlocated, separation_m and
each stage's wall time.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from planners.ocp.dubins_model import PathBounds
from planners.routing.team.problem import NodeKey
from planners.sat.belief import SearchBelief
from planners.sat.blocks import Blocks
from planners.sat.factory import SAT
from planners.sat.intercept import intercept_batch
from planners.sat.nodes import ObjectNode, ideal_probability, object_nodes, place_in_area
from planners.sat.params2 import Sat2Params
from planners.sat.refine import RefineProblem, attraction_weight, prepare, refine
from planners.sat.routes import RoutePlan, route_problem, solve_routes
from planners.sat.sequence import ObjectSequence, best_sequences
from planners.sat.steer import steer
from planners.sat.trail import Trail
from planners.sat.traversal import MovingNode, time_sequence
from sat_replay.types import (
    Plan,
    PlanStage,
    SolverStats,
    UavPlan,
    UavState,
    WorldSnapshot,
)

Vec = tuple[float, float]


def _xy(points: np.ndarray) -> tuple[Vec, ...]:
    return tuple((float(x), float(y)) for x, y in np.asarray(points).reshape(-1, 2))


def _encode(key: NodeKey) -> int:
    """Stage node ids: an object by its target id, a block i as -1 - i."""
    kind, ident = key
    return ident if kind == "object" else -1 - ident


def _encoded(seq: list[MovingNode], used: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(_encode(seq[i].key) for i in used if seq[i].key[0] != "hold")


@dataclass
class _Uav:
    """One UAV's share of a replan."""

    state: UavState
    stages: list[PlanStage] = field(default_factory=list)
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    order: tuple[int, ...] = ()
    fallback: str = ""
    grid_xy: np.ndarray | None = None  # the path at the OCP's grid times, for separation


class Sat2Planner:
    name = SAT.name
    version = SAT.version
    description = SAT.description
    oracle = SAT.oracle
    Params: ClassVar[type[Sat2Params]] = Sat2Params

    def __init__(self, params: Sat2Params, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = params.dt_sim_s
        self.replan_on: frozenset[str] = frozenset()
        self._belief: SearchBelief | None = None
        self._blocks: Blocks | None = None
        self._flown: dict[int, tuple[float, np.ndarray]] = {}  # uav -> (t0, planned path)
        self._at: dict[int, np.ndarray] = {}  # uav -> position at the last replan
        self._routes: dict[int, tuple[NodeKey, ...]] = {}
        self._prepared: set[int] = set()
        self._prepare(0)  # the OCP's NLP is built once, here, not in the first replan's budget

    # --- the pipeline -------------------------------------------------------------------------
    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        deadline = started + self.params.time_budget_s
        uavs = [_Uav(u) for u in sorted(snapshot.uavs, key=lambda u: u.uav_id)]
        terms: list[tuple[str, float]] = []
        t0 = time.perf_counter()
        prizes = self._update_belief(snapshot)
        terms.append(("wall.belief", time.perf_counter() - t0))
        objects, p_ideal = self._object_nodes(snapshot, uavs, terms)
        sequences, due = self._traversal(snapshot, uavs, objects, terms)
        routes = self._mpctsp(snapshot, uavs, due, sequences, prizes, terms, deadline)
        claimed = {i for u in uavs for i in u.order}
        for k, uav in enumerate(uavs):
            keys = routes.keys[k] if routes is not None else ()
            free = [o for o in objects if o.target_id not in claimed]
            self._fly(snapshot, uav, free, due, keys, terms, deadline, uavs[:k])
            claimed |= set(uav.order)
        separation = self._separation(uavs)
        terms.append(("separation_m", separation))
        self._remember(snapshot, uavs)
        return self._plan(snapshot, uavs, terms, separation, routes, started, p_ideal)

    # --- 1. belief ----------------------------------------------------------------------------
    def _update_belief(self, snapshot: WorldSnapshot) -> np.ndarray:
        p = self.params
        if self._belief is None or self._blocks is None:
            self._blocks = Blocks.for_area(
                snapshot.area, snapshot.sensor.fov_radius_m, p.cells_per_block
            )
            grid = self._blocks.belief_grid(snapshot.area, p.object_speed_mps, p.velocity_classes)
            self._belief = SearchBelief(grid, snapshot.sensor.fov_radius_m, p.belief_step_s)
            self._belief.reset(
                snapshot.t_s, max(0, snapshot.observer.n_objects - len(snapshot.tracks))
            )
        belief = self._belief
        located = {
            o.target_id
            for o in object_nodes(
                snapshot.tracks,
                snapshot.observer.q_matrix,
                snapshot.observer.dt_s,
                snapshot.sensor.fov_radius_m,
                p.lost_probability,
                snapshot.area,
                lost_probability=p.lost_probability,
                t_ideal_max_s=p.t_ideal_max_s,
            )
        }
        for track in snapshot.tracks:
            if track.target_id not in located and track.target_id not in belief.lost:
                belief.add_track(track)
                belief.lost.add(track.target_id)
        belief.lost &= {t.target_id for t in snapshot.tracks} - located
        unknown = max(0, snapshot.observer.n_objects - len(snapshot.tracks))
        belief.advance(snapshot.t_s, self._flown_since(snapshot), unknown + len(belief.lost))
        return self._blocks.prizes(belief.cell_mass)

    def _flown_since(self, snapshot: WorldSnapshot) -> list[tuple[float, np.ndarray]]:
        """(time, positions of every UAV) since the last replan (module docstring of
        :mod:`planners.sat.belief`), every ``path_step_s``."""
        t_now = snapshot.t_s
        step = self.params.path_step_s
        fov = snapshot.sensor.fov_radius_m
        tracks: list[np.ndarray] = []
        t_prev = self._belief.t_s if self._belief is not None else t_now
        times = np.arange(t_prev, t_now + 1e-9, step)
        if times.size == 0 or times[-1] < t_now - 1e-9:
            times = np.append(times, t_now)
        for uav in snapshot.uavs:
            now = np.array([uav.x_m, uav.y_m])
            flown = self._flown.get(uav.uav_id)
            start = self._at.get(uav.uav_id, now)
            at: np.ndarray | None = None
            if flown is not None:
                at = _along(flown[1], flown[0], step, times)
                if np.hypot(*(at[-1] - now)) > fov:  # it did not fly that plan
                    at = None
            if at is None:
                f = (times - t_prev) / max(t_now - t_prev, 1e-9)
                at = start[None, :] + f[:, None] * (now - start)[None, :]
            at[-1] = now
            tracks.append(at)
        stacked = np.stack(tracks, axis=1)  # (times, uavs, 2)
        return [(float(t), stacked[i]) for i, t in enumerate(times)]

    # --- 2. object nodes ----------------------------------------------------------------------
    def _object_nodes(
        self, snapshot: WorldSnapshot, uavs: list[_Uav], terms: list[tuple[str, float]]
    ) -> tuple[list[ObjectNode], float]:
        t0 = time.perf_counter()
        p = self.params
        prizes = np.asarray(snapshot.grid.values) if snapshot.grid is not None else np.zeros(0)
        p_ideal = ideal_probability(prizes, p.p_ideal_cap)  # (5.32)
        objects = object_nodes(
            snapshot.tracks,
            snapshot.observer.q_matrix,
            snapshot.observer.dt_s,
            snapshot.sensor.fov_radius_m,
            p_ideal,
            snapshot.area,
            lost_probability=p.lost_probability,
            t_ideal_max_s=p.t_ideal_max_s,
        )
        wall = time.perf_counter() - t0
        stage = PlanStage(
            "object_nodes",
            _xy(np.array([o.ideal_m for o in objects])) if objects else (),
            tuple(o.target_id for o in objects),
            SolverStats("optimal", objective=p_ideal, wall_s=wall),
        )
        for uav in uavs:
            uav.stages.append(stage)
        terms += [("p_ideal", p_ideal)] + [(f"t_ideal.{o.target_id}", o.t_ideal_s) for o in objects]
        terms.append(("wall.object_nodes", wall))
        return objects, p_ideal

    # --- 3. traversal: the due nodes' split and order -----------------------------------------
    def _traversal(
        self,
        snapshot: WorldSnapshot,
        uavs: list[_Uav],
        objects: list[ObjectNode],
        terms: list[tuple[str, float]],
    ) -> tuple[list[ObjectSequence], list[ObjectNode]]:
        t0 = time.perf_counter()
        speed = self._speed(snapshot)
        due = self._due(snapshot, uavs, objects, speed)
        sequences = best_sequences(
            np.array([u.state.position for u in uavs]),
            np.array([o.position_m for o in due]).reshape(-1, 2),
            np.array([o.velocity_mps for o in due]).reshape(-1, 2),
            np.array([o.t_ideal_s for o in due]),
            speed,
            snapshot.area,
            self.params.eta_m,
        )
        wall = time.perf_counter() - t0
        for uav, seq in zip(uavs, sequences, strict=True):
            ids = tuple(due[i].target_id for i in seq.order)
            uav.stages.append(
                PlanStage(
                    "traversal",
                    _xy(np.vstack([uav.state.position, seq.points_m])),
                    ids,
                    SolverStats(
                        "optimal" if seq.exact else "heuristic",
                        objective=seq.lateness_s2,
                        wall_s=wall,
                        message=f"{len(ids)} due objects, lateness {seq.lateness_s2:.4g} s^2",
                    ),
                )
            )
            uav.order = ids
            uav.path = np.vstack([uav.state.position, seq.points_m])
        terms.append(("wall.traversal", wall))
        return sequences, due

    def _due(
        self, snapshot: WorldSnapshot, uavs: list[_Uav], objects: list[ObjectNode], speed: float
    ) -> list[ObjectNode]:
        """The objects whose t_ideal is within ``due_lead_s`` of the nearest UAV's intercept
        (5.27): the UAV must set out for them before the next replan or two."""
        if not objects:
            return []
        xy = np.array([u.state.position for u in uavs])
        rows = np.repeat(np.arange(len(uavs)), len(objects))
        objs = np.tile(np.arange(len(objects)), len(uavs))
        s0 = np.array([o.position_m for o in objects])
        v = np.array([o.velocity_mps for o in objects])
        tau, _ = intercept_batch(
            xy[rows],
            np.zeros(rows.size),
            s0[objs],
            v[objs],
            speed,
            snapshot.area,
            self.params.eta_m,
        )
        direct = tau.reshape(len(uavs), len(objects)).min(axis=0)
        lead = self.params.due_lead_s
        return [o for o, t in zip(objects, direct.tolist(), strict=True) if o.t_ideal_s <= t + lead]

    # --- 4. mPCTSP ----------------------------------------------------------------------------
    def _mpctsp(
        self,
        snapshot: WorldSnapshot,
        uavs: list[_Uav],
        due: list[ObjectNode],
        sequences: list[ObjectSequence],
        prizes: np.ndarray,
        terms: list[tuple[str, float]],
        deadline: float,
    ) -> RoutePlan | None:
        t0 = time.perf_counter()
        assert self._blocks is not None
        limit = min(self.params.route_time_s, deadline - t0 - 0.1)
        if limit <= 0.01:
            for uav in uavs:
                self._fail(uav, "mpctsp", "no time left in the planner's budget")
            return None
        speed = self._speed(snapshot)
        problem = route_problem(
            np.array([u.state.pose for u in uavs]),
            due,
            sequences,
            self._blocks.centres_m,
            prizes,
            speed,
            self.params.horizon_s,
            speed / snapshot.platform.max_turn_rate_rps,
        )
        warm = (
            [self._routes.get(u.state.uav_id, ()) for u in uavs] if self.params.warm_start else None
        )
        routes = solve_routes(
            problem, limit, warm, self.params.route_rel_gap, self.params.route_max_nodes
        )
        sol = routes.solution
        wall = time.perf_counter() - t0
        if not sol.paths:
            for uav in uavs:
                self._fail(uav, "mpctsp", f"no route found ({sol.status})")
            return None
        for k, uav in enumerate(uavs):
            keys = routes.keys[k]
            self._routes[uav.state.uav_id] = keys
            pts = [uav.state.position] + [problem.xy_m[problem.keys.index(key)] for key in keys]
            uav.stages.append(
                PlanStage(
                    "mpctsp",
                    _xy(np.array(pts)),
                    tuple(_encode(key) for key in keys),
                    SolverStats(
                        sol.status,
                        objective=sol.prize,
                        wall_s=wall,
                        iterations=sol.nodes,
                        gap=sol.gap,
                        message=f"{len(problem.legs)} legs, {sol.cuts} cuts, "
                        f"{sol.lp_solves} LP solves",
                    ),
                )
            )
            uav.path = np.array(pts)
        terms += [("prize", sol.prize), ("prize_bound", sol.bound), ("wall.mpctsp", wall)]
        return routes

    # --- 5.-6. trail and OCP ------------------------------------------------------------------
    def _fly(
        self,
        snapshot: WorldSnapshot,
        uav: _Uav,
        objects: list[ObjectNode],
        due: list[ObjectNode],
        keys: tuple[NodeKey, ...],
        terms: list[tuple[str, float]],
        deadline: float,
        before: list[_Uav],
    ) -> None:
        p = self.params
        speed = self._speed(snapshot)
        u_max = snapshot.platform.max_turn_rate_rps  # u_lim of (5.29c)
        t0 = time.perf_counter()
        seq = self._moving(keys, due) if keys else self._moving_objects(uav, due)
        if not seq:  # nothing due, nothing to search: towards the next object no UAV flies to
            soon = sorted(objects, key=lambda o: o.t_ideal_s)[:1]
            seq = self._moving(tuple(("object", o.target_id) for o in soon), soon)
            uav.order = tuple(o.target_id for o in soon)
        if not seq:  # nothing at all: circle where it is
            seq = [MovingNode(("hold", 0), uav.state.position.copy(), np.zeros(2))]
        times, points = time_sequence(uav.state.position, seq, speed, snapshot.area, p.eta_m)
        for m, t in zip(seq, times, strict=True):
            if m.is_object:
                terms.append((f"t_visit.{m.key[1]}", float(t)))
        radius = speed / u_max
        trail = steer(
            np.array(uav.state.pose),
            points,
            speed,
            u_max,
            p.t_end_s,
            accept_m=p.accept_radius_m or radius,
            pass_m=2.0 * radius,
        )
        wall = time.perf_counter() - t0
        uav.stages.append(
            PlanStage(
                "trail",
                _xy(trail.path_xy),
                _encoded(seq, trail.used),
                SolverStats(
                    "optimal",
                    wall_s=wall,
                    iterations=trail.rhs_evaluations,
                    message=f"{len(trail.visits)} of {len(seq)} nodes reached in {p.t_end_s:.0f} s",
                ),
            )
        )
        terms.append(("wall.trail", wall))
        uav.path = trail.path_xy[:: max(1, round(p.path_step_s / 0.5))]
        uav.grid_xy = trail.z_at(np.arange(0.0, p.t_end_s + 1e-9, p.ocp_dt_s))[:, :2]
        if p.ocp == "on" or (p.ocp == "separation" and self._too_close(uav, before)):
            self._ocp(snapshot, uav, seq, points, trail, terms, deadline, before)

    def _too_close(self, uav: _Uav, before: list[_Uav]) -> bool:
        """Whether the UAV's path comes closer than ``min_separation_m`` to an earlier one's."""
        return any(self._separation([uav, b]) < self.params.min_separation_m for b in before)

    def _ocp(
        self,
        snapshot: WorldSnapshot,
        uav: _Uav,
        seq: list[MovingNode],
        points: np.ndarray,
        trail: Trail,
        terms: list[tuple[str, float]],
        deadline: float,
        before: list[_Uav],
    ) -> None:
        p = self.params
        t0 = time.perf_counter()
        speed = self._speed(snapshot)
        u_max = snapshot.platform.max_turn_rate_rps
        visit = dict(trail.visits)
        nodes = np.array(
            [
                place_in_area(seq[i].s0_m + visit[i] * seq[i].v_mps, snapshot.area)
                if seq[i].is_object and i in visit
                else points[i]
                for i in trail.used
            ]
        ).reshape(-1, 2)[: p.ocp_max_nodes]
        n_cell = self._blocks.n if self._blocks is not None else max(1, len(seq))
        mu = attraction_weight(n_cell)  # (5.34)
        problem = RefineProblem(
            np.array(uav.state.pose),
            nodes,
            PathBounds.from_area(snapshot.area, u_max, p.eta_m),
            speed,
            snapshot.observer.k0_per_m2,
            mu,
            p.t_end_s,
            p.ocp_dt_s,
        )
        grid = np.arange(problem.n_intervals + 1) * problem.h_s
        guess_z = trail.z_at(grid)
        guess_u = np.clip(np.diff(guess_z[:, 2]) / problem.h_s, -u_max, u_max)
        others = [b.grid_xy for b in before if b.grid_xy is not None]
        others_xy = np.stack(others) if others and p.min_separation_m > 0 else None
        if others_xy is not None and others_xy.shape[1] != grid.size:
            others_xy = None
        n_others = 0 if others_xy is None else others_xy.shape[0]
        self._prepare(n_others)
        try:
            if deadline - t0 < 0.5 * p.ocp_time_s:
                raise RuntimeError("no time left in the planner's budget")
            result = refine(
                problem,
                guess_z,
                guess_u,
                p.ocp_time_s,
                substeps=1,
                n_slots=p.ocp_max_nodes,
                others_xy_m=others_xy,
                separation_m=p.min_separation_m,
                max_iter=p.ocp_max_iter,
            )
            if result.status in ("infeasible", "failed"):
                raise RuntimeError(f"IPOPT: {result.message}")
            short = _shortfall(result.z[:, :2], others_xy, p.min_separation_m)
            apart = short < _shortfall(guess_z[:, :2], others_xy, p.min_separation_m) - 1.0
            if result.merit > result.guess_merit and not apart:
                raise RuntimeError(f"IPOPT ({result.message}) no better than the trail")
        except RuntimeError as exc:
            uav.stages.append(PlanStage("ocp", (), (), SolverStats("failed", message=str(exc))))
            terms.append(("wall.ocp", time.perf_counter() - t0))
            return  # the UAV flies its trail
        wall = time.perf_counter() - t0
        path = result.path_xy(p.path_step_s)
        uav.stages.append(
            PlanStage(
                "ocp",
                _xy(path),
                _encoded(seq, trail.used[: nodes.shape[0]]),
                SolverStats(
                    result.status,
                    objective=result.objective,
                    wall_s=wall,
                    iterations=result.iterations,
                    message=f"{nodes.shape[0]} nodes, mu {mu:.4g}, {n_others} other UAVs; "
                    f"{result.message}",
                ),
            )
        )
        terms += [("ocp_J", result.objective), ("wall.ocp", wall)]
        uav.path = path
        uav.grid_xy = result.z[:, :2]

    def _prepare(self, n_others: int) -> None:
        """Build the OCP's NLP for ``n_others`` other UAVs once (outside the first budget)."""
        if n_others in self._prepared:
            return
        p = self.params
        prepare(p.ocp_max_nodes, p.t_end_s, p.ocp_dt_s, p.ocp_time_s, 1, n_others, p.ocp_max_iter)
        self._prepared.add(n_others)

    # --- helpers ------------------------------------------------------------------------------
    def _moving(self, keys: tuple[NodeKey, ...], due: list[ObjectNode]) -> list[MovingNode]:
        by_id = {o.target_id: o for o in due}
        assert self._blocks is not None
        out = []
        for kind, ident in keys:
            if kind == "object" and ident in by_id:
                o = by_id[ident]
                out.append(MovingNode(("object", ident), o.position_m, o.velocity_mps, o.t_ideal_s))
            elif kind == "cell":
                out.append(MovingNode(("cell", ident), self._blocks.centres_m[ident], np.zeros(2)))
        return out

    def _moving_objects(self, uav: _Uav, due: list[ObjectNode]) -> list[MovingNode]:
        """The UAV's objects alone (the mPCTSP gave nothing)."""
        return self._moving(tuple(("object", i) for i in uav.order), due)

    @staticmethod
    def _speed(snapshot: WorldSnapshot) -> float:
        return snapshot.uavs[0].speed_mps or snapshot.platform.speed_mps

    def _fail(self, uav: _Uav, stage: str, why: str) -> None:
        if not uav.fallback:
            uav.fallback = f"{stage}: {why}; flying the last good stage's path"
        uav.stages.append(PlanStage(stage, (), (), SolverStats("failed", message=why)))

    def _separation(self, uavs: list[_Uav]) -> float:
        """The smallest distance between two UAVs' planned paths at common times (inf: one)."""
        best = math.inf
        for i, a in enumerate(uavs):
            for b in uavs[i + 1 :]:
                n = min(a.path.shape[0], b.path.shape[0])
                if n:
                    best = min(best, float(np.hypot(*(a.path[:n] - b.path[:n]).T).min()))
        return best

    def _remember(self, snapshot: WorldSnapshot, uavs: list[_Uav]) -> None:
        for uav in uavs:
            self._flown[uav.state.uav_id] = (snapshot.t_s, uav.path.copy())
            self._at[uav.state.uav_id] = uav.state.position.copy()

    def _plan(
        self,
        snapshot: WorldSnapshot,
        uavs: list[_Uav],
        terms: list[tuple[str, float]],
        separation: float,
        routes: RoutePlan | None,
        started: float,
        p_ideal: float,
    ) -> Plan:
        wall = time.perf_counter() - started
        fallback = next((u.fallback for u in uavs if u.fallback), "")
        if not fallback and len(uavs) > 1 and separation < self.params.min_separation_m:
            fallback = (
                f"separation: the planned paths come {separation:.0f} m close "
                f"(least {self.params.min_separation_m:.0f} m)"
            )
        terms.append(("unlocated", float(self._belief.cell_mass.sum()) if self._belief else 0.0))
        if fallback:
            stats = SolverStats("fallback", wall_s=wall, message=fallback)
        else:
            sol = routes.solution if routes is not None else None
            ocp_ok = all(
                any(s.name == "ocp" and s.stats.status == "optimal" for s in u.stages) for u in uavs
            )
            exact = sol is not None and sol.status == "optimal"
            stats = SolverStats(
                "optimal" if exact and ocp_ok else "feasible",
                objective=sol.prize if sol is not None else math.nan,
                wall_s=wall,
                gap=sol.gap if sol is not None else math.nan,
                message=f"mpctsp {sol.status if sol else '-'}, {len(uavs)} UAVs",
            )
        uav_plans = tuple(UavPlan(u.state.uav_id, path=_xy(u.path), order=u.order) for u in uavs)
        stages = tuple(s for u in uavs for s in u.stages)
        return Plan(snapshot.t_s, self.name, self.version, uav_plans, stats, stages, tuple(terms))


def _along(path: np.ndarray, t0: float, step: float, times: np.ndarray) -> np.ndarray:
    """Positions on ``path`` (sampled every ``step`` from ``t0``) at ``times``, its end held."""
    pts = np.asarray(path, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        return np.zeros((times.size, 2))
    s = np.arange(pts.shape[0]) * step + t0
    return np.column_stack([np.interp(times, s, pts[:, 0]), np.interp(times, s, pts[:, 1])])


def _shortfall(xy: np.ndarray, others_xy: np.ndarray | None, separation_m: float) -> float:
    """The summed shortfall (m) of the path ``xy`` (k, 2) from ``separation_m`` off the others
    (j, k, 2) at equal times."""
    if others_xy is None:
        return 0.0
    n = min(xy.shape[0], others_xy.shape[1])
    gap = np.hypot(*(others_xy[:, :n] - xy[None, :n]).transpose(2, 0, 1))
    return float(np.maximum(0.0, separation_m - gap).sum())
