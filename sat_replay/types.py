"""Domain types: what flows through the mission loop.

Frozen dataclasses holding plain Python values (floats, ints, tuples), so that equality is exact
and a value read back from a log compares equal to the value written. Arrays are exposed as
numpy views through properties where algorithms need them. Conversions to and from the on-disk
protobuf messages live in :mod:`sat_replay.log.encode` and :mod:`sat_replay.log.decode`, not
here.

Conventions: local planar frame in metres (x east, y north), headings in radians from the x axis,
times in seconds of mission time (``t_s``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy is imported by the methods that use it: reading a log needs none
    import numpy as np

Vec2 = tuple[float, float]

NO_TARGET = -1
"""The target id of a detection without identity (an unlabelled sensor, or a false alarm), and
the origin of a false alarm on the truth side."""


ASSOCIATIONS = ("gnn", "jpda")
"""Data association of unlabelled detections: global nearest neighbour or joint probabilistic
(:mod:`sat_replay.observers.association`)."""


@dataclass(frozen=True)
class UavState:
    """A UAV's kinematic state (1.2): position, heading, speed and commanded turn rate."""

    uav_id: int
    t_s: float
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    turn_rate_rps: float = 0.0

    @property
    def position(self) -> np.ndarray:
        import numpy as np

        return np.array([self.x_m, self.y_m])

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self.x_m, self.y_m, self.heading_rad)


@dataclass(frozen=True)
class Detection:
    """One measured target position (5.2), with the target's unique identity (5.3), or
    ``NO_TARGET`` when the sensor gives none (then the observers associate it)."""

    target_id: int
    x_m: float
    y_m: float


def new_detection(target_id: int, x_m: float, y_m: float) -> Detection:
    """``Detection(target_id, x_m, y_m)`` in half the time, for the hot paths that build
    thousands a second (the sensor, the log reader): the instance __dict__ is filled
    directly instead of by the frozen __init__'s one object.__setattr__ per field. The same
    object (class, fields, equality, hash); sat_replay/log/decode.py checks at import that
    Detection still has exactly these fields and no __post_init__ or __slots__."""
    obj = object.__new__(Detection)
    obj.__dict__.update(target_id=target_id, x_m=x_m, y_m=y_m)
    return obj


@dataclass(frozen=True)
class DetectionSet:
    """All detections of one sensor scan of one UAV (possibly empty)."""

    t_s: float
    uav_id: int
    detections: tuple[Detection, ...] = ()


@dataclass(frozen=True)
class TargetTruth:
    """True state of a target (simulation only): position and velocity."""

    target_id: int
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float


@dataclass(frozen=True)
class TruthSet:
    t_s: float
    targets: tuple[TargetTruth, ...] = ()


@dataclass(frozen=True)
class TrackEstimate:
    """A Kalman track (5.4)-(5.5): state mean (x, y, vx, vy), its 4x4 covariance, its age.

    ``covariance`` is the 4x4 matrix flattened row-major (16 floats); ``age_s`` is the time since
    the track's last measurement update.
    """

    target_id: int
    mean: tuple[float, float, float, float]
    covariance: tuple[float, ...]
    age_s: float = 0.0

    def __post_init__(self) -> None:
        if len(self.mean) != 4 or len(self.covariance) != 16:
            raise ValueError(
                f"track {self.target_id}: mean needs 4 values and covariance 16, "
                f"got {len(self.mean)} and {len(self.covariance)}"
            )

    @property
    def mean_array(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.mean, dtype=float)

    @property
    def covariance_matrix(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.covariance, dtype=float).reshape(4, 4)

    @property
    def position(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.mean[:2], dtype=float)

    @property
    def velocity(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.mean[2:], dtype=float)

    @property
    def position_uncertainty_m2(self) -> float:
        """sigma = tr(P_pos), the trace of the 2x2 position block (3.11)."""
        return float(self.covariance[0] + self.covariance[5])


@dataclass(frozen=True)
class TrackSet:
    """The confirmed tracks (what planners and scores see) and, with unlabelled detections or
    false alarms, the tentative ones (started, not yet confirmed by their M-of-N rule)."""

    t_s: float
    tracks: tuple[TrackEstimate, ...] = ()
    tentative: tuple[TrackEstimate, ...] = ()


@dataclass(frozen=True)
class NvpWindow:
    """A track's necessary visitation period (Theorem 1) evaluated at ``TrackSet`` time.

    ``nvp_s`` is the time left, from ``t_s``, until the track's visitation deadline
    ``deadline_s = t_s + nvp_s``, for the probability ``probability``.
    """

    target_id: int
    nvp_s: float
    deadline_s: float
    probability: float


