"""``/mavlink/raw``: the struct-built encoder against the protobuf API, exact round trips through
a log, and a reader that reads the raw bytes only when asked."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sat_replay.log import MissionReader, MissionWriter, topics, wire
from sat_replay.log.decode import decode_mavlink_raw
from sat_replay.log.errors import LogWriteError
from sat_replay.log.pb import mavlink_pb2
from sat_replay.types import MavlinkRaw, UavState
from tests.support.synthetic_mission import SMALL

raw_messages = st.builds(
    MavlinkRaw,
    t_s=st.floats(0.0, 1e6, allow_nan=False),
    system_id=st.integers(0, 255),
    component_id=st.integers(0, 255),
    message_id=st.integers(0, 2**24 - 1),
    data=st.binary(max_size=300),
    bad=st.booleans(),
    sent=st.booleans(),
)


@given(raw_messages)
def test_raw_bytes_parse_to_the_api_message(raw: MavlinkRaw) -> None:
    data = wire.mavlink_raw(
        raw.t_s, raw.system_id, raw.component_id, raw.message_id, raw.data, raw.bad, raw.sent
    )
    api = mavlink_pb2.MavlinkRaw(
        t_s=raw.t_s,
        system_id=raw.system_id,
        component_id=raw.component_id,
        message_id=raw.message_id,
        data=raw.data,
        bad=raw.bad,
        sent=raw.sent,
    )
    assert mavlink_pb2.MavlinkRaw.FromString(data) == api
    assert decode_mavlink_raw(data) == raw


def test_raw_messages_are_read_only_when_named(tmp_path: Path) -> None:
    path = tmp_path / "live.mcap"
    raws = [MavlinkRaw(0.1 * k, 1, 1, k, bytes([0xFD, k]) * 3) for k in range(30)]
    raws.append(MavlinkRaw(3.5, 0, 0, 0, b"\x00garbage", bad=True))
    with MissionWriter(path, SMALL.config(), write_fix=False) as writer:
        writer.write_uav_state(UavState(1, 0.0, 1.0, 2.0, 0.0, 20.0))
        writer.write_all(raws)
    with MissionReader(path) as reader:
        assert reader.summary.topics[topics.MAVLINK_RAW] == 31
        assert [t for t, _, _ in reader.messages()] == ["/uav/1/state"]
        assert [t for t, _, _ in reader.messages(include_views=True)] == ["/uav/1/state"]
        back = [obj for _, _, obj in reader.messages([topics.MAVLINK_RAW])]
    assert back == raws


def test_raw_data_must_be_bytes(tmp_path: Path) -> None:
    with MissionWriter(tmp_path / "m.mcap", SMALL.config()) as writer:
        with pytest.raises(LogWriteError, match="must be bytes"):
            writer.write_mavlink_raw(MavlinkRaw(0.0, 1, 1, 0, "text"))  # type: ignore[arg-type]
        with pytest.raises(LogWriteError, match="uint32"):
            writer.write_mavlink_raw(MavlinkRaw(0.0, -1, 1, 0, b""))
