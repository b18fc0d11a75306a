"""Guidance's rules, packet by packet against a stand-in link: what is sent when, a refusal sent
again, and the pilot's mode change stopping guidance whatever it was doing."""

from __future__ import annotations

import math
from typing import Any

import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.live.fence import Fence
from sat_replay.live.guidance import REDELIVER_AFTER_S, Guidance
from sat_replay.types import Event, GeoOrigin, Plan, SolverStats, UavPlan, Waypoint
from tests.live.test_telemetry import heartbeat, mavlink, packet, position

FBWA, AUTO, MANUAL = 5, 10, 0


class StandInLink:
    """What guidance needs of a link: an encoder, a way to send, and to emit events."""

    def __init__(self) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.sent: list[Any] = []
        self.events: list[Event] = []

    def send(self, message: Any, t_s: float | None = None) -> None:
        self.sent.append(message)

    def emit(self, t_s: float, event: Event) -> None:
        self.events.append(event)

    def emit_autopilot(self, t_s: float, event: Any) -> None:
        pass

    def types(self) -> list[str]:
        sent, self.sent = self.sent, []
        return [m.get_type() for m in sent]


@pytest.fixture
def guided() -> tuple[Guidance, StandInLink]:
    link = StandInLink()
    square = ((-5000.0, -5000.0), (5000.0, -5000.0), (5000.0, 5000.0), (-5000.0, 5000.0))
    guidance = Guidance(
        link,  # type: ignore[arg-type]
        LocalProjection(GeoOrigin(63.43, 10.39)),
        Fence("the square", square),
        alt_m=100.0,
    )
    guidance.on_message(0.0, heartbeat(mode=FBWA))
    guidance.on_message(0.0, position(0, 63.43, 10.39))
    return guidance, link


def plan(t_s: float) -> Plan:
    uav = UavPlan(1, (Waypoint(500.0, 0.0, 30.0, 2), Waypoint(900.0, 100.0)))
    return Plan(t_s, "test", "1", (uav,), SolverStats("optimal"))


def ack(result: int) -> Any:
    return packet(1, "mission_ack", 255, 190, result, 0)


def upload(guidance: Guidance, link: StandInLink, t_s: float, result: int = 0) -> list[str]:
    """Answer an upload as ArduPlane does; what guidance sent."""
    guidance.poll(t_s)
    sent = link.types()
    assert sent == ["MISSION_COUNT"]
    for seq in range(sent and link_count(guidance)):
        guidance.on_message(t_s, packet(1, "mission_request_int", 255, 190, seq, 0))
    guidance.on_message(t_s, ack(result))
    return sent + link.types()


def link_count(guidance: Guidance) -> int:
    return len(guidance.vehicles[1].items)


def test_a_plan_goes_up_and_the_vehicle_into_auto(guided: tuple[Guidance, StandInLink]) -> None:
    guidance, link = guided
    assert guidance.submit(plan(1.0)) == []
    sent = upload(guidance, link, 1.0)
    assert sent[0] == "MISSION_COUNT" and sent.count("MISSION_ITEM_INT") == link_count(guidance)
    assert sent[-2:] == ["MISSION_SET_CURRENT", "COMMAND_LONG"]
    guidance.on_message(1.5, heartbeat(mode=AUTO))
    assert guidance.vehicles[1].state == "active"
    assert [e.name for e in link.events].count("guidance_engaged") == 1


def test_a_refusal_is_sent_again_later(guided: tuple[Guidance, StandInLink]) -> None:
    guidance, link = guided
    guidance.submit(plan(1.0))
    upload(guidance, link, 1.0, result=14)  # MAV_MISSION_DENIED
    assert any("MAV_MISSION_DENIED" in e.message for e in link.events)
    guidance.on_message(2.0, heartbeat(mode=MANUAL))  # not engaged yet: the pilot's business
    guidance.poll(1.0 + REDELIVER_AFTER_S - 0.1)
    assert link.types() == []
    guidance.poll(1.0 + REDELIVER_AFTER_S)
    assert "guidance_retry" in [e.name for e in link.events]
    guidance.poll(1.0 + REDELIVER_AFTER_S + 0.1)
    assert link.types() == ["MISSION_COUNT"]


def test_the_pilots_mode_stops_guidance_even_between_uploads(
    guided: tuple[Guidance, StandInLink],
) -> None:
    guidance, link = guided
    guidance.submit(plan(1.0))
    upload(guidance, link, 1.0)
    guidance.on_message(1.5, heartbeat(mode=AUTO))
    guidance.submit(plan(20.0))
    upload(guidance, link, 20.0, result=14)  # the second plan refused: waiting to send again
    guidance.on_message(21.0, heartbeat(mode=FBWA))  # the pilot takes over
    assert guidance.vehicles[1].state == "stopped"
    guidance.submit(plan(22.0))
    for t_s in (22.0, 20.0 + REDELIVER_AFTER_S + 1.0, 40.0):
        guidance.poll(t_s)
    assert link.types() == [], "nothing is sent once the pilot took over"
    guidance.on_message(41.0, heartbeat(mode=AUTO))  # handed back
    assert [e.name for e in link.events][-1] == "guidance_resumed"
    guidance.poll(41.0)
    assert link.types() == ["MISSION_COUNT"]


def test_nothing_goes_to_a_disarmed_or_low_vehicle(guided: tuple[Guidance, StandInLink]) -> None:
    guidance, link = guided
    guidance.on_message(0.5, heartbeat(mode=FBWA, armed=False))
    guidance.submit(plan(1.0))
    guidance.poll(1.0)
    assert link.types() == [] and link.events[-1].name == "guidance_waiting"
    low = Guidance(
        link,  # type: ignore[arg-type]
        guidance.projection,
        Fence("f", guidance.fence.polygon_m, min_alt_m=150.0),
    )
    low.on_message(0.0, heartbeat(mode=FBWA))
    low.on_message(0.0, position(0, 63.43, 10.39))  # 100 m up
    low.submit(plan(1.0))
    low.poll(1.0)
    assert link.types() == [] and "below the minimum altitude 150 m" in link.events[-1].message
    assert math.isfinite(low.vehicles[1].relative_alt_m)


def test_a_plan_outside_the_fence_is_refused_when_it_may_go(
    guided: tuple[Guidance, StandInLink],
) -> None:
    guidance, link = guided
    outside = UavPlan(1, (Waypoint(6000.0, 0.0),))
    guidance.submit(Plan(1.0, "test", "1", (outside,), SolverStats("optimal")))
    guidance.poll(1.0)
    assert link.types() == [] and guidance.refused == 1
    assert (
        link.events[-1].name == "guidance_refused"
        and "outside the square" in link.events[-1].message
    )
