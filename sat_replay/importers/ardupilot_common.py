"""What the ArduPilot readers (:mod:`~sat_replay.importers.dataflash`,
:mod:`~sat_replay.importers.tlog`, :mod:`~sat_replay.importers.csv_dump`) share: the import
kind, the bytes of a damaged file that no record covers, the vehicle named in the log's texts
and the times of flight-mode changes (pymavlink's printing is silenced by
:func:`~sat_replay.importers.library_output.quiet`)."""

from __future__ import annotations

import re

import numpy as np

from sat_replay.importers.base import LogText, ModeChange, fill_times

KIND = "ardupilot"
_VEHICLE_TEXT = re.compile(
    r"(ArduPlane|ArduCopter|APM:Copter|APM:Plane|ArduRover|APM:Rover|"
    r"ArduSub|Rover|Blimp|AntennaTracker)\S*\s+V?\S+"
)


def byte_gaps(starts: np.ndarray, lengths: np.ndarray, size: int) -> tuple[int, int, int, int]:
    """Bytes of [0, size) covered by no record [start, start + length): (bytes, places, first
    place, bytes of a record cut off by the end of the file)."""
    if len(starts) == 0:
        return size, 1 if size else 0, 0, 0
    order = np.argsort(starts, kind="stable")
    s, ln = starts[order], lengths[order]
    ends = s + ln
    cut = int(max(0, ends[-1] - size))
    reach = np.maximum.accumulate(ends)
    holes_start = np.concatenate([[0], reach[:-1]])
    holes = np.clip(s - holes_start, 0, None)
    gap_bytes = int(holes.sum())
    places = int(np.count_nonzero(holes))
    first = int(holes_start[np.flatnonzero(holes)[0]]) if places else 0
    if reach[-1] < size:
        gap_bytes += size - int(reach[-1])
        places += 1
        if places == 1:
            first = int(reach[-1])
    return gap_bytes, places, first, cut


def gap_notes(what: str, size: int, gaps: tuple[int, int, int, int]) -> list[str]:
    gap_bytes, places, first, cut = gaps
    notes = []
    if cut:
        notes.append(
            f"the file ends inside a {what} record ({cut} bytes missing): that record is skipped"
        )
    if gap_bytes:
        notes.append(
            f"{gap_bytes} bytes that are no {what} record skipped ({places} place(s), "
            f"the first at byte {first} of {size})"
        )
    return notes


def vehicle_from(texts: list[LogText]) -> str:
    for text in texts:
        match = _VEHICLE_TEXT.search(text.text)
        if match:
            return match.group(0)
    return ""


def fill_mode_times(modes: tuple[ModeChange, ...]) -> tuple[ModeChange, ...]:
    times = fill_times([m.boot_s for m in modes])
    return tuple(ModeChange(t, m.name, m.number) for t, m in zip(times, modes, strict=True))
