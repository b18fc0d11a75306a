"""Rerun views of mission logs: one log, or several side by side, as an .rrd recording.

    from sat_replay.views import write_recording
    write_recording(["mission.mcap"], "mission.rrd")

The Rerun SDK is imported on first use of :func:`write_recording` (it takes a second or two),
so importing this package, e.g. for its entity paths, stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sat_replay.views.recording import RecordingResult, write_recording

__all__ = ["RecordingResult", "write_recording"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from sat_replay.views import recording

        return getattr(recording, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
