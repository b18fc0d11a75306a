"""``sat-replay record`` (a live flight over MAVLink into a mission log, a planner in the loop,
guidance on request) and ``sat-replay sim-vehicle`` (a simulated ArduPlane to record, without
SITL). The live package, and pymavlink with it, is imported when a command runs."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text


@contextlib.contextmanager
def _stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """Ctrl-C and SIGTERM ask the recording to finish its log; a second Ctrl-C interrupts."""

    def ask(signum: int, frame: Any) -> None:
        if stop.is_set() and signum == signal.SIGINT:
            raise KeyboardInterrupt
        stop.set()

    previous = {s: signal.signal(s, ask) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@app.command("record")
def record_command(
    mavlink: Annotated[
        str,
        typer.Option(
            "--mavlink",
            help="Link: a pymavlink connection string (udpin:127.0.0.1:14550, udpout:HOST:PORT, "
            "tcp:HOST:PORT) or a serial device (with --baud).",
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help="Mission log to write (.mcap).")],
    baud: Annotated[int, typer.Option("--baud", help="Serial baud rate.")] = 57600,
    origin: Annotated[
        str | None,
        typer.Option("--origin", help="Local frame origin LAT,LON[,ALT] (default: first fix)."),
    ] = None,
    targets: Annotated[
        str | None,
        typer.Option(
            "--targets",
            help="Virtual targets under the real UAVs: a scenario (e.g. ny-alesund) or a "
            "CSV/JSON file of id,x,y,vx,vy in the local frame.",
        ),
    ] = None,
    fov: Annotated[
        float | None, typer.Option("--fov", help="FOV radius of the simulated sensor, m.")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of virtual targets and noise.")] = 0,
    detections: Annotated[
        str | None,
        typer.Option("--detections", help="Real detections: udp://HOST:PORT to listen on."),
    ] = None,
    planner: Annotated[
        str | None, typer.Option("--planner", help="Planner NAME[@VERSION] in the loop.")
    ] = None,
    planner_param: Annotated[
        list[str] | None, typer.Option("--planner-param", help="Planner key=value.")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Live world parameter key=value (speed_mps, dt_s, ...)."),
    ] = None,
    duration: Annotated[
        float | None, typer.Option("--duration", help="Stop after this many s of mission.")
    ] = None,
    time_scale: Annotated[
        float,
        typer.Option("--time-scale", help="Mission s per wall s (a simulated vehicle's speed-up)."),
    ] = 1.0,
    heartbeat_timeout: Annotated[
        float, typer.Option("--heartbeat-timeout", help="Wait this long for a vehicle, s.")
    ] = 10.0,
    fix_timeout: Annotated[
        float, typer.Option("--fix-timeout", help="Wait this long for the first good fix, s.")
    ] = 60.0,
    link_timeout: Annotated[
        float,
        typer.Option("--link-timeout", help="A vehicle silent this long (mission s) is lost."),
    ] = 3.0,
    position: Annotated[
        str,
        typer.Option(
            "--position", help="nav (GLOBAL_POSITION_INT) or gps (GPS_RAW_INT) positions."
        ),
    ] = "nav",
    guide: Annotated[
        bool, typer.Option("--guide", help="Send the plans to the autopilots (off by default).")
    ] = False,
    guide_by: Annotated[
        str, typer.Option("--guide-by", help="mission (upload + AUTO) or reposition (GUIDED).")
    ] = "mission",
    alt: Annotated[
        float | None,
        typer.Option("--alt", help="Altitude above home to fly at, m (default: the current)."),
    ] = None,
    min_alt: Annotated[
        float, typer.Option("--min-alt", help="Refuse plans flown lower than this, m.")
    ] = 0.0,
    fence: Annotated[
        Path | None,
        typer.Option("--fence", help="Operating area polygon (GeoJSON or LAT,LON lines)."),
    ] = None,
    fence_radius: Annotated[
        float | None,
        typer.Option("--fence-radius", help="Operating area: this many m about home."),
    ] = None,
    request_streams: Annotated[
        float,
        typer.Option(
            "--request-streams", help="Ask each vehicle for its telemetry at this rate, Hz."
        ),
    ] = 0.0,
    quiet: Annotated[bool, typer.Option("--quiet", help="No status line.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Record a live flight over MAVLink into a mission log; with --planner run a planner in the
    loop, with --targets fly virtual targets under the real UAVs, with --guide send the plans
    to the autopilots (docs/field-trials.md)."""
    from sat_replay.importers.origin import parse_origin
    from sat_replay.live.record import RecordOptions, record
    from sat_replay.scenarios.base import parse_assignments

    options = RecordOptions(
        mavlink=mavlink,
        out=out,
        baud=baud,
        origin=parse_origin(origin) if origin is not None else None,
        targets=targets,
        fov_radius_m=fov,
        seed=seed,
        detections=detections,
        planner=planner,
        planner_params=parse_assignments(planner_param or []),
        params=parse_assignments(set_ or []),
        duration_s=duration,
        time_scale=time_scale,
        heartbeat_timeout_s=heartbeat_timeout,
        fix_timeout_s=fix_timeout,
        link_timeout_s=link_timeout,
        position_source=position,
        guide=guide,
        guide_by=guide_by,
        alt_m=alt,
        min_alt_m=min_alt,
        fence=fence,
        fence_radius_m=fence_radius,
        request_streams_hz=request_streams,
        quiet=quiet or as_json,
    )
    stop = threading.Event()
    with _stop_on_signals(stop):
        result = record(options, stop)
    summary = result.summary()
    if as_json:
        typer.echo(json_text(summary))
        return
    from sat_replay.cli.sim_commands import print_summary

    print_summary(f"recorded {out}", summary)


