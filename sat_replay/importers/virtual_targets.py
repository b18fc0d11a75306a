"""Virtual targets over a real flight, as in the Ny-Ålesund trial (3.7.2): a real UAV flew while
the targets (icebergs) were simulated, and the sensor's detections were simulated from the
UAV's recorded position.

``--targets SPEC`` is either

* a scenario name (``ny-alesund``, ``boat``, ``sat``, ...): the scenario's target set, built by
  the scenario itself with the mission seed (so the same seed gives the same targets), its
  sensor (FOV radius, R, sensor period), its filter step and the truth's process noise, and its
  late targets (Ny-Ålesund's fifth iceberg at 100 s). The set is placed under the flight: the
  centre of the targets' bounding box is moved to the centre of the flight's bounding box and,
  where the set is wider or taller than ``FIT_FRACTION`` of the flight, it is shrunk by one
  factor (``scale`` <= 1, never enlarged; velocities are kept). Table 3.3's icebergs span 2.5 km,
  more than most recorded flights, so without this they would not lie under the flight. The
  placement (offset and scale) is recorded in the mission parameters.
* a CSV or JSON file of targets in the local frame: columns / keys ``id, x, y, vx, vy`` (or
  ``target_id, x_m, y_m, vx_mps, vy_mps``), and optionally ``t`` / ``appears_s`` (when the target
  enters). JSON: a list of objects, or an object with a ``targets`` list. Positions are used as
  given; the sensor is Table 3.2's (FOV 150 m, R = 5 I m^2, 2 Hz), the filter step 0.1 s, and the
  targets move at constant velocity (no process noise). A file holds at most
  ``MAX_FILE_TARGETS`` targets, each value within ``FILE_LIMITS``.

The sensor runs on the mission-time grid k * sensor_period_s (a multiple of the filter step, as
the simulator does, so a Kalman bank stepped at dt_s can fuse every scan) at the UAV position
linearly interpolated between the two recorded fixes around the scan time; where those fixes are
more than ``MAX_FIX_GAP_S`` apart there is no scan (no position is invented for a GPS gap).
Detections follow (5.2)-(5.3) through :class:`~sat_replay.models.sensor.FovSensor`, the truth
(5.1) through :class:`~sat_replay.models.target.NcvTargets`, each with its own seeded stream.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from sat_replay.importers.errors import TargetSpecError
from sat_replay.importers.plausible import MAX_FLIGHT_S
from sat_replay.mission.world import rng_stream
from sat_replay.models.sensor import FovSensor
from sat_replay.models.target import NcvTargets
from sat_replay.types import DetectionSet, ParamValue, TruthSet

FIT_FRACTION = 0.8
"""Share of the flight's half-width/half-height a placed scenario target set may fill."""
MAX_FIX_GAP_S = 2.0
"""No scan between two fixes further apart than this (s)."""
FILE_DEFAULTS = {"fov_radius_m": 150.0, "r_m2": 5.0, "sensor_period_s": 0.5, "dt_s": 0.1}
"""Sensor of a target file: Table 3.2 (FOV 150 m, R = 5 I m^2, 2 Hz), filter step 0.1 s."""
MAX_FILE_TARGETS = 1000
"""Targets a target file may hold: the sensor is simulated for each at every step."""
FILE_LIMITS = {"id": 2.0**32 - 1, "x": 1e6, "y": 1e6, "vx": 1e3, "vy": 1e3, "t": MAX_FLIGHT_S}
"""Largest magnitude of each value of a target file: ids are unsigned 32-bit in the log,
positions within 1000 km of the origin, speeds under 1000 m/s, entry within one flight."""


@dataclass(frozen=True)
class VirtualTarget:
    """A simulated target in the local frame: position (m), velocity (m/s), entry time (s)."""

    target_id: int
    x_m: float
    y_m: float
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    appears_s: float = 0.0


