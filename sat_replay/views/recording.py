"""Mission logs -> one Rerun recording (.rrd) on the ``mission_time`` duration timeline.

:func:`write_recording` is the entry point (``sat-replay view``, and ``--rrd`` of simulate and
replay). Each log is read once (:mod:`mission_data`), then every layer is logged under the
mission's root: bulk data with ``send_columns`` (one call per entity over the whole timeline),
static geometry once. The layers: :mod:`layer_world` (frame, area, cells, heat map),
:mod:`layer_uav`, :mod:`layer_targets`, :mod:`layer_plans`, :mod:`layer_nvp`,
:mod:`layer_metrics`; the paths are in :mod:`entities`, the layout in :mod:`blueprint`.

North up: a 2D view draws y down (the image convention; not configurable in Rerun 0.41), so
``world`` carries a static Transform3D with scale (1, -1, 1). Logged values stay in the
project's frame (x east, y north); only the display is flipped.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import rerun as rr

from sat_replay.errors import SatReplayError
from sat_replay.outputs import OutputError, atomic_output
from sat_replay.views.blueprint import MissionLayout, build_blueprint
from sat_replay.views.compare import comparison_notes, mission_roots
from sat_replay.views.context import LogContext
from sat_replay.views.entities import MissionPaths
from sat_replay.views.layer_metrics import log_events, log_scores
from sat_replay.views.layer_nvp import log_nvp
from sat_replay.views.layer_plans import log_plans
from sat_replay.views.layer_targets import log_tracks, log_truth
from sat_replay.views.layer_uav import log_uavs
from sat_replay.views.layer_world import log_frame, log_grid
from sat_replay.views.mission_data import (
    MissionData,
    geodetic_projection,
    load_mission,
    mission_area,
)
from sat_replay.views.rrd_path import check_rrd_path

APPLICATION_ID = "sat_replay"

VIEWER_ENV = {"RERUN_ANALYTICS": "0", "CI": "1"}
"""Environment of a spawned viewer. Only the viewer collects usage analytics (writing an .rrd
sends nothing), and the 0.41 viewer reads no RERUN_ANALYTICS variable: its pipeline is off
when its config says so (``rerun analytics disable``) or when ``CI`` is set, so the viewer is
started with ``CI=1``; RERUN_ANALYTICS=0 is kept for the project's convention."""

LAYERS = (
    log_frame,
    log_grid,
    log_uavs,
    log_truth,
    log_tracks,
    log_plans,
    log_nvp,
    log_scores,
    log_events,
)


class RecordingError(SatReplayError):
    """The recording cannot be written (no log, bad output path)."""


@dataclass(frozen=True)
class MissionCounts:
    """The messages of one mission that went into the recording (time points per layer)."""

    root: str
    log: str
    uav_states: dict[int, int]
    truth: int
    detections: int
    tracks: int
    grids: int
    nvp: int
    plans: int
    events: int

    @classmethod
    def of(cls, root: str, data: MissionData) -> MissionCounts:
        return cls(
            root=root,
            log=str(data.path),
            uav_states={i: len(s.t_s) for i, s in data.uavs.items()},
            truth=len(data.truth),
            detections=len(data.detections),
            tracks=len(data.tracks),
            grids=len(data.grids),
            nvp=len(data.nvp),
            plans=len(data.plans),
            events=len(data.events),
        )


@dataclass(frozen=True)
class RecordingResult:
    """What :func:`write_recording` wrote, and how long it took (s: reading, logging)."""

    rrd_path: Path
    missions: tuple[MissionCounts, ...]
    read_s: float
    log_s: float
    notes: tuple[str, ...] = ()
    """What was not shown of each log (:attr:`MissionData.notes`), and what differs between
    compared missions (:func:`compare.comparison_notes`)."""

    @property
    def seconds(self) -> float:
        return self.read_s + self.log_s


def write_recording(
    logs: Sequence[str | Path],
    rrd_path: str | Path,
    names: Sequence[str] | None = None,
    *,
    spawn: bool = False,
) -> RecordingResult:
    """Convert mission logs into one .rrd recording with its default blueprint.

    One log: its entities sit at the root (``/world/...``) unless ``names`` gives it one. Two or
    more: each under ``/a``, ``/b``, ... or ``/<name>`` (:func:`compare.mission_roots`), on the
    shared ``mission_time`` timeline and shown side by side. ``spawn`` then opens the file in
    a Rerun viewer. Raises SatReplayError (naming the file) for a log that cannot be read or an
    output that cannot be written.
    """
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    if not logs:
        raise RecordingError("no mission log given")
    rrd = Path(rrd_path)
    try:
        check_rrd_path(rrd, [Path(p) for p in logs])
    except OutputError as exc:
        raise RecordingError(str(exc)) from None
    roots = mission_roots(len(logs), names)
    started = time.perf_counter()
    missions = [load_mission(path) for path in logs]
    read_s = time.perf_counter() - started
    contexts = []
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.set_log_tick_enabled(False)  # mission_time is the only timeline
    rec.set_log_time_enabled(False)
    for data, root in zip(missions, roots, strict=True):
        paths = MissionPaths(root)
        contexts.append(LogContext(rec, data, paths, mission_area(data)))
    with atomic_output(rrd, [Path(p) for p in logs], what="--rrd") as partial:
        try:
            rec.save(partial, default_blueprint=build_blueprint([_layout(c) for c in contexts]))
        except (OSError, RuntimeError) as exc:
            raise RecordingError(f"{rrd}: cannot write the recording ({exc})") from None
        rec.send_recording_name(" vs ".join(Path(p).stem for p in logs))
        for ctx in contexts:
            for layer in LAYERS:
                layer(ctx)
        rec.flush()
        rec.disconnect()
    log_s = time.perf_counter() - started - read_s
    if spawn:
        spawn_viewer(rrd)
    counts = tuple(MissionCounts.of(c.paths.root, c.data) for c in contexts)
    notes = tuple(n for m in missions for n in m.notes)
    notes += tuple(comparison_notes([m.config for m in missions]))
    return RecordingResult(rrd, counts, read_s, log_s, notes)


def _layout(ctx: LogContext) -> MissionLayout:
    label = ctx.paths.root.lstrip("/") or ctx.data.path.stem
    has_geo = geodetic_projection(ctx.data) is not None and bool(ctx.data.uavs)
    return MissionLayout(ctx.paths, ctx.area, tuple(ctx.data.uavs), has_geo, label)


def spawn_viewer(rrd_path: Path) -> subprocess.Popen[bytes]:
    """Open ``rrd_path`` in a Rerun viewer: a detached process, analytics off (VIEWER_ENV)."""
    return subprocess.Popen(
        [sys.executable, "-m", "rerun", str(rrd_path)],
        env={**os.environ, **VIEWER_ENV},
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
