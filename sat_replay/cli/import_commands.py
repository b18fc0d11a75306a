"""``sat-replay import KIND FILE --out LOG.mcap``: a real autopilot log -> a mission log."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text
from sat_replay.importers import KINDS, POSITION_SOURCES, read_flight, write_mission
from sat_replay.importers.base import DEFAULT_MAX_SPEED_MPS, crop
from sat_replay.importers.errors import ImportOptionError, UnknownKindError
from sat_replay.importers.options import check_import_options, target_inputs
from sat_replay.importers.origin import parse_origin
from sat_replay.outputs import check_output


@app.command("import")
def import_command(
    kind: Annotated[str, typer.Argument(help=f"Log kind: {', '.join(KINDS)}.")],
    file: Annotated[
        Path,
        typer.Argument(
            help="The log: ArduPilot .bin, .tlog or mavlogdump GPS .csv (the POS .csv beside "
            "it is found), or a PX4 .ulg."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help="Mission log to write (.mcap).")],
    origin: Annotated[
        str | None,
        typer.Option(
            "--origin", help="Local frame origin LAT,LON[,ALT] (default: the first valid fix)."
        ),
    ] = None,
    targets: Annotated[
        str | None,
        typer.Option(
            "--targets",
            help="Virtual targets: a scenario name (e.g. ny-alesund) or a CSV/JSON file of "
            "id,x,y,vx,vy in the local frame.",
        ),
    ] = None,
    fov: Annotated[
        float | None,
        typer.Option(
            "--fov", help="FOV radius of the simulated sensor, m (default: the target set's)."
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of the targets and the sensor noise.")
    ] = 0,
    position: Annotated[
        str,
        typer.Option(
            "--position",
            help="Position source: gps (receiver fixes) or nav (the autopilot's estimate: POS, "
            "GLOBAL_POSITION_INT, vehicle_global_position).",
        ),
    ] = "gps",
    max_speed: Annotated[
        float,
        typer.Option("--max-speed", help="Fix-to-fix speed (m/s) above which a fix is a jump."),
    ] = DEFAULT_MAX_SPEED_MPS,
    start: Annotated[
        float, typer.Option("--start", help="Import from this many s after the first valid fix.")
    ] = 0.0,
    end: Annotated[
        float | None,
        typer.Option("--end", help="Import up to this many s after the first valid fix."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Import a real flight into a mission log (UAV track, modes, mission items) and optionally
    fly virtual targets under it, as the Ny-Ålesund trial did (3.7)."""
    if kind not in KINDS:
        raise UnknownKindError(kind, KINDS)
    if position not in POSITION_SOURCES:
        raise ImportOptionError("--position", f"must be one of {', '.join(POSITION_SOURCES)}")
    geo_origin = parse_origin(origin) if origin is not None else None
    check_import_options(start_s=start, end_s=end, targets=targets, fov_radius_m=fov, seed=seed)
    check_output(out, [file, *target_inputs(targets)], what="--out")
    flight = read_flight(kind, file, position_source=position, max_speed_mps=max_speed)
    if start != 0.0 or end is not None:
        try:
            flight = crop(flight, start, math.inf if end is None else end)
        except ValueError as exc:
            raise ImportOptionError("--start/--end", str(exc)) from None
    summary = write_mission(
        flight,
        out,
        origin=geo_origin,
        targets=targets,
        fov_radius_m=fov,
        seed=seed,
        max_speed_mps=max_speed,
    ).as_dict()
    if as_json:
        typer.echo(json_text(summary))
    else:
        typer.echo("\n".join(summary_lines(summary)))
        for line in summary["warnings"]:
            typer.echo(f"warning: {line}", err=True)


def summary_lines(s: dict[str, Any]) -> list[str]:
    """The human-readable import summary."""
    dropped = ", ".join(f"{k} {v}" for k, v in s["dropped_by_reason"].items()) or "none"
    lat, lon, alt = s["origin"]
    lines = [
        f"imported {s['log_format']} {Path(s['input']).name}"
        + (f" ({s['vehicle']})" if s["vehicle"] else "")
        + f" -> {s['out']}",
        f"fixes ({s['position_source']}): {s['fixes_kept']} kept of {s['fixes_read']} read, "
        f"{s['fixes_dropped']} dropped ({dropped})",
        f"duration {s['duration_s']:.1f} s, distance {s['distance_m']:.1f} m",
        f"origin {lat:.7f}, {lon:.7f}, {alt:.1f} m",
        "heading from " + ", ".join(f"{k} {v}" for k, v in s["heading_sources"].items()),
        f"{s['messages']} messages written, {s['events']} events",
    ]
    lines += [f"skipped: {line}" for line in s["skipped"]]
    lines += [f"note: {line}" for line in s["notes"]]
    t = s["targets"]
    if t:
        by_target = ", ".join(f"{k}: {v}" for k, v in t["detections_by_target"].items())
        lines.append(
            f"targets {t['spec']}: {t['count']} (scale {t['scale']:.3g}), {t['scans']} scans, "
            f"{t['detections']} detections ({by_target})"
        )
    return lines