@dataclass(frozen=True, eq=False)
class TargetSetup:
    """The virtual targets and the simulated sensor that sees them."""

    spec: str
    targets: tuple[VirtualTarget, ...]
    fov_radius_m: float
    r_m2: np.ndarray
    """2x2 measurement noise R (5.3), m^2."""
    sensor_period_s: float
    dt_s: float
    q_truth: np.ndarray
    """4x4 continuous process noise of the true targets (5.1)."""
    scenario: str | None = None
    scenario_params: Mapping[str, ParamValue] = field(default_factory=dict)
    scale: float = 1.0
    offset_m: tuple[float, float] = (0.0, 0.0)
    """Placement: position = offset + scale * (scenario position - scenario set centre)."""
    set_centre_m: tuple[float, float] = (0.0, 0.0)

    def params(self) -> dict[str, ParamValue]:
        """What the mission configuration records about the targets and the sensor."""
        out: dict[str, ParamValue] = {
            "targets": self.spec,
            "targets_count": len(self.targets),
            "fov_radius_m": self.fov_radius_m,
            "r_xx_m2": float(self.r_m2[0, 0]),
            "r_xy_m2": float(self.r_m2[0, 1]),
            "r_yy_m2": float(self.r_m2[1, 1]),
            "sensor_period_s": self.sensor_period_s,
            "dt_s": self.dt_s,
            "targets_scale": self.scale,
            "targets_offset_x_m": self.offset_m[0],
            "targets_offset_y_m": self.offset_m[1],
            "targets_set_centre_x_m": self.set_centre_m[0],
            "targets_set_centre_y_m": self.set_centre_m[1],
        }
        if self.scenario is not None:
            out["targets_scenario"] = self.scenario
            out.update({f"targets_scenario.{k}": v for k, v in self.scenario_params.items()})
        return out


def resolve_targets(
    spec: str,
    track_xy_m: np.ndarray | None,
    *,
    seed: int = 0,
    fov_radius_m: float | None = None,
) -> TargetSetup:
    """The target set of ``spec`` (a scenario name or a CSV/JSON file), placed for the flight
    whose projected fixes are ``track_xy_m`` (n, 2); None leaves a scenario's targets where the
    scenario puts them (a live flight, not flown yet). ``fov_radius_m`` overrides the sensor's.

    Raises TargetSpecError for an unknown name or an unreadable file.
    """
    if fov_radius_m is not None and not (math.isfinite(fov_radius_m) and fov_radius_m > 0):
        raise TargetSpecError(f"--fov must be a positive number of metres, got {fov_radius_m}")
    setup = check_targets_spec(spec)
    if setup is None:
        setup = _scenario_targets(spec, track_xy_m, seed)
    if fov_radius_m is not None:
        setup = replace(setup, fov_radius_m=float(fov_radius_m))
    return setup


def check_targets_spec(spec: str) -> TargetSetup | None:
    """The targets of a target file ``spec``, None for a scenario name (placed under a flight
    by :func:`resolve_targets`). Raises TargetSpecError for an unknown name or a bad file."""
    from sat_replay.scenarios import SCENARIOS

    if spec in SCENARIOS:
        return None
    path = Path(spec)
    if not path.is_file():
        known = ", ".join(sorted(SCENARIOS))
        raise TargetSpecError(f"--targets {spec!r}: neither a scenario ({known}) nor a target file")
    return _file_targets(path)


def fit_to_flight(
    points_m: np.ndarray, track_xy_m: np.ndarray, fraction: float = FIT_FRACTION
) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """(scale, offset, set centre) placing ``points_m`` (m, 2) under the flight: the set's
    bounding-box centre goes to the flight's, shrunk (never enlarged) so that the set's half
    extents are at most ``fraction`` of the flight's."""
    lo_t, hi_t = points_m.min(axis=0), points_m.max(axis=0)
    lo_f, hi_f = track_xy_m.min(axis=0), track_xy_m.max(axis=0)
    centre_t = 0.5 * (lo_t + hi_t)
    centre_f = 0.5 * (lo_f + hi_f)
    half_t = 0.5 * (hi_t - lo_t)
    half_f = 0.5 * (hi_f - lo_f)
    scale = 1.0
    for axis in range(2):
        if half_t[axis] > 0.0:
            scale = min(scale, fraction * half_f[axis] / half_t[axis])
    return (
        float(scale),
        (float(centre_f[0]), float(centre_f[1])),
        (float(centre_t[0]), float(centre_t[1])),
    )


