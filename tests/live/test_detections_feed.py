"""The detection wire format, version 1: what parses, each malformed datagram with its reason,
and where a range and bearing puts a detection."""

from __future__ import annotations

import json
import math

import pytest

from sat_replay.geodesy import LocalProjection
from sat_replay.live.detections_feed import (
    FeedError,
    MalformedDatagram,
    parse_address,
    parse_datagram,
    place,
)
from sat_replay.types import GeoOrigin

HEADER = {"format": "sat_replay.detections", "version": 1, "uav_id": 2}


def datagram(**fields: object) -> bytes:
    return json.dumps({**HEADER, **fields}).encode()


def test_the_three_position_forms_and_a_covariance() -> None:
    message = parse_datagram(
        datagram(
            detections=[
                {"target_id": 1, "x_m": 10.0, "y_m": -5.5},
                {"target_id": 2, "lat_deg": 63.4, "lon_deg": 10.4},
                {"target_id": 3, "range_m": 50, "bearing_deg": 90},
            ],
            covariance_m2=[4.0, 0.5, 3.0],
        ),
        12.5,
    )
    assert message.t_s == 12.5 and message.uav_id == 2
    assert [(d.target_id, d.kind) for d in message.detections] == [
        (1, "xy"),
        (2, "geo"),
        (3, "range_bearing"),
    ]
    assert message.covariance_m2 == (4.0, 0.5, 3.0)
    assert parse_datagram(datagram(detections=[]), 0.0).detections == ()


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"\xff\xfe", "not UTF-8 JSON"),
        (b"{", "not UTF-8 JSON"),
        (b"[" * 50_000, "not UTF-8 JSON"),
        (b"[1, 2]", "not a JSON object"),
        (json.dumps({**HEADER, "version": 2, "detections": []}).encode(), "version 2"),
        (json.dumps({**HEADER, "format": "other", "detections": []}).encode(), "format 'other'"),
        (json.dumps({**HEADER, "uav_id": True, "detections": []}).encode(), "uav_id"),
        (datagram(detections={"x_m": 1}), "detections must be a list"),
        (datagram(detections=[{"x_m": 1.0, "y_m": 2.0}]), "target_id"),
        (datagram(detections=[{"target_id": 1.5, "x_m": 1.0, "y_m": 2.0}]), "target_id"),
        (datagram(detections=[{"target_id": 1, "x_m": 1.0}]), "y_m must be a finite number"),
        (datagram(detections=[{"target_id": 1, "x_m": 1, "y_m": 1, "range_m": 3}]), "one of"),
        (
            b'{"format": "sat_replay.detections", "version": 1, "uav_id": 1, "detections": '
            b'[{"target_id": 1, "x_m": NaN, "y_m": 0}]}',
            "finite",
        ),
        (datagram(detections=[{"target_id": 1, "lat_deg": 95, "lon_deg": 0}]), "latitude"),
        (datagram(detections=[{"target_id": 1, "range_m": -1, "bearing_deg": 0}]), "range_m"),
        (datagram(detections=[], covariance_m2=[1, 5, 1]), "positive semi-definite"),
        (datagram(detections=[], covariance_m2=[1, 2]), "[xx, xy, yy]"),
        (
            datagram(detections=[{"target_id": k, "x_m": 0, "y_m": 0} for k in range(1001)]),
            "at most",
        ),
    ],
    ids=[
        "not-utf8",
        "truncated",
        "deep",
        "a-list",
        "version",
        "format",
        "uav-bool",
        "detections-dict",
        "no-target",
        "float-target",
        "half-position",
        "two-forms",
        "nan",
        "latitude",
        "negative-range",
        "covariance",
        "covariance-size",
        "too-many",
    ],
)
def test_malformed_datagrams_say_why(data: bytes, reason: str) -> None:
    with pytest.raises(MalformedDatagram, match=reason.replace("[", r"\[").replace("]", r"\]")):
        parse_datagram(data, 0.0)


def test_range_and_bearing_from_the_uav() -> None:
    projection = LocalProjection(GeoOrigin(78.9, 11.9))
    message = parse_datagram(
        datagram(detections=[{"target_id": 1, "range_m": 100.0, "bearing_deg": 0.0}]), 0.0
    )
    (d,) = message.detections
    assert place(d, projection, None) is None  # no UAV position yet
    x, y = place(d, projection, (0.0, 0.0)) or (math.nan, math.nan)
    assert (x, y) == pytest.approx((0.0, 100.0), abs=1e-6)  # true north at the origin
    x, y = place(d, projection, (2000.0, 0.0)) or (math.nan, math.nan)
    assert math.hypot(x - 2000.0, y) == pytest.approx(100.0)
    assert x < 2000.0  # east of the central meridian, true north leans to grid west


def test_only_udp_addresses() -> None:
    assert parse_address("udp://127.0.0.1:14600") == ("127.0.0.1", 14600)
    for bad in ("tcp://127.0.0.1:1", "udp://127.0.0.1", "udp://:5", "127.0.0.1:5", "udp://h:x"):
        with pytest.raises(FeedError, match="udp://HOST:PORT"):
            parse_address(bad)
