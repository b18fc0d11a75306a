"""``ny-alesund``: the field trial of 3.7.2 in simulation (Table 3.3).

Four simulated (stationary) icebergs with random initial uncertainty (Table 3.3's values), a fifth
added 100 s after the start with uncertainty 0 (text of 3.7.2; docs/thesis-notes.md); each
uncertainty sigma = tr(P_pos) (3.11) grows 1 m^2/s; the UAV loiters 30 s at each visit and the
planner replans at each loiter (event-based).

Choices: the growth of 1 m^2/s is produced by the Kalman bank itself with a filter process
noise of 0.5 m^2/s on each position axis and none on velocity, so visits (detections while
loitering) shrink sigma as the observers say, rather than by resetting a counter. The UAV start
(0, 0, 0) and the FOV (150 m, as Table 3.2) are not given for the trial and are ours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sat_replay.mission.world import KnownTrack, LateTarget, UavStart, World
from sat_replay.models.uav import turn_rate_limit
from sat_replay.params import param
from sat_replay.scenarios import fields
from sat_replay.scenarios.base import Scenario
from sat_replay.types import Area, GeoOrigin

# Table 3.3: iceberg coordinates (m) and initial uncertainty (m^2).
ICEBERGS = ((730.0, 31.0, 1.0), (628.0, -16.0, 5.0), (3104.0, 69.0, 8.0), (2284.0, 89.0, 2.0))
FIFTH_ICEBERG = (2138.0, 59.0, 0.0)
Q_FILTER = np.diag([0.5, 0.5, 0.0, 0.0])  # tr(P_pos) grows 1 m^2/s
R = 5.0 * np.eye(2)


@dataclass(frozen=True)
class NyAlesundScenarioParams(fields.PerceptionParams):
    owner = "scenario 'ny-alesund'"

    speed_mps: float = fields.speed_mps(22.0)
    turn_radius_m: float = fields.turn_radius_m(105.0)
    fov_radius_m: float = fields.fov_radius_m(150.0)
    loiter_s: float = param(
        30.0,
        "suggested time the UAV circles each visited iceberg (3.7.2)",
        "s",
        min=0.0,
        max=3600.0,
    )
    fifth_at_s: float = param(
        100.0, "when the fifth iceberg is added (3.7.2)", "s", min=0.0, max=fields.MAX_DURATION_S
    )
    dt_s: float = fields.dt_s(0.1)
    sensor_period_s: float = fields.sensor_period_s(0.5)
    duration_s: float = fields.duration_s(1200.0)
    estimate_rate_hz: float = fields.estimate_rate_hz(1.0)
    latitude_deg: float = fields.latitude_deg(78.9235)
    longitude_deg: float = fields.longitude_deg(11.9090)

    def validate(self) -> None:
        super().validate()
        fields.check_time_steps(
            self, self.dt_s, self.sensor_period_s, self.duration_s, self.estimate_rate_hz
        )


def _covariance(sigma_m2: float) -> np.ndarray:
    return np.diag([sigma_m2 / 2, sigma_m2 / 2, 0.0, 0.0])


def build(params: NyAlesundScenarioParams, rng: np.random.Generator) -> World:
    p = params
    states = np.array([[x, y, 0.0, 0.0] for x, y, _ in ICEBERGS])
    known = tuple(
        KnownTrack(i, states[i].copy(), _covariance(sigma))
        for i, (_, _, sigma) in enumerate(ICEBERGS)
    )
    fx, fy, fsigma = FIFTH_ICEBERG
    late = (LateTarget(p.fifth_at_s, 4, np.array([fx, fy, 0.0, 0.0]), _covariance(fsigma)),)
    return World(
        area=Area(0.0, -600.0, 3300.0, 600.0, wrap=False),
        origin=GeoOrigin(p.latitude_deg, p.longitude_deg, 0.0),
        dt_s=p.dt_s,
        duration_s=p.duration_s,
        uavs=(UavStart(0.0, 0.0, 0.0),),
        speed_mps=p.speed_mps,
        max_turn_rate_rps=turn_rate_limit(p.speed_mps, p.turn_radius_m),
        fov_radius_m=p.fov_radius_m,
        sensor_period_s=p.sensor_period_s,
        r=R,
        q_truth=np.zeros((4, 4)),
        **fields.perception(p, Q_FILTER),
        v_range_mps=(0.0, 0.0),
        target_ids=tuple(range(len(ICEBERGS))),
        target_states=states,
        known_tracks=known,
        late_targets=late,
        use_probability_map=False,
        estimate_rate_hz=p.estimate_rate_hz,
        loiter_radius_m=1.2 * p.turn_radius_m,
        planner_params={"loiter_s": p.loiter_s, "event_based": True},
    )


SCENARIO = Scenario(
    name="ny-alesund",
    description="Ny-Ålesund trial (3.7.2, Table 3.3): 1 UAV, 4+1 simulated icebergs, 30 s loiters",
    params_type=NyAlesundScenarioParams,
    build=build,
    default_planner="visitation",
)