def _scenario_targets(name: str, track_xy_m: np.ndarray | None, seed: int) -> TargetSetup:
    from sat_replay.scenarios import SCENARIOS

    scenario = SCENARIOS[name]
    params = scenario.resolve({})
    world = scenario.build(params, rng_stream(seed, "world"))
    states = [
        (tid, np.asarray(s, dtype=float), 0.0)
        for tid, s in zip(world.target_ids, world.target_states, strict=True)
    ]
    states += [
        (late.target_id, np.asarray(late.state, dtype=float), late.t_s)
        for late in world.late_targets
    ]
    if not states:
        raise TargetSpecError(f"--targets {name!r}: the scenario has no targets")
    points = np.array([s[:2] for _, s, _ in states])
    if track_xy_m is None:
        mid = 0.5 * (points.min(axis=0) + points.max(axis=0))
        centre = (float(mid[0]), float(mid[1]))
        scale, offset = 1.0, centre
    else:
        scale, offset, centre = fit_to_flight(points, track_xy_m)
    targets = tuple(
        VirtualTarget(
            int(tid),
            offset[0] + scale * (float(s[0]) - centre[0]),
            offset[1] + scale * (float(s[1]) - centre[1]),
            float(s[2]),
            float(s[3]),
            float(t_s),
        )
        for tid, s, t_s in states
    )
    return TargetSetup(
        spec=name,
        targets=targets,
        fov_radius_m=float(world.fov_radius_m),
        r_m2=np.asarray(world.r, dtype=float),
        sensor_period_s=float(world.sensor_period_s),
        dt_s=float(world.dt_s),
        q_truth=np.asarray(world.q_truth, dtype=float),
        scenario=name,
        scenario_params=params,
        scale=scale,
        offset_m=offset,
        set_centre_m=centre,
    )


_KEYS = {
    "id": ("id", "target_id"),
    "x": ("x", "x_m"),
    "y": ("y", "y_m"),
    "vx": ("vx", "vx_mps"),
    "vy": ("vy", "vy_mps"),
    "t": ("t", "appears_s", "t_s"),
}


def _file_targets(path: Path) -> TargetSetup:
    try:
        if path.suffix.lower() == ".json":
            doc = json.loads(path.read_text(encoding="utf-8"))
            rows = doc.get("targets") if isinstance(doc, dict) else doc
            if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
                raise TargetSpecError(
                    f'{path}: expected a JSON list of targets (or {{"targets": [...]}})'
                )
        else:
            with open(path, newline="", encoding="utf-8") as f:
                rows = [{k.strip(): v for k, v in r.items() if k} for r in csv.DictReader(f)]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, csv.Error) as exc:
        raise TargetSpecError(f"{path}: not a readable target file ({exc})") from None
    if not rows:
        raise TargetSpecError(f"{path}: no targets in the file")
    if len(rows) > MAX_FILE_TARGETS:
        raise TargetSpecError(
            f"{path}: {len(rows)} targets, more than the {MAX_FILE_TARGETS} a file may hold"
        )
    targets = tuple(_target_row(path, i, row) for i, row in enumerate(rows, start=1))
    ids = [t.target_id for t in targets]
    if len(set(ids)) != len(ids):
        raise TargetSpecError(f"{path}: target ids must be unique, got {ids}")
    return TargetSetup(
        spec=str(path),
        targets=targets,
        fov_radius_m=FILE_DEFAULTS["fov_radius_m"],
        r_m2=FILE_DEFAULTS["r_m2"] * np.eye(2),
        sensor_period_s=FILE_DEFAULTS["sensor_period_s"],
        dt_s=FILE_DEFAULTS["dt_s"],
        q_truth=np.zeros((4, 4)),
    )


def _target_row(path: Path, line: int, row: Mapping[str, object]) -> VirtualTarget:
    def value(key: str, default: float | None) -> float:
        raw = next((row[k] for k in _KEYS[key] if k in row and row[k] not in ("", None)), None)
        if raw is None:
            if default is None:
                raise TargetSpecError(f"{path}: target {line} has no {' or '.join(_KEYS[key])}")
            return default
        try:
            number = float(raw)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise TargetSpecError(
                f"{path}: target {line}: {key} is not a number: {raw!r}"
            ) from None
        if not abs(number) <= FILE_LIMITS[key]:
            raise TargetSpecError(
                f"{path}: target {line}: {key} must be finite and within "
                f"±{FILE_LIMITS[key]:g}, got {raw!r}"
            )
        return number

    target_id = value("id", None)
    if target_id != int(target_id) or target_id < 0:
        raise TargetSpecError(f"{path}: target {line}: id must be an integer >= 0")
    appears_s = value("t", 0.0)
    if appears_s < 0:
        raise TargetSpecError(f"{path}: target {line}: appears_s must be >= 0")
    return VirtualTarget(
        int(target_id),
        value("x", None),
        value("y", None),
        value("vx", 0.0),
        value("vy", 0.0),
        appears_s,
    )


@dataclass(frozen=True)
class SensorRun:
    """The simulated sensor over the flight: one DetectionSet and one TruthSet per scan, the
    scans left out for GPS gaps, and the entry times of late targets."""

    scans: tuple[DetectionSet, ...]
    truths: tuple[TruthSet, ...]
    gap_scans: int
    entries: tuple[tuple[float, int], ...]


