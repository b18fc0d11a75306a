"""What the ArduPilot readers (:mod:`~sat_replay.importers.dataflash`,
:mod:`~sat_replay.importers.tlog`, :mod:`~sat_replay.importers.csv_dump`) share: the import
kind, pymavlink's printing silenced, the bytes of a damaged file that no record covers, the
vehicle named in the log's texts and the times of flight-mode changes."""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
from collections.abc import Iterator

import numpy as np

from sat_replay.importers.base import LogText, ModeChange, fill_times

KIND = "ardupilot"
_VEHICLE_TEXT = re.compile(
    r"(ArduPlane|ArduCopter|APM:Copter|APM:Plane|ArduRover|APM:Rover|"
    r"ArduSub|Rover|Blimp|AntennaTracker)\S*\s+V?\S+"
)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Silence what pymavlink prints: it reports corrupt bytes one line per byte, from Python
    and from its C indexer (hence the file-descriptor redirection). What was skipped is
    reported from the record coverage instead (:func:`byte_gaps`)."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = (os.dup(1), os.dup(2))
    except OSError:  # no standard streams to silence
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            yield
        return
    try:
        with open(os.devnull, "wb") as sink:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            with (
                contextlib.redirect_stdout(io.StringIO()),
                contextlib.redirect_stderr(io.StringIO()),
            ):
                yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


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