@dataclass(frozen=True)
class NvpSet:
    t_s: float
    windows: tuple[NvpWindow, ...] = ()


@dataclass(frozen=True)
class ProbabilityGrid:
    """The probability map (5.6)-(5.7): p_i of finding an unknown object in cell i.

    Cells are squares of side ``cell_size_m`` with the lower-left corner of cell (0, 0) at
    ``(origin_x_m, origin_y_m)``; ``values`` is row-major over shape ``(ny, nx)``, that is
    cell (ix, iy) is ``values[iy * nx + ix]``.
    """

    t_s: float
    origin_x_m: float
    origin_y_m: float
    cell_size_m: float
    nx: int
    ny: int
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.nx <= 0 or self.ny <= 0 or len(self.values) != self.nx * self.ny:
            raise ValueError(
                f"grid of shape ({self.ny}, {self.nx}) needs {self.nx * self.ny} values, "
                f"got {len(self.values)}"
            )

    @property
    def array(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.values, dtype=float).reshape(self.ny, self.nx)

    def cell_centres(self) -> np.ndarray:
        """(nx*ny, 2) cell centres in the order of ``values``."""
        import numpy as np

        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        x = self.origin_x_m + (ix.ravel() + 0.5) * self.cell_size_m
        y = self.origin_y_m + (iy.ravel() + 0.5) * self.cell_size_m
        return np.column_stack([x, y])


@dataclass(frozen=True)
class Waypoint:
    """A point for the autopilot; ``loiter_s`` > 0 circles it that long, ``target_id`` >= 0
    names the target the waypoint visits."""

    x_m: float
    y_m: float
    loiter_s: float = 0.0
    target_id: int = -1


@dataclass(frozen=True)
class SolverStats:
    """What a solver reported. ``status`` is one of: optimal, feasible, time_limit, infeasible,
    failed, fallback, heuristic. ``gap`` is the proven relative optimality gap (nan if none)."""

    status: str
    objective: float = math.nan
    wall_s: float = 0.0
    iterations: int = 0
    gap: float = math.nan
    message: str = ""

    def __eq__(self, other: object) -> bool:  # nan-aware, so read-back values compare equal
        if not isinstance(other, SolverStats):
            return NotImplemented
        return (
            self.status == other.status
            and _same_float(self.objective, other.objective)
            and _same_float(self.wall_s, other.wall_s)
            and self.iterations == other.iterations
            and _same_float(self.gap, other.gap)
            and self.message == other.message
        )

    def __hash__(self) -> int:
        return hash((self.status, self.iterations, self.message))


