"""A live recording end to end (``sat-replay record``): open the link, wait for a vehicle and the
origin, build the world, the planner and the guidance, and run the mission loop on the live
source until stopped, recording through the crash-safe recorder.

Order matters: nothing is written before a vehicle's heartbeat and first fix arrived (a link
that is silent leaves ``--out`` untouched; the log is written to ``LOG.partial`` and renamed to
``--out`` when the recording ends, as :mod:`sat_replay.outputs` says). Mission time 0 is the
arrival of the first good fix of the chosen position source; the local frame is anchored at
``--origin`` or at that fix. From then on the link and feed threads read and time every packet
as it arrives, while the world, the planner and the recorder are set up: the recorder child is
forked while they run, which is safe because the child touches only its writer and pipes (a
fork copies the calling thread alone, and no lock the readers may hold).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sat_replay.errors import OptionError, ParameterError, PlannerError, SatReplayError
from sat_replay.geodesy import LocalProjection
from sat_replay.importers.virtual_targets import TargetSetup, VirtualTargets, resolve_targets
from sat_replay.live import world as live_world_module
from sat_replay.live.clock import MissionClock
from sat_replay.live.detections_feed import DetectionFeed, parse_address
from sat_replay.live.fence import Fence, load_fence, read_fence_file
from sat_replay.live.guidance import METHODS, Guidance
from sat_replay.live.link import LinkError, MavlinkLink, is_vehicle_heartbeat, open_connection
from sat_replay.live.source import LiveSource
from sat_replay.live.status import StatusBoard, StatusDisplay
from sat_replay.live.telemetry import POSITION_SOURCES, Telemetry, good_first_fix
from sat_replay.live.world import SCENARIO, SOURCE, area_params, live_world, scenario_area
from sat_replay.mission.loop import MissionLoop
from sat_replay.mission.recorder_process import open_recorder
from sat_replay.mission.run import prepare_planner, software_versions
from sat_replay.mission.world import World, rng_stream
from sat_replay.outputs import atomic_output, check_output
from sat_replay.params import Params, param
from sat_replay.planning import registry
from sat_replay.scenarios import SCENARIOS, fields
from sat_replay.types import Area, Event, GeoOrigin, MissionConfig, ParamValue


class RecordStopped(SatReplayError):
    """Stopped (Ctrl-C, SIGTERM) before the recording began: nothing was written."""

    exit_code = 1


@dataclass(frozen=True)
class RecordOptions:
    """What ``sat-replay record`` was asked (docs/field-trials.md explains each)."""

    mavlink: str
    out: Path
    baud: int = 57600
    origin: GeoOrigin | None = None
    targets: str | None = None
    fov_radius_m: float | None = None
    seed: int = 0
    detections: str | None = None
    planner: str | None = None
    planner_params: Mapping[str, str] = field(default_factory=dict)
    params: Mapping[str, str] = field(default_factory=dict)
    duration_s: float | None = None
    time_scale: float = 1.0
    heartbeat_timeout_s: float = 10.0
    fix_timeout_s: float = 60.0
    link_timeout_s: float = 3.0
    position_source: str = "nav"
    max_speed_mps: float = 120.0
    guide: bool = False
    guide_by: str = "mission"
    alt_m: float | None = None
    min_alt_m: float = 0.0
    fence: Path | None = None
    fence_radius_m: float | None = None
    request_streams_hz: float = 0.0
    gcs_heartbeat: bool | None = None
    """None: when guiding, or on a ``udpout:`` link (the vehicle end learns our address)."""
    quiet: bool = False


@dataclass
class RecordResult:
    config: MissionConfig
    duration_s: float
    vehicles: list[int]
    packets_in: int
    packets_out: int
    bad_bytes: int
    fixes_kept: int
    fixes_dropped: dict[str, int]
    replans: int
    fallbacks: int
    score_h: float
    detections_received: int = 0
    detections_malformed: int = 0
    plans_refused: int = 0
    stopped_by: str = ""

    def summary(self) -> dict[str, Any]:
        return {
            "log": str(self.config.provenance.get("out", "")),
            "duration_s": self.duration_s,
            "vehicles": self.vehicles,
            "packets_in": self.packets_in,
            "packets_out": self.packets_out,
            "bad_bytes": self.bad_bytes,
            "fixes_kept": self.fixes_kept,
            "fixes_dropped": {k: v for k, v in self.fixes_dropped.items() if v},
            "planner": self.config.planner,
            "replans": self.replans,
            "fallbacks": self.fallbacks,
            "score_H": None if math.isnan(self.score_h) else self.score_h,
            "detections_received": self.detections_received,
            "detections_malformed": self.detections_malformed,
            "plans_refused": self.plans_refused,
            "stopped_by": self.stopped_by,
        }


RECORD_OPTION_OF = {
    "seed": "--seed",
    "fov_radius_m": "--fov",
    "baud": "--baud",
    "min_alt_m": "--min-alt",
    "fence_radius_m": "--fence-radius",
    "request_streams_hz": "--request-streams",
}


@dataclass(frozen=True)
class RecordNumbers(Params):
    """The numbers of ``record`` that have a range of their own (the others: below)."""

    owner = "record"

    seed: int = fields.seed()
    fov_radius_m: float = fields.fov_radius_m(150.0)
    baud: int = param(57600, "serial baud rate", "bit/s", min=50, max=20_000_000)
    min_alt_m: float = param(
        0.0, "lowest height above home a plan may fly", "m", min=0.0, max=10_000.0
    )
    fence_radius_m: float = param(
        1000.0,
        "radius of the operating area about home",
        "m",
        min=0.0,
        min_open=True,
        max=100_000.0,
    )
    request_streams_hz: float = param(
        0.0, "telemetry rate asked of each vehicle; 0: none", "Hz", min=0.0, max=100.0
    )

    def fail(self, key: str, why: str) -> None:
        raise OptionError(RECORD_OPTION_OF[key], why)


def check_options(options: RecordOptions) -> None:
    """Refuse bad options before the link is opened (one line each, exit 2)."""
    RecordNumbers(
        seed=options.seed,
        fov_radius_m=150.0 if options.fov_radius_m is None else options.fov_radius_m,
        baud=options.baud,
        min_alt_m=options.min_alt_m,
        fence_radius_m=1000.0 if options.fence_radius_m is None else options.fence_radius_m,
        request_streams_hz=options.request_streams_hz,
    )
    if options.position_source not in POSITION_SOURCES:
        raise ParameterError(f"--position must be one of {', '.join(POSITION_SOURCES)}")
    if options.guide_by not in METHODS:
        raise ParameterError(f"--guide-by must be one of {', '.join(METHODS)}")
    for name, value in (
        ("--time-scale", options.time_scale),
        ("--heartbeat-timeout", options.heartbeat_timeout_s),
        ("--fix-timeout", options.fix_timeout_s),
        ("--link-timeout", options.link_timeout_s),
        ("--max-speed", options.max_speed_mps),
    ):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a positive number, got {value}")
    if options.duration_s is not None and not options.duration_s > 0:
        raise ParameterError(f"--duration must be positive, got {options.duration_s}")
    if options.guide and options.fence is None and options.fence_radius_m is None:
        raise ParameterError(
            "--guide needs an operating area: --fence FILE and/or --fence-radius M"
        )
    if options.alt_m is not None and not (math.isfinite(options.alt_m) and options.alt_m > 0):
        raise ParameterError(f"--alt must be a height above home in m, got {options.alt_m}")
    if options.planner is not None:
        try:
            registry.get(options.planner)
        except registry.UnknownPlannerError as exc:
            raise PlannerError(str(exc)) from None
    spec = options.targets
    if spec is not None and spec not in SCENARIOS and not Path(spec).is_file():
        raise ParameterError(
            f"--targets {spec!r}: neither a scenario ({', '.join(sorted(SCENARIOS))}) nor a "
            "target file"
        )
    if options.detections is not None:
        parse_address(options.detections)
    if options.fence is not None:
        read_fence_file(options.fence)  # a bad file is said before the link is opened
    check_output(options.out, what="--out")
    live_world_module.resolve(options.params)


def record(options: RecordOptions, stop: threading.Event) -> RecordResult:
    """Record until ``stop`` is set or ``--duration`` has passed; see the module docstring."""
    check_options(options)
    clock = MissionClock(options.time_scale)
    feed = DetectionFeed(options.detections, clock) if options.detections else None
    link: MavlinkLink | None = None
    try:
        link = _open_link(options, clock)
        return _record(options, stop, clock, link, feed)
    finally:
        if link is not None:
            link.stop()
        if feed is not None:
            feed.stop()


def _open_link(options: RecordOptions, clock: MissionClock) -> MavlinkLink:
    heartbeat = options.gcs_heartbeat
    if heartbeat is None:
        heartbeat = options.guide or options.mavlink.startswith("udpout:")
    return MavlinkLink(
        open_connection(options.mavlink, options.baud),
        options.mavlink,
        clock,
        link_timeout_s=options.link_timeout_s,
        gcs_heartbeat=heartbeat,
        request_streams_hz=options.request_streams_hz,
    )


@dataclass
class _Mission:
    """What a recording flies: its world and configuration, planner, targets, fence, frame."""

    world: World
    config: MissionConfig
    planner: Any
    oracle: bool
    setup: TargetSetup | None
    fence: Fence | None
    projection: LocalProjection


def _record(
    options: RecordOptions,
    stop: threading.Event,
    clock: MissionClock,
    link: MavlinkLink,
    feed: DetectionFeed | None,
) -> RecordResult:
    first_fix = _wait_for_vehicle(options, stop, link)
    # From t = 0 on, packets and detections are read and timed as they arrive, also while the
    # world, the planner and the recorder are set up.
    link.start()
    if feed is not None:
        feed.start()
    mission = _prepare(options, clock, link, first_fix)
    # LOG.partial until the recording ends, then renamed (sat_replay.outputs); kept as it is
    # should the recording fail
    with atomic_output(options.out, what="--out", keep_on_error=True) as partial:
        recorder = open_recorder(partial, mission.config, write_fix=False)
        try:
            return _run(options, stop, clock, link, feed, mission, recorder)
        finally:
            recorder.close()
            join = getattr(recorder, "join", None)
            if join is not None:
                join(30.0)  # the child fsyncs the file before it is renamed


def _prepare(
    options: RecordOptions, clock: MissionClock, link: MavlinkLink, first_fix: GeoOrigin | None
) -> _Mission:
    origin = options.origin or first_fix
    assert origin is not None
    try:
        projection = LocalProjection(origin)
    except ValueError as exc:
        raise ParameterError(f"--origin: {exc}") from None
    home = first_fix or origin
    hx, hy = projection.to_local(home.latitude_deg, home.longitude_deg)
    fence = load_fence(
        options.fence, options.fence_radius_m, (float(hx), float(hy)), projection, options.min_alt_m
    )
    params, given = live_world_module.resolve(options.params)
    setup = _targets(options, fence)
    config = _config(options, origin, params, given, setup, fence, clock, link)
    world = live_world(config)
    planner = None
    oracle = False
    if options.planner is not None:
        prepared = prepare_planner(
            config, world, options.planner, options.planner_params, SOURCE, config.provenance
        )
        config, planner, oracle = prepared.config, prepared.planner, prepared.oracle
        if oracle and setup is None:
            raise PlannerError(f"planner {config.planner!r} needs the truth: fly --targets")
    return _Mission(world, config, planner, oracle, setup, fence, projection)


def _wait_for_vehicle(
    options: RecordOptions, stop: threading.Event, link: MavlinkLink
) -> GeoOrigin | None:
    """Wait for a vehicle's heartbeat, then for its first good fix (returned), which is mission
    time 0: the frame's origin and the fence's home, and the state the first plan starts from.
    With ``--origin`` a vehicle without a fix (e.g. on the ground, before its GPS lock) is
    recorded all the same (None, t = 0 when the wait ends) unless the fence needs its home."""
    heartbeat = link.wait_for(is_vehicle_heartbeat, options.heartbeat_timeout_s, stop)
    if heartbeat is None:
        if stop.is_set():
            raise RecordStopped("stopped before a vehicle was heard: nothing recorded")
        raise LinkError(
            f"--mavlink {options.mavlink}: no heartbeat from a vehicle within "
            f"{options.heartbeat_timeout_s:g} s"
        )
    found: list[GeoOrigin] = []

    def good(message: Any) -> bool:
        origin = good_first_fix(message, options.position_source)
        if origin is not None and int(message.get_srcSystem()) in link.vehicles:
            found.append(origin)
            return True
        return False

    if link.wait_for(good, options.fix_timeout_s, stop, start_clock=True) is None:
        if stop.is_set():
            raise RecordStopped("stopped before a good fix came: nothing recorded")
        if options.origin is not None and options.fence_radius_m is None:
            link.clock.start()
            return None
        raise LinkError(
            f"--mavlink {options.mavlink}: no good {POSITION_SOURCES[options.position_source]} "
            f"fix within {options.fix_timeout_s:g} s (give --origin LAT,LON to anchor the frame "
            "without one)"
        )
    return found[0]


def _targets(options: RecordOptions, fence: Fence | None) -> TargetSetup | None:
    """The virtual targets: a scenario's where the scenario puts them, fitted into the fence's
    bounding box when some would lie outside it; a file's as given."""
    if options.targets is None:
        return None
    setup = resolve_targets(
        options.targets, None, seed=options.seed, fov_radius_m=options.fov_radius_m
    )
    if fence is None or setup.scenario is None:
        return setup
    points = np.array([[t.x_m, t.y_m] for t in setup.targets])
    if fence.contains(points).all():
        return setup
    x0, y0, x1, y1 = fence.bounds_m()
    box = np.array([[x0, y0], [x1, y1]])
    return resolve_targets(
        options.targets, box, seed=options.seed, fov_radius_m=options.fov_radius_m
    )


