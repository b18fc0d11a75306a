"""``sat``: the chapter 5 search-and-track planner, the pipeline of Fig. 5.4, as a plug-in.

At each replan, for each UAV:

1. **object nodes** (5.6.1, :mod:`planners.sat.nodes`): p_ideal from the map (5.32), t_ideal
   of every track from Theorem 1, the node at estimate + t_ideal velocity;
2. **mpctsp** (5.6.2, :mod:`planners.routing.pctsp.problem`,
   :mod:`planners.routing.pctsp.branch_cut`): the modified prize-collecting TSP over the object
   nodes and the map's cells with d_max of (5.33) (:mod:`planners.sat.budget`), solved exactly by
   branch-and-cut within its time budget, warm-started from this planner's previous cycle. Two or
   more objects: a cycle (5.24); one object: a path from the UAV to it (5.25); none: an open path
   from the UAV (pure search, a choice: d_max = U x ``search_horizon_s``);
3. **traversal** (5.6.3, :mod:`planners.sat.traversal`): the best of the 2 n_cycle traversals by
   (5.26), timed by the intercept (5.27); a path (one object or none) is flown as it is;
4. **trail** (5.6.4, :mod:`planners.sat.trail`): the UAV and the cells (5.7) simulated with
   Dormand-Prince under the heading P-controller (5.28), for the OCP horizon t_end;
5. **ocp** (5.6.5, :mod:`planners.sat.refine`): (5.29) over the nodes the trail used, object
   nodes at their trail positions, mu from (5.34), the area widened by eta, horizon t_end,
   initialised from the trail.

The UAV flies the OCP path sampled every ``path_step_s``; receding horizon (5.6.7): a new plan
every ``dt_sim_s`` (sample-based, the thesis's choice). With ``event_based`` the path ends a
little after the first object visit, so the autopilot's ``plan_exhausted`` event replans at
once; ``dt_sim_s`` is then the longest time between replans.

Every stage is recorded as a :class:`~sat_replay.types.PlanStage`: ``object_nodes`` (nodes =
target ids, path = node positions at t_ideal), ``mpctsp`` (the cycle, or the path from the UAV,
as positions; nodes: an object node by its target id >= 0, a cell node i as -1 - i; the UAV is
not listed), ``traversal`` (meeting points from the UAV, visiting order), ``trail`` (the
simulated path; nodes = the nodes it used), ``ocp`` (the flyable path). ``Plan.terms`` holds
the scalars: p_ideal, t_ideal.<id>, t_visit.<id>, d_max_m, d_tsp_m, slack_s, prize, prize_bound,
mu, ocp_J, trail_mean_p_end and each stage's wall time (wall.<stage>).

When a stage fails or its time budget runs out, the UAV flies the last good stage's path, the
plan's status is ``fallback`` and its message names the stage. An mPCTSP stopped by its time
limit with a cycle is not a fallback: its stats say ``time_limit`` with the proven gap. A stop
request (Ctrl-C, SIGTERM) skips the stages not yet begun, each marked failed "stopped by
SIGINT"; the one running stops at its solver's next iteration.

Theorem 1 needs the Kalman filters' process noise Q and step: they come with the snapshot
(``snapshot.observer``), as do the UAV's speed and turn-rate limit, the FOV radius and the
probability map's k0 and q.

Parameters (:class:`~planners.sat.params.SatParams`): ``dt_sim_s`` replanning period (40 s, Table
5.1), ``event_based``; ``time_budget_s`` the whole replan's budget (3 s), of which the mPCTSP gets
``pctsp_time_s`` (0.5 s; it stops early at the relative gap ``pctsp_rel_gap``, 0: exact); IPOPT
stops after ``ocp_time_s`` (1 s; the NLP is built once, in the constructor, for ``ocp_max_nodes``
nodes and ``ocp_substeps`` RK4 steps per ``ocp_dt_s`` interval); a stage that no longer fits the
budget is skipped (a fallback); ``t_end_s`` and ``eta_m`` of (5.29) (100 s, 150 m); ``p_ideal_cap``
the 0.85 of (5.32); ``lost_probability`` and ``t_ideal_max_s`` (:mod:`planners.sat.nodes`);
``search_horizon_s`` (pure search); ``accept_radius_m`` of the trail (0: the turn radius);
``path_step_s`` the plan's sampling; ``warm_start``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from planners.ocp.dubins_model import PathBounds
from planners.routing.pctsp.branch_cut import solve_prize_cycle
from planners.routing.pctsp.problem import (
    NodeKey,
    PrizeCycle,
    PrizeCycleProblem,
    cycle_problem,
    map_warm_start,
    ordered_keys,
    path_problem,
)
from planners.sat.budget import Budget, distance_limit, moving_nodes
from planners.sat.factory import SAT_V1
from planners.sat.nodes import (
    CellNodes,
    ObjectNode,
    cell_nodes,
    ideal_probability,
    object_nodes,
    place_in_area,
)
from planners.sat.params import SatParams
from planners.sat.refine import Refined, RefineProblem, attraction_weight, prepare, refine
from planners.sat.trail import CellModel, Trail, simulate_trail
from planners.sat.traversal import MovingNode, Traversal, best_traversal, path_traversal
from sat_replay import stop
from sat_replay.observers.probability_map import GridGeometry, default_probability
from sat_replay.types import (
    Plan,
    PlanStage,
    SolverStats,
    UavPlan,
    UavState,
    WorldSnapshot,
)

Vec = tuple[float, float]


class StageFailed(Exception):
    """A pipeline stage could not produce its output (the message says why)."""


@dataclass
class _Run:
    """What one replan collects: stages, terms, the last good path, the first fallback."""

    stages: list[PlanStage] = field(default_factory=list)
    terms: list[tuple[str, float]] = field(default_factory=list)
    path: list[Vec] = field(default_factory=list)
    order: tuple[int, ...] = ()
    fallback: str = ""
    current: str = "object_nodes"

    def fail(self, stage: str, why: str) -> None:
        if not self.fallback:
            self.fallback = f"{stage}: {why}; flying the last good stage's path"
        self.stages.append(PlanStage(stage, (), (), SolverStats("failed", message=why)))


def _stopped(run: _Run, stage: str) -> bool:
    """Make ``stage`` the current one, or skip it and the rest on a stop request (Ctrl-C,
    SIGTERM: :mod:`sat_replay.stop`): the mission ends, and its loop flies the fallback."""
    run.current = stage
    if not stop.requested():
        return False
    run.fail(stage, f"stopped by {stop.signal_name()}")
    return True


def _encode(key: NodeKey) -> int:
    """Stage node ids: an object by its target id, a cell i as -1 - i."""
    kind, ident = key
    return ident if kind == "object" else -1 - ident


def _xy(points: np.ndarray) -> tuple[Vec, ...]:
    return tuple((float(x), float(y)) for x, y in np.asarray(points).reshape(-1, 2))


class SatPlanner:
    name = SAT_V1.name
    version = SAT_V1.version
    description = SAT_V1.description
    oracle = SAT_V1.oracle
    Params: ClassVar[type[SatParams]] = SatParams

    def __init__(self, params: SatParams, rng: np.random.Generator) -> None:
        self.params = params
        self.replan_period_s = params.dt_sim_s
        self.replan_on: frozenset[str] = frozenset()  # plan_exhausted always replans
        self._previous: dict[int, list[NodeKey]] = {}
        prepare(  # the OCP's NLP is built once, here, not in the first replan's budget
            params.ocp_max_nodes,
            params.t_end_s,
            params.ocp_dt_s,
            params.ocp_time_s,
            params.ocp_substeps,
        )

    # --- the pipeline -------------------------------------------------------------------------
    def plan(self, snapshot: WorldSnapshot) -> Plan:
        started = time.perf_counter()
        deadline = started + self.params.time_budget_s
        runs = [self._plan_uav(snapshot, uav, deadline) for uav in snapshot.uavs]
        uav_plans = tuple(
            UavPlan(uav.uav_id, path=tuple(run.path), order=run.order)
            for uav, run in zip(snapshot.uavs, runs, strict=True)
        )
        wall = time.perf_counter() - started
        first = runs[0] if runs else _Run()
        fallback = next((r.fallback for r in runs if r.fallback), "")
        stats = self._summary(first, fallback, wall)
        stages = tuple(s for r in runs for s in r.stages)
        terms = tuple(t for r in runs for t in r.terms)
        return Plan(snapshot.t_s, self.name, self.version, uav_plans, stats, stages, terms)

    def _summary(self, run: _Run, fallback: str, wall: float) -> SolverStats:
        if fallback:
            return SolverStats("fallback", wall_s=wall, message=fallback)
        by_name = {s.name: s.stats for s in run.stages}
        pctsp = by_name.get("mpctsp")
        ocp = by_name.get("ocp")
        exact = pctsp is not None and pctsp.status == "optimal"
        status = "optimal" if exact and ocp is not None and ocp.status == "optimal" else "feasible"
        return SolverStats(
            status,
            objective=ocp.objective if ocp is not None else math.nan,
            wall_s=wall,
            gap=pctsp.gap if pctsp is not None else math.nan,
            message=f"mpctsp {pctsp.status if pctsp else '-'}, ocp {ocp.status if ocp else '-'}",
        )

    def _plan_uav(self, snapshot: WorldSnapshot, uav: UavState, deadline: float) -> _Run:
        run = _Run(path=[(uav.x_m, uav.y_m)])
        try:
            self._pipeline(snapshot, uav, deadline, run)
        except Exception as exc:  # a stage's bug must not end the mission: docs/architecture.md
            run.fail(run.current, f"unexpected {type(exc).__name__}: {exc}")
        return run

    def _pipeline(self, snapshot: WorldSnapshot, uav: UavState, deadline: float, run: _Run) -> _Run:
        objects, cells = self._object_nodes(snapshot, uav, run)
        if _stopped(run, "mpctsp"):
            return run
        solution = self._mpctsp(snapshot, uav, objects, cells, run, deadline)
        if solution is None or _stopped(run, "traversal"):
            return run
        problem, cycle = solution
        traversal, seq = self._traversal(snapshot, uav, objects, cells, problem, cycle, run)
        if traversal is None or _stopped(run, "trail"):
            return run
        trail = self._trail(snapshot, uav, seq, traversal, cells, run, deadline)
        if trail is None or _stopped(run, "ocp"):
            return run
        self._ocp(snapshot, uav, seq, traversal, trail, cells, run, deadline)
        if self.params.event_based:
            run.path = _cut_after_first_object(run.path, seq, trail, self.params.path_step_s)
        return run

    # --- 1. object nodes ------------------------------------------------------------------------
    def _object_nodes(
        self, snapshot: WorldSnapshot, uav: UavState, run: _Run
    ) -> tuple[list[ObjectNode], CellNodes | None]:
        t0 = time.perf_counter()
        cells = cell_nodes(snapshot.grid) if snapshot.grid is not None else None
        prizes = cells.prizes if cells is not None else np.zeros(0)
        p_ideal = ideal_probability(prizes, self.params.p_ideal_cap)  # (5.32)
        objects = object_nodes(
            snapshot.tracks,
            snapshot.observer.q_matrix,
            snapshot.observer.dt_s,
            snapshot.sensor.fov_radius_m,
            p_ideal,
            snapshot.area,
            lost_probability=self.params.lost_probability,
            t_ideal_max_s=self.params.t_ideal_max_s,
        )
        wall = time.perf_counter() - t0
        run.stages.append(
            PlanStage(
                "object_nodes",
                _xy(np.array([o.ideal_m for o in objects])) if objects else (),
                tuple(o.target_id for o in objects),
                SolverStats("optimal", objective=p_ideal, wall_s=wall),
            )
        )
        run.terms += [("p_ideal", p_ideal)] + [
            (f"t_ideal.{o.target_id}", o.t_ideal_s) for o in objects
        ]
        run.terms.append(("wall.object_nodes", wall))
        if objects:
            run.path = [(uav.x_m, uav.y_m), *_xy(np.array([o.ideal_m for o in objects]))]
            run.order = tuple(o.target_id for o in objects)
        elif cells is not None and cells.n:
            best = int(np.argmax(cells.prizes))
            run.path = [(uav.x_m, uav.y_m), *_xy(cells.centres_m[best])]
        return objects, cells

    # --- 2. mPCTSP ------------------------------------------------------------------------------
    def _mpctsp(
        self,
        snapshot: WorldSnapshot,
        uav: UavState,
        objects: list[ObjectNode],
        cells: CellNodes | None,
        run: _Run,
        deadline: float,
    ) -> tuple[PrizeCycleProblem, PrizeCycle] | None:
        t0 = time.perf_counter()
        speed = uav.speed_mps or snapshot.platform.speed_mps
        eta = self.params.eta_m
        reserve = self.params.ocp_time_s + 0.3
        limit = min(self.params.pctsp_time_s, deadline - t0 - reserve)
        try:
            if limit <= 0.05:
                raise StageFailed("no time left in the planner's budget")
            budget = distance_limit(
                uav.pose,
                objects,
                speed,
                self.params.search_horizon_s,
                snapshot.area,
                eta,
            )
            problem = self._problem(uav, objects, cells, budget)
            warm = None
            if self.params.warm_start and uav.uav_id in self._previous:
                warm = map_warm_start(problem, self._previous[uav.uav_id])
            solution = solve_prize_cycle(problem, limit, warm, rel_gap=self.params.pctsp_rel_gap)
            if not solution.cycle:
                raise StageFailed(f"no cycle found ({solution.status})")
        except (StageFailed, ValueError, RuntimeError) as exc:
            run.fail("mpctsp", str(exc))
            return None
        wall = time.perf_counter() - t0
        keys = ordered_keys(problem, solution.cycle)
        self._previous[uav.uav_id] = keys
        positions = [self._key_xy(k, uav, objects, cells) for k in keys]
        if problem.keys[0] != ("uav", 0) and keys:
            positions.append(positions[0])  # close the drawn cycle
        run.stages.append(
            PlanStage(
                "mpctsp",
                _xy(np.array(positions)),
                tuple(_encode(k) for k in keys if k[0] != "uav"),
                SolverStats(
                    solution.status,
                    objective=solution.prize,
                    wall_s=wall,
                    iterations=solution.nodes,
                    gap=solution.gap,
                    message=(
                        f"{len(keys)} nodes, length {solution.length_m:.0f} m of "
                        f"{problem.budget_m:.0f} m; {solution.cuts} cuts, "
                        f"{solution.lp_solves} LP solves"
                    ),
                ),
            )
        )
        run.terms += [
            ("d_max_m", budget.d_max_m),
            ("d_tsp_m", budget.d_tsp_m),
            ("slack_s", budget.slack_s),
            ("prize", solution.prize),
            ("prize_bound", solution.bound),
            ("wall.mpctsp", wall),
        ]
        run.path = [(uav.x_m, uav.y_m), *_xy(np.array(positions))]
        return problem, solution

    def _problem(
        self,
        uav: UavState,
        objects: list[ObjectNode],
        cells: CellNodes | None,
        budget: Budget,
    ) -> PrizeCycleProblem:
        cell_xy = cells.centres_m if cells is not None else np.zeros((0, 2))
        prizes = cells.prizes if cells is not None else np.zeros(0)
        if len(objects) >= 2:
            xy = np.array([o.ideal_m for o in objects])
            return cycle_problem(
                xy, [o.target_id for o in objects], cell_xy, prizes, budget.d_max_m
            )
        end = objects[0].ideal_m if objects else None
        end_id = objects[0].target_id if objects else -1
        return path_problem(uav.position, cell_xy, prizes, budget.d_max_m, end, end_id)

    @staticmethod
    def _key_xy(
        key: NodeKey, uav: UavState, objects: list[ObjectNode], cells: CellNodes | None
    ) -> np.ndarray:
        kind, ident = key
        if kind == "object":
            return next(o.ideal_m for o in objects if o.target_id == ident)
        if kind == "cell" and cells is not None:
            return cells.centres_m[ident]
        return uav.position

    # --- 3. traversal ---------------------------------------------------------------------------
    def _traversal(
        self,
        snapshot: WorldSnapshot,
        uav: UavState,
        objects: list[ObjectNode],
        cells: CellNodes | None,
        problem: PrizeCycleProblem,
        solution: PrizeCycle,
        run: _Run,
    ) -> tuple[Traversal | None, list[MovingNode]]:
        t0 = time.perf_counter()
        speed = uav.speed_mps or snapshot.platform.speed_mps
        keys = [k for k in ordered_keys(problem, solution.cycle) if k[0] != "uav"]
        by_id = {m.key: m for m in moving_nodes(objects)}
        seq: list[MovingNode] = []
        for key in keys:
            if key[0] == "object":
                seq.append(by_id[key])
            elif cells is not None:
                xy = cells.centres_m[key[1]]
                seq.append(MovingNode(key, xy, np.zeros(2)))
        try:
            if not seq:
                raise StageFailed("the mPCTSP answer has no node to visit")
            eta = self.params.eta_m
            if problem.keys[0] == ("uav", 0):  # a path (5.25): no traversal optimisation
                trav = path_traversal(uav.pose, seq, speed, snapshot.area, eta)
                how = "path from the UAV (one object or none): flown as found"
            else:
                trav = best_traversal(uav.pose, seq, speed, snapshot.area, eta)
                how = f"best of {2 * len(seq)} traversals, start {trav.start}, " + (
                    "forward" if trav.forward else "backward"
                )
        except (StageFailed, ValueError) as exc:
            run.fail("traversal", str(exc))
            return None, seq
        ordered = [seq[i] for i in trav.order]
        wall = time.perf_counter() - t0
        c1, c2, c3 = trav.costs
        run.stages.append(
            PlanStage(
                "traversal",
                _xy(np.vstack([uav.position, trav.points_m])),
                tuple(_encode(m.key) for m in ordered),
                SolverStats(
                    "optimal",
                    objective=c3,
                    wall_s=wall,
                    iterations=2 * len(seq),
                    message=f"c1 {c1:.4g}, c2 {c2:.4g}, c3 {c3:.4g} s^2; {how}",
                ),
            )
        )
        run.order = tuple(m.key[1] for m in ordered if m.is_object)
        run.terms += [
            (f"t_visit.{m.key[1]}", float(t))
            for m, t in zip(ordered, trav.times_s, strict=True)
            if m.is_object
        ]
        run.terms.append(("wall.traversal", wall))
        run.path = list(_xy(np.vstack([uav.position, trav.points_m])))
        return trav, ordered

    # --- 4. trail -------------------------------------------------------------------------------
    def _trail(
        self,
        snapshot: WorldSnapshot,
        uav: UavState,
        seq: list[MovingNode],
        trav: Traversal,
        cells: CellNodes | None,
        run: _Run,
        deadline: float,
    ) -> Trail | None:
        t0 = time.perf_counter()
        speed = uav.speed_mps or snapshot.platform.speed_mps
        u_max = snapshot.platform.max_turn_rate_rps  # u_lim of (5.29c)
        radius = speed / u_max
        accept = self.params.accept_radius_m or radius
        model, p_cells = self._cell_model(snapshot, cells)
        try:
            if deadline - t0 <= 0.1:
                raise StageFailed("no time left in the planner's budget")
            trail = simulate_trail(
                np.array(uav.pose),
                trav.points_m,
                speed,
                u_max,
                self.params.t_end_s,
                accept_m=accept,
                pass_m=2.0 * radius,
                cells=model,
                p_cells0=p_cells,
            )
        except (StageFailed, RuntimeError, ValueError) as exc:
            run.fail("trail", str(exc))
            return None
        wall = time.perf_counter() - t0
        mean_p = float(np.mean(trail.p_end)) if trail.p_end is not None else math.nan
        run.stages.append(
            PlanStage(
                "trail",
                _xy(trail.path_xy),
                tuple(_encode(seq[i].key) for i in trail.used),
                SolverStats(
                    "optimal",
                    objective=mean_p,
                    wall_s=wall,
                    iterations=trail.rhs_evaluations,
                    message=f"{len(trail.visits)} of {len(seq)} nodes reached in "
                    f"{self.params.t_end_s:.0f} s (RK45)",
                ),
            )
        )
        run.terms += [("trail_mean_p_end", mean_p), ("wall.trail", wall)]
        run.path = list(_xy(trail.path_xy[:: max(1, round(self.params.path_step_s))]))
        return trail

    def _cell_model(
        self, snapshot: WorldSnapshot, cells: CellNodes | None
    ) -> tuple[CellModel | None, np.ndarray | None]:
        grid = snapshot.grid
        if grid is None or cells is None:
            return None, None
        geometry = GridGeometry.for_area(snapshot.area, grid.cell_size_m)
        if geometry.n_cell != cells.n:
            return None, None
        observer = snapshot.observer
        p0 = default_probability(geometry.n_cell, max(0, observer.n_objects - len(snapshot.tracks)))
        return CellModel(
            geometry, p0, observer.k0_per_m2, observer.map_q_per_s
        ), cells.prizes.copy()

    # --- 5. OCP ---------------------------------------------------------------------------------
    def _ocp(
        self,
        snapshot: WorldSnapshot,
        uav: UavState,
        seq: list[MovingNode],
        trav: Traversal,
        trail: Trail,
        cells: CellNodes | None,
        run: _Run,
        deadline: float,
    ) -> Refined | None:
        t0 = time.perf_counter()
        speed = uav.speed_mps or snapshot.platform.speed_mps
        u_max = snapshot.platform.max_turn_rate_rps  # u_lim of (5.29c)
        horizon = self.params.t_end_s
        dt = self.params.ocp_dt_s
        n_cell = cells.n if cells is not None else max(1, len(seq))
        mu = attraction_weight(n_cell)  # (5.34)
        nodes = self._ocp_nodes(snapshot, seq, trav, trail)[: self.params.ocp_max_nodes]
        bounds = PathBounds.from_area(snapshot.area, u_max, self.params.eta_m)
        problem = RefineProblem(
            np.array(uav.pose),
            nodes,
            bounds,
            speed,
            snapshot.observer.k0_per_m2,
            mu,
            horizon,
            dt,
        )
        grid = np.arange(problem.n_intervals + 1) * problem.h_s
        guess_z = trail.z_at(grid)
        guess_u = np.clip(np.diff(guess_z[:, 2]) / problem.h_s, -u_max, u_max)
        slots = self.params.ocp_max_nodes
        try:
            if deadline - t0 < 0.5 * self.params.ocp_time_s:
                raise StageFailed("no time left in the planner's budget")
            result = refine(
                problem,
                guess_z,
                guess_u,
                self.params.ocp_time_s,
                substeps=self.params.ocp_substeps,
                n_slots=slots,
            )
            if result.status in ("infeasible", "failed"):
                raise StageFailed(f"IPOPT: {result.message}")
            if result.status == "time_limit" and result.merit > result.guess_merit:
                raise StageFailed(
                    f"IPOPT stopped ({result.message}) worse than the trail it started from"
                )
            step = self.params.path_step_s
            path = result.path_xy(step)
        except (StageFailed, RuntimeError) as exc:
            run.fail("ocp", str(exc))
            return None
        wall = time.perf_counter() - t0
        run.stages.append(
            PlanStage(
                "ocp",
                _xy(path),
                tuple(_encode(seq[i].key) for i in trail.used[: nodes.shape[0]]),
                SolverStats(
                    result.status,
                    objective=result.objective,
                    wall_s=wall,
                    iterations=result.iterations,
                    message=f"{nodes.shape[0]} nodes, mu {mu:.4g}; {result.message}"
                    + (
                        f"; leaves the box by {result.outside_m:.0f} m (from the start state)"
                        if result.outside_m > 1.0
                        else ""
                    ),
                ),
            )
        )
        run.terms += [("mu", mu), ("ocp_J", result.objective), ("wall.ocp", wall)]
        run.path = list(_xy(path))
        return result

    @staticmethod
    def _ocp_nodes(
        snapshot: WorldSnapshot, seq: list[MovingNode], trav: Traversal, trail: Trail
    ) -> np.ndarray:
        """The trail's nodes; an object node visited by the trail sits where its estimate is at
        the trail's visit time (5.6.5), else at its traversal meeting point."""
        visit_time = dict(trail.visits)
        out = []
        for i in trail.used:
            node = seq[i]
            if node.is_object and i in visit_time:
                out.append(place_in_area(node.s0_m + visit_time[i] * node.v_mps, snapshot.area))
            else:
                out.append(trav.points_m[i])
        return np.array(out).reshape(-1, 2)


def _cut_after_first_object(
    path: list[Vec], seq: list[MovingNode], trail: Trail, step_s: float
) -> list[Vec]:
    """Event-based replanning: the path up to a little after the trail's first object visit."""
    first = next((t for i, t in trail.visits if seq[i].is_object), None)
    if first is None:
        return path
    keep = max(2, math.ceil((first + 2.0 * step_s) / step_s) + 1)
    return path[:keep]