def _same_float(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


@dataclass(frozen=True)
class UavPlan:
    """What one UAV is to fly: waypoints, and/or a sampled path; the visitation order (target
    ids, in visiting order)."""

    uav_id: int
    waypoints: tuple[Waypoint, ...] = ()
    path: tuple[Vec2, ...] = ()
    order: tuple[int, ...] = ()


@dataclass(frozen=True)
class PlanStage:
    """One stage of a planner pipeline (e.g. mpctsp, traversal, trail, ocp): its path or node
    sequence and its solver statistics, so a replay can show and compare stages."""

    name: str
    path: tuple[Vec2, ...] = ()
    nodes: tuple[int, ...] = ()
    stats: SolverStats = field(default_factory=lambda: SolverStats("heuristic"))


@dataclass(frozen=True)
class Plan:
    """A planner's answer at time ``t_s``."""

    t_s: float
    planner: str
    version: str
    uavs: tuple[UavPlan, ...]
    stats: SolverStats
    stages: tuple[PlanStage, ...] = ()
    terms: tuple[tuple[str, float], ...] = ()
    """Named objective terms or scalars (e.g. ("F1", ...), ("F2", ...))."""

    def for_uav(self, uav_id: int) -> UavPlan | None:
        return next((u for u in self.uavs if u.uav_id == uav_id), None)

    def term(self, name: str) -> float | None:
        return next((v for k, v in self.terms if k == name), None)


@dataclass(frozen=True)
class Event:
    """A mission event (replan, loiter start, target added, fallback, ...)."""

    t_s: float
    name: str
    message: str = ""
    level: str = "info"


@dataclass(frozen=True)
class MavlinkRaw:
    """One MAVLink packet of a live link, kept as its bytes: the mission time it was received
    (or sent), the sender's system and component ids, the message id and the packet itself.
    ``bad``: bytes the parser could not frame or check (ids 0); ``sent``: a packet the recorder
    sent. The bytes are data, parsed by a MAVLink parser, never evaluated."""

    t_s: float
    system_id: int
    component_id: int
    message_id: int
    data: bytes
    bad: bool = False
    sent: bool = False


@dataclass(frozen=True)
class Area:
    """The rectangle [x_min, x_max] x [y_min, y_max]; ``wrap`` gives it the periodic boundary of
    5.7.1 (objects leave one side and reappear on the other; the sensor sees across)."""

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float
    wrap: bool = False

    @property
    def width_m(self) -> float:
        return self.x_max_m - self.x_min_m

    @property
    def height_m(self) -> float:
        return self.y_max_m - self.y_min_m


@dataclass(frozen=True)
class GeoOrigin:
    """The geodetic point the local frame's (0, 0) sits on (WGS-84 degrees, metres)."""

    latitude_deg: float
    longitude_deg: float
    altitude_m: float = 0.0


ParamValue = float | int | str | bool


@dataclass(frozen=True)
class MissionConfig:
    """Everything needed to re-run a mission: the scenario and its resolved parameters, the
    seed, the planner (name, version, parameters), the geodetic origin and software versions.
    Stored in the log's ``sat_replay.mission`` metadata record."""

    scenario: str
    seed: int
    duration_s: float
    planner: str
    planner_version: str
    origin: GeoOrigin
    params: Mapping[str, ParamValue] = field(default_factory=dict)
    planner_params: Mapping[str, ParamValue] = field(default_factory=dict)
    software: Mapping[str, str] = field(default_factory=dict)
    source: str = "simulation"
    """simulation, replay-open, replay-closed or import:<kind>."""
    provenance: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class MissionEnd:
    """How a mission ended: at ``t_s`` of its planned ``duration_s`` (s of mission time), cut
    short or not, and why (``reason``: the signal that stopped it, "SIGINT", ...; "" for a
    mission that ran its course). Stored in the log's ``sat_replay.mission_end`` record."""

    cut_short: bool
    t_s: float
    duration_s: float
    reason: str = ""


@dataclass(frozen=True)
class Platform:
    """The UAVs' flight envelope: the Dubins model's constant speed U and turn-rate limit u_lim
    (1.2)-(1.3)."""

    speed_mps: float
    max_turn_rate_rps: float

    @property
    def turn_radius_m(self) -> float:
        """The minimum turn radius r_min = U / u_lim (1.3)."""
        return self.speed_mps / self.max_turn_rate_rps


@dataclass(frozen=True)
class SensorModel:
    """The sensor (5.2)-(5.3): it detects what lies within ``fov_radius_m`` of the UAV, one scan
    every ``period_s``, with measurement noise R (2x2, m^2, row-major in ``r_m2``)."""

    fov_radius_m: float
    period_s: float
    r_m2: tuple[float, float, float, float]

    @property
    def r_matrix(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.r_m2, dtype=float).reshape(2, 2)


@dataclass(frozen=True)
class ObserverModel:
    """What the observers assume, for planners that predict them: the Kalman filters' continuous
    process noise Q of (5.1) (4x4, row-major in ``q``) and step ``dt_s`` (Q_k = dt Q, (5.4b)),
    the probability of Theorem 1's visitation periods, the probability map's k0 and q (5.7),
    and ``n_objects``, how many objects the mission looks for (5.6)."""

    q: tuple[float, ...]
    dt_s: float
    nvp_probability: float
    k0_per_m2: float
    map_q_per_s: float
    n_objects: int

    def __post_init__(self) -> None:
        if len(self.q) != 16:
            raise ValueError(f"Q needs 16 values (4x4), got {len(self.q)}")

    @property
    def q_matrix(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.q, dtype=float).reshape(4, 4)


@dataclass(frozen=True)
class WorldSnapshot:
    """What a planner sees at a replanning time: the estimated world, never the truth unless the
    planner is an oracle (then ``truth`` is filled), and the models of the UAVs, their sensor
    and the observers that produced the estimates."""

    t_s: float
    uavs: tuple[UavState, ...]
    tracks: tuple[TrackEstimate, ...]
    nvp: tuple[NvpWindow, ...]
    grid: ProbabilityGrid | None
    area: Area
    platform: Platform
    sensor: SensorModel
    observer: ObserverModel
    events: tuple[Event, ...] = ()
    """Events since the previous replan (e.g. a loiter that triggered this one)."""
    truth: tuple[TargetTruth, ...] | None = None
    previous_plan: Plan | None = None