def _config(
    options: RecordOptions,
    origin: GeoOrigin,
    params: dict[str, ParamValue],
    given: set[str],
    setup: TargetSetup | None,
    fence: Fence | None,
    clock: MissionClock,
    link: MavlinkLink,
) -> MissionConfig:
    out: dict[str, ParamValue] = {"projection": "tmerc", "position_source": options.position_source}
    out.update(params)
    out["r_xx_m2"], out["r_xy_m2"], out["r_yy_m2"] = (
        float(params["r_m2"]),
        0.0,
        float(params["r_m2"]),
    )
    out["targets_count"] = int(params["objects"])
    if setup is not None:
        out.update(setup.params())
        if setup.scenario is not None:
            spec = SCENARIOS[setup.scenario]
            scenario_world = spec.build(spec.resolve({}), rng_stream(options.seed, "world"))
            for key, value in (
                ("speed_mps", scenario_world.speed_mps),
                ("turn_radius_m", scenario_world.speed_mps / scenario_world.max_turn_rate_rps),
                ("estimate_rate_hz", scenario_world.estimate_rate_hz),
            ):
                if key not in given:
                    out[key] = float(value)
    out.update(area_params(_area(setup, fence, float(params["area_half_width_m"]))))
    out.update(
        time_scale=options.time_scale,
        guide=options.guide,
        guide_by=options.guide_by if options.guide else "",
        fence=fence.description if fence is not None else "",
        min_alt_m=options.min_alt_m,
    )
    if options.alt_m is not None:
        out["alt_m"] = options.alt_m
    provenance = {
        "link": options.mavlink,
        "out": str(options.out),
        "utc_at_t0": _utc(clock.start_unix_s),
        "vehicles": ", ".join(str(v) for v in sorted(link.vehicles)),
    }
    if options.detections:
        provenance["detections"] = options.detections
    return MissionConfig(
        scenario=SCENARIO,
        seed=options.seed,
        duration_s=options.duration_s if options.duration_s is not None else math.inf,
        planner="none",
        planner_version="",
        origin=origin,
        params=out,
        software=_software(),
        source=SOURCE,
        provenance=provenance,
    )


