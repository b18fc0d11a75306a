"""``sat-replay view``: mission logs -> a Rerun recording (.rrd), optionally opened in a viewer."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from sat_replay.cli.app import app
from sat_replay.cli.json_output import json_text


@app.command("view")
def view_command(
    logs: Annotated[
        list[Path], typer.Argument(help="Mission log(s) (.mcap); two or more are compared.")
    ],
    rrd: Annotated[Path, typer.Option("--rrd", help="Recording to write (.rrd).")],
    name: Annotated[
        list[str] | None,
        typer.Option("--name", help="Entity root per log, in order (default: a, b, ...)."),
    ] = None,
    spawn: Annotated[bool, typer.Option("--spawn", help="Open it in a Rerun viewer.")] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was written as JSON.")
    ] = False,
) -> None:
    """Convert mission logs into a Rerun recording on the mission-time timeline.

    One log gives the mission's area, UAVs, targets, tracks, probability map, plans, NVP
    deadlines, scores and events; several logs of the same mission (a replay and its original)
    go side by side under their own roots.
    """
    from sat_replay.views.recording import write_recording

    result = write_recording(logs, rrd, names=name or None, spawn=spawn)
    summary = {
        "rrd": str(result.rrd_path),
        "read_s": round(result.read_s, 3),
        "log_s": round(result.log_s, 3),
        "missions": [
            {
                "root": m.root or "/",
                "log": m.log,
                "uav_states": m.uav_states,
                "tracks": m.tracks,
                "plans": m.plans,
            }
            for m in result.missions
        ],
        "notes": list(result.notes),
    }
    if as_json:
        typer.echo(json_text(summary))
        return
    for note in result.notes:
        typer.echo(f"note: {note}", err=True)
    typer.echo(
        f"wrote {result.rrd_path} ({len(result.missions)} mission(s), "
        f"{result.seconds:.1f} s); open it with: rerun {result.rrd_path}"
    )
