"""The live status line: vehicles with mode, arming, fix rate and link, packets, the last plan."""

from __future__ import annotations

import io
from types import SimpleNamespace

from sat_replay.geodesy import LocalProjection
from sat_replay.live.link import VehicleLink
from sat_replay.live.status import StatusBoard, StatusDisplay
from sat_replay.live.telemetry import Telemetry
from sat_replay.types import GeoOrigin, Plan, SolverStats
from tests.live.test_telemetry import heartbeat, position


def test_the_line_says_how_the_recording_goes() -> None:
    telemetry = Telemetry(LocalProjection(GeoOrigin(63.43, 10.39)))
    telemetry.handle(0.0, heartbeat(mode=10))
    telemetry.handle(9.8, position(9800, 63.43, 10.39))
    link = VehicleLink(1, 1, 3, 1, 0.0, 9.8)
    link.recent.extend(0.1 * k for k in range(50, 99))
    fake_link = SimpleNamespace(vehicle_links=lambda: [link], received=812, sent=3, bad_bytes=40)
    feed = SimpleNamespace(received=7, malformed=2)
    board = StatusBoard(fake_link, telemetry, feed)
    board.t_s = 10.0
    board.plan(Plan(9.0, "visitation", "1.0.0", (), SolverStats("optimal", wall_s=0.031)))
    line = board.line()
    for part in (
        "t    10.0 s",
        "uav 1 AUTO armed 9.8 Hz fix 0.2 s ago, link ok",
        "packets 812 in, 3 out, 40 bad bytes",
        "detections 5 (2 malformed)",
        "plan 1 at 9.0 s optimal 0.03 s",
    ):
        assert part in line, line
    link.lost = True
    assert "LINK LOST" in board.line()


def test_without_a_terminal_a_plain_line_every_ten_seconds() -> None:
    stream = io.StringIO()
    board = StatusBoard(SimpleNamespace(vehicle_links=list, received=0, sent=0, bad_bytes=0),
                        SimpleNamespace(vehicles={}, latest={}))  # fmt: skip
    with StatusDisplay(board, stream=stream) as display:
        display.tick()
        display._next_plain = 0.0
        display.tick()
    assert stream.getvalue().count("no vehicle yet") == 1
    quiet = io.StringIO()
    with StatusDisplay(board, quiet=True, stream=quiet) as display:
        display._next_plain = 0.0
        display.tick()
    assert quiet.getvalue() == ""