def _area(setup: TargetSetup | None, fence: Fence | None, half_width_m: float) -> Area:
    if setup is not None and setup.scenario is not None:
        return scenario_area(setup.scenario, (setup.scale, setup.offset_m, setup.set_centre_m))
    if fence is not None:
        return Area(*fence.bounds_m())
    return Area(-half_width_m, -half_width_m, half_width_m, half_width_m)


def _software() -> dict[str, str]:
    import contextlib
    from importlib.metadata import PackageNotFoundError, version

    out = dict(software_versions())
    for dist in ("pymavlink", "pyproj"):
        with contextlib.suppress(PackageNotFoundError):
            out[dist] = version(dist)
    return out


def _utc(unix_s: float) -> str:
    from sat_replay.importers.base import utc_text

    return utc_text(unix_s) if math.isfinite(unix_s) else ""


def _run(
    options: RecordOptions,
    stop: threading.Event,
    clock: MissionClock,
    link: MavlinkLink,
    feed: DetectionFeed | None,
    mission: _Mission,
    recorder: Any,
) -> RecordResult:
    world, config = mission.world, mission.config
    telemetry = Telemetry(mission.projection, options.position_source, options.max_speed_mps)
    guidance = None
    if options.guide:
        assert mission.fence is not None
        guidance = Guidance(
            link,
            mission.projection,
            mission.fence,
            method=options.guide_by,
            alt_m=options.alt_m,
            loiter_radius_m=world.loiter_radius_m,
        )
    board = StatusBoard(link, telemetry, feed, guidance)
    display = StatusDisplay(board, quiet=options.quiet)
    source = LiveSource(
        world,
        clock,
        link,
        telemetry,
        stop,
        targets=VirtualTargets(mission.setup, options.seed) if mission.setup else None,
        feed=feed,
        guidance=guidance,
        status=board,
        on_step=display.tick,
        first_events=[_start_event(config, options, mission.fence)],
    )
    if guidance is not None:
        link.set_handlers([guidance])
    loop = MissionLoop(
        world,
        source,
        mission.planner,
        [recorder],
        config.planner,
        config.planner_version,
        oracle=mission.oracle,
    )
    with display:
        result = loop.run()
    stopped_by = "stop" if stop.is_set() else "duration"
    link.stop()
    if feed is not None:
        feed.stop()
    _record_the_rest(link, telemetry, recorder)
    dropped = telemetry.dropped()
    drops = ", ".join(f"{k} {v}" for k, v in dropped.items() if v) or "none"
    recorder.event(
        Event(
            result.duration_s,
            "recording_stopped",
            f"{'stopped' if stopped_by == 'stop' else '--duration reached'} at "
            f"{result.duration_s:.1f} s: {link.received} packets received, {link.sent} sent, "
            f"{link.bad_bytes} bad bytes; fixes dropped: {drops}",
        )
    )
    return RecordResult(
        config=config,
        duration_s=result.duration_s,
        vehicles=sorted(telemetry.vehicles),
        packets_in=link.received,
        packets_out=link.sent,
        bad_bytes=link.bad_bytes,
        fixes_kept=sum(v.fixes_kept for v in telemetry.vehicles.values()),
        fixes_dropped=dropped,
        replans=result.replans,
        fallbacks=result.fallbacks,
        score_h=result.score_h,
        detections_received=feed.received - feed.malformed if feed is not None else 0,
        detections_malformed=feed.malformed if feed is not None else 0,
        plans_refused=guidance.refused if guidance is not None else 0,
        stopped_by=stopped_by,
    )


def _record_the_rest(link: MavlinkLink, telemetry: Telemetry, recorder: Any) -> None:
    """What arrived after the loop's last step: nothing the link delivered is left out."""
    for item in link.drain(math.inf):
        if item.raw is not None:
            recorder.mavlink_raw(item.raw)
        if item.message is not None:
            telemetry.handle(item.t_s, item.message)
        if item.event is not None:
            recorder.event(item.event)
    rest = telemetry.take()
    for state in rest.states:
        recorder.uav_state(state)
    for fix in rest.fixes:
        recorder.geo_fix(fix)
    for event in rest.events:
        recorder.event(event)


def _start_event(config: MissionConfig, options: RecordOptions, fence: Fence | None) -> Event:
    o = config.origin
    parts = [
        f"recording {options.mavlink} from {config.provenance['utc_at_t0'] or 'now'} UTC",
        f"origin {o.latitude_deg:.7f}, {o.longitude_deg:.7f}, {o.altitude_m:.1f} m",
        f"time scale {options.time_scale:g}",
        (
            f"guidance by {options.guide_by} inside {fence.description}"
            if options.guide and fence
            else "guidance off"
        ),
    ]
    return Event(0.0, "recording", "; ".join(parts))