class VirtualTargets:
    """The targets of a :class:`TargetSetup` moving on the mission-time grid k * dt_s (5.1), and
    the simulated sensor (5.2)-(5.3) that sees them from a UAV position, stepped one dt at a
    time: over a recorded flight (:func:`simulate_sensor`) or over a live UAV. Each has its own
    seeded stream; a scan draws the sensor noise, a skipped scan (a GPS gap) draws nothing."""

    def __init__(self, setup: TargetSetup, seed: int = 0) -> None:
        self.setup = setup
        self.dt_s = setup.dt_s
        self.scan_every = max(1, round(setup.sensor_period_s / setup.dt_s))
        pending = sorted(setup.targets, key=lambda t: (t.appears_s, t.target_id))
        active = [t for t in pending if t.appears_s <= 0.0]
        self._pending = [t for t in pending if t.appears_s > 0.0]
        self._truth = NcvTargets(
            [t.target_id for t in active],
            np.array([[t.x_m, t.y_m, t.vx_mps, t.vy_mps] for t in active]).reshape(-1, 4),
            setup.q_truth,
        )
        self._sensor = FovSensor(setup.fov_radius_m, setup.r_m2, None)
        self._target_rng = rng_stream(seed, "target_noise")
        self._sensor_rng = rng_stream(seed, "sensor_noise")
        self.steps = 0

    @property
    def t_s(self) -> float:
        return self.steps * self.dt_s

    @property
    def scan_due(self) -> bool:
        """The sensor scans at this step (every sensor_period_s)."""
        return self.steps % self.scan_every == 0

    def step(self) -> list[int]:
        """Move the targets one dt; the ids of the targets that entered at the new time."""
        self.steps += 1
        t_s = self.t_s
        self._truth.step(self.dt_s, self._target_rng, None)
        entered = []
        while self._pending and self._pending[0].appears_s <= t_s + 1e-9:
            late = self._pending.pop(0)
            self._truth.add(
                late.target_id, np.array([late.x_m, late.y_m, late.vx_mps, late.vy_mps])
            )
            entered.append(late.target_id)
        return entered

    def scan(self, uav_xy: np.ndarray, uav_id: int) -> DetectionSet:
        """The detections of a scan now from ``uav_xy`` (m)."""
        truth = self._truth
        detections = (
            self._sensor.measure(uav_xy, truth.ids, truth.states[:, :2], self._sensor_rng)
            if truth.ids
            else ()
        )
        return DetectionSet(self.t_s, uav_id, detections)

    def truth(self) -> TruthSet:
        return TruthSet(self.t_s, self._truth.truth())


def simulate_sensor(
    setup: TargetSetup,
    fix_t_s: np.ndarray,
    fix_xy_m: np.ndarray,
    *,
    seed: int = 0,
    uav_id: int = 0,
) -> SensorRun:
    """Simulated scans from the recorded UAV positions (``fix_t_s`` increasing mission times,
    ``fix_xy_m`` (n, 2)), from t = 0 to the last fix, on the grid k * sensor_period_s."""
    targets = VirtualTargets(setup, seed)
    steps = math.floor(fix_t_s[-1] / setup.dt_s + 1e-9)
    scans, truths, entries = [], [targets.truth()], []
    gap_scans = 0
    for _ in range(steps):
        entries += [(targets.t_s, tid) for tid in targets.step()]
        if not targets.scan_due:
            continue
        uav_xy = _position_at(fix_t_s, fix_xy_m, targets.t_s)
        if uav_xy is None:
            gap_scans += 1
            continue
        scans.append(targets.scan(uav_xy, uav_id))
        truths.append(targets.truth())
    return SensorRun(tuple(scans), tuple(truths), gap_scans, tuple(entries))


def _position_at(t: np.ndarray, xy: np.ndarray, t_s: float) -> np.ndarray | None:
    """Linear interpolation between the fixes around ``t_s``; None in a gap or outside."""
    i = int(np.searchsorted(t, t_s, side="right"))
    if i == 0 or (i == len(t) and t_s > t[-1]):
        return None
    if i == len(t) or t[i - 1] == t_s:
        return xy[i - 1].copy()
    t0, t1 = t[i - 1], t[i]
    if t1 - t0 > MAX_FIX_GAP_S:
        return None
    w = (t_s - t0) / (t1 - t0)
    return (1.0 - w) * xy[i - 1] + w * xy[i]