@app.command("sim-vehicle")
def sim_vehicle_command(
    connect: Annotated[
        str,
        typer.Option(
            "--connect",
            help="Where to send telemetry, as SITL's --out: udpout:127.0.0.1:14550 (default).",
        ),
    ] = "udpout:127.0.0.1:14550",
    origin: Annotated[
        str, typer.Option("--origin", help="Home LAT,LON[,ALT] (default: Ny-Ålesund).")
    ] = "78.9235,11.909,0",
    bearing: Annotated[float, typer.Option("--bearing", help="Initial course, deg.")] = 90.0,
    speed: Annotated[float, typer.Option("--speed", help="Airspeed, m/s.")] = 22.0,
    turn_radius: Annotated[
        float, typer.Option("--turn-radius", help="Minimum turn radius, m.")
    ] = 105.0,
    alt: Annotated[float, typer.Option("--alt", help="Altitude above home, m.")] = 100.0,
    vehicles: Annotated[int, typer.Option("--vehicles", help="Vehicles (system ids 1..N).")] = 1,
    rate: Annotated[
        float, typer.Option("--rate", help="GLOBAL_POSITION_INT and ATTITUDE rate, Hz.")
    ] = 10.0,
    speedup: Annotated[
        float, typer.Option("--speedup", help="Simulated s per wall s (record --time-scale).")
    ] = 1.0,
    mode: Annotated[str, typer.Option("--mode", help="Initial ArduPlane mode.")] = "FBWA",
    disarmed: Annotated[bool, typer.Option("--disarmed", help="Start disarmed.")] = False,
    wait_for_gcs: Annotated[
        bool,
        typer.Option("--wait-for-gcs", help="Start the clock at the first ground-station packet."),
    ] = False,
    duration: Annotated[
        float | None, typer.Option("--duration", help="Stop after this many simulated s.")
    ] = None,
    refuse_missions: Annotated[
        int, typer.Option("--refuse-missions", help="Fault: refuse the first N uploads.")
    ] = 0,
    drop_link: Annotated[
        list[str] | None,
        typer.Option("--drop-link", help="Fault T:D: the link is down from T for D s."),
    ] = None,
    garbage: Annotated[
        list[str] | None,
        typer.Option("--garbage", help="Fault T:N: N garbage datagrams at T s."),
    ] = None,
    pilot_mode: Annotated[
        list[str] | None,
        typer.Option("--pilot-mode", help="Fault T:MODE: the pilot switches to MODE at T s."),
    ] = None,
) -> None:
    """Fly simulated ArduPlanes (the project's Dubins UAV under its line-of-sight autopilot)
    behind a MAVLink endpoint, for dry runs of ``record`` without SITL. Prints a JSON report of
    what it received when it ends (Ctrl-C, SIGTERM, --duration)."""
    from sat_replay.importers.origin import parse_origin
    from sat_replay.live.sim_vehicle import SimOptions, parse_faults, run_sim_vehicle

    options = SimOptions(
        connect=connect,
        home=parse_origin(origin),
        bearing_deg=bearing,
        speed_mps=speed,
        turn_radius_m=turn_radius,
        alt_m=alt,
        vehicles=vehicles,
        rate_hz=rate,
        speedup=speedup,
        mode=mode,
        armed=not disarmed,
        wait_for_gcs=wait_for_gcs,
        duration_s=duration,
        refuse_missions=refuse_missions,
        faults=parse_faults(drop_link or [], garbage or [], pilot_mode or []),
    )
    stop = threading.Event()
    with _stop_on_signals(stop):
        report = run_sim_vehicle(options, stop)
    typer.echo(json_text(report))
    sys.stdout.flush()
