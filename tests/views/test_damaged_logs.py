"""``view`` of damaged logs: a message whose channel's record is lost is skipped and counted,
never a crash."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

from sat_replay.log import MissionReader
from sat_replay.types import DetectionSet, Event, UavState
from sat_replay.views.mission_data import load_mission
from sat_replay.views.recording import write_recording
from tests.support.synthetic_mission import SMALL, write_mission

_CHANNEL = 0x04


def _cut_log_without_the_events_channel(path: Path) -> int:
    """A log cut short (no summary) whose /events Channel record is damaged (its topic
    length runs past the record), with no view topics: every channel it still knows is read.
    Returns how many events it holds."""
    objects: list[Any] = [UavState(0, k * 0.1, float(k), 0.0, 0.0, 20.0) for k in range(300)]
    events = [Event(k * 1.0, "replan", f"event {k}") for k in range(1, 25)]
    objects += events + [DetectionSet(k * 0.1, 0, ()) for k in range(300)]
    objects.sort(key=lambda o: o.t_s)
    write_mission(path, SMALL, objects, chunk_size_bytes=2000, write_fix=False)
    data = bytearray(path.read_bytes())
    pos = 8
    while True:
        opcode, length = struct.unpack_from("<BQ", data, pos)
        body = bytes(data[pos + 9 : pos + 9 + length])
        if opcode == _CHANNEL and b"/events" in body:
            break
        pos += 9 + length
    data[pos + 9 + 4 : pos + 9 + 8] = struct.pack("<I", 0xFFFF)  # the topic's length
    path.write_bytes(bytes(data[: len(data) * 3 // 4]))
    return len(events)


def test_view_skips_messages_of_a_channel_whose_record_is_lost(tmp_path: Path) -> None:
    """This once raised KeyError: the reader met messages of a channel it had no record of."""
    log = tmp_path / "cut.mcap"
    events = _cut_log_without_the_events_channel(log)
    with MissionReader(log) as reader:
        assert "/events" not in reader.topics and not reader.summary.complete
        states = sum(1 for _ in reader.messages(include_views=True))
        skipped = reader.unknown_channel_messages
    assert states > 0 and 0 < skipped <= events
    data = load_mission(log)
    assert data.skipped_messages == skipped and data.events == []
    result = write_recording([log], tmp_path / "cut.rrd")
    assert any(f"{skipped} messages skipped" in note for note in result.notes)
