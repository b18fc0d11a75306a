"""The simulated mission source: truth targets, Dubins UAVs under a LOS autopilot, FOV sensors.

Each named random stream (target noise, sensor noise) has its own generator seeded from the
mission seed, and every step draws the same amount from each whatever the UAVs do, so the same
seed gives the same world under any planner (closed-loop replay relies on this).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sat_replay.mission.source import AutopilotEvent, StepData
from sat_replay.mission.world import World, rng_stream
from sat_replay.models.sensor import FovSensor
from sat_replay.models.target import NcvTargets, truth_of
from sat_replay.models.uav import DubinsUav
from sat_replay.sim.autopilot import LosAutopilot
from sat_replay.types import DetectionSet, Plan, TruthSet


class SimulatedSource:
    """Steps the world by ``world.dt_s``; ``actuate`` hands a plan to the autopilots."""

    has_truth = True

    def __init__(self, world: World, seed: int) -> None:
        self.world = world
        self.area = world.area
        self.targets = NcvTargets(list(world.target_ids), world.target_states, world.q_truth)
        self.uavs = [
            DubinsUav(i, u.x_m, u.y_m, u.heading_rad, world.speed_mps, world.max_turn_rate_rps)
            for i, u in enumerate(world.uavs)
        ]
        r_min = world.speed_mps / world.max_turn_rate_rps
        self.autopilots = [
            LosAutopilot(
                i,
                lookahead_m=1.5 * r_min,
                acceptance_m=0.5 * r_min,
                loiter_radius_m=world.loiter_radius_m,
                speed_mps=world.speed_mps,
            )
            for i in range(len(self.uavs))
        ]
        self.sensor = FovSensor(world.fov_radius_m, world.r, world.area, world.sensor_errors)
        self._target_rng = rng_stream(seed, "target_noise")
        self._sensor_rng = rng_stream(seed, "sensor_noise")
        self._ideal = world.sensor_errors.ideal
        self._error_rngs = (
            self._sensor_rng,
            rng_stream(seed, "detection"),
            rng_stream(seed, "clutter"),
        )
        self._sensor_every = max(1, round(world.sensor_period_s / world.dt_s))
        self._pending = sorted(world.late_targets, key=lambda lt: lt.t_s)
        self._step = 0

    def initial(self) -> StepData:
        return StepData(0.0, tuple(u.state(0.0) for u in self.uavs), truth_at=self._truth_now())

    def _truth_now(self) -> Callable[[], TruthSet]:
        """The truth of this step, built when asked (the targets move on at the next step)."""
        # Neither list nor array is changed in place later (NcvTargets replaces both).
        t_s, ids, states = self._step * self.world.dt_s, self.targets.ids, self.targets.states
        return lambda: TruthSet(t_s, truth_of(ids, states))

    def step(self) -> StepData:
        world = self.world
        self._step += 1
        t_s = self._step * world.dt_s
        events: list[AutopilotEvent] = []
        for uav, pilot in zip(self.uavs, self.autopilots, strict=True):
            u, ev = pilot.command(t_s, uav.x_m, uav.y_m, uav.heading_rad)
            events.extend(ev)
            uav.step(world.dt_s, u)
        self.targets.step(world.dt_s, self._target_rng, world.area)
        new = []
        while self._pending and self._pending[0].t_s <= t_s + 1e-9:
            late = self._pending.pop(0)
            self.targets.add(late.target_id, late.state)
            new.append(late)
        scans: tuple[DetectionSet, ...] = ()
        truth_scans_at = None
        if self._step % self._sensor_every == 0:
            if self._ideal:
                scans = self._ideal_scans(t_s)
            else:
                scans, truth_scans_at = self._scans(t_s)
        return StepData(
            t_s,
            tuple(u.state(t_s) for u in self.uavs),
            scans,
            self._truth_now(),
            events,
            tuple(new),
            truth_scans_at=truth_scans_at,
        )

    def _ideal_scans(self, t_s: float) -> tuple[DetectionSet, ...]:
        """The thesis's sensor (5.2)-(5.3)."""
        xy = self.targets.states[:, :2]
        return tuple(
            DetectionSet(
                t_s,
                uav.uav_id,
                self.sensor.measure(
                    np.array([uav.x_m, uav.y_m]), self.targets.ids, xy, self._sensor_rng
                ),
            )
            for uav in self.uavs
        )

    def _scans(
        self, t_s: float
    ) -> tuple[tuple[DetectionSet, ...], Callable[[], tuple[DetectionSet, ...]]]:
        """The sensor with errors: what the observers get, and the detections' origins (built
        when asked: only the sinks read them)."""
        xy = self.targets.states[:, :2]
        scans = [
            (
                uav.uav_id,
                self.sensor.scan(
                    np.array([uav.x_m, uav.y_m]), self.targets.ids, xy, self._error_rngs
                ),
            )
            for uav in self.uavs
        ]
        observed = tuple(DetectionSet(t_s, uav_id, scan.observed) for uav_id, scan in scans)
        return observed, lambda: tuple(
            DetectionSet(t_s, uav_id, scan.origins) for uav_id, scan in scans
        )

    def actuate(self, plan: Plan) -> None:
        for uav, pilot in zip(self.uavs, self.autopilots, strict=True):
            uav_plan = plan.for_uav(uav.uav_id)
            if uav_plan is not None:
                pilot.set_plan(uav_plan, uav.x_m, uav.y_m)

    def idle_uavs(self) -> list[int]:
        return [p.uav_id for p in self.autopilots if p.idle]
