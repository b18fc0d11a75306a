"""The topics of a mission log and what each carries.

=========================== ==================================== =============================
topic                       protobuf schema                      domain type when read
=========================== ==================================== =============================
``/uav/<id>/state``         ``sat_replay.UavState``              ``UavState``
``/uav/<id>/fix``           ``foxglove.LocationFix``             ``GeoFix`` (sat_replay.log.fix)
``/detections``             ``sat_replay.DetectionSet``          ``DetectionSet``
``/truth/targets``          ``sat_replay.TruthSet``              ``TruthSet`` (simulation only)
``/truth/detections``       ``sat_replay.DetectionSet``          ``DetectionSet`` (simulation
                                                                 with sensor errors: each
                                                                 detection's true origin)
``/estimate/tracks``        ``sat_replay.TrackSet``              ``TrackSet``
``/estimate/grid``          ``sat_replay.ProbabilityGrid``       ``ProbabilityGrid``
``/estimate/grid/foxglove`` ``foxglove.Grid``                    ``ProbabilityGrid``
``/estimate/nvp``           ``sat_replay.NvpSet``                ``NvpSet``
``/plan``                   ``sat_replay.Plan``                  ``Plan``
``/replay/recorded_plan``   ``sat_replay.Plan``                  ``Plan`` (open-loop replays: the
                                                                 recorded plan beside each new one)
``/events``                 ``foxglove.Log``                     ``Event``
``/mavlink/raw``            ``sat_replay.MavlinkRaw``            ``MavlinkRaw`` (live links: every
                                                                 packet received or sent)
=========================== ==================================== =============================

``/uav/<id>/fix`` and ``/estimate/grid/foxglove`` are *views*: written from another topic's
message for viewers (Foxglove, Rerun), and skipped by a reader unless asked for.
``/mavlink/raw`` is *raw*: the link's bytes, read only when named.
"""

from __future__ import annotations

import re
from enum import Enum

DETECTIONS = "/detections"
TRUTH = "/truth/targets"
TRUTH_DETECTIONS = "/truth/detections"
TRACKS = "/estimate/tracks"
GRID = "/estimate/grid"
GRID_FOXGLOVE = "/estimate/grid/foxglove"
NVP = "/estimate/nvp"
PLAN = "/plan"
RECORDED_PLAN = "/replay/recorded_plan"
EVENTS = "/events"
MAVLINK_RAW = "/mavlink/raw"

_UAV_TOPIC = re.compile(r"^/uav/(0|[1-9][0-9]{0,9})/(state|fix)$")


class TopicKind(Enum):
    """What a topic carries; the value is the protobuf schema name of its messages."""

    UAV_STATE = "sat_replay.UavState"
    UAV_FIX = "foxglove.LocationFix"
    DETECTIONS = "sat_replay.DetectionSet"
    TRUTH = "sat_replay.TruthSet"
    TRACKS = "sat_replay.TrackSet"
    GRID = "sat_replay.ProbabilityGrid"
    GRID_FOXGLOVE = "foxglove.Grid"
    NVP = "sat_replay.NvpSet"
    PLAN = "sat_replay.Plan"
    EVENTS = "foxglove.Log"
    MAVLINK_RAW = "sat_replay.MavlinkRaw"

    @property
    def schema_name(self) -> str:
        return self.value

    @property
    def is_view(self) -> bool:
        """True for topics that re-state another topic's data for viewers."""
        return self in (TopicKind.UAV_FIX, TopicKind.GRID_FOXGLOVE)

    @property
    def is_raw(self) -> bool:
        """True for the link's raw bytes: bulky, and of use only to whoever asks for them."""
        return self is TopicKind.MAVLINK_RAW


_FIXED_TOPICS = {
    DETECTIONS: TopicKind.DETECTIONS,
    TRUTH: TopicKind.TRUTH,
    TRUTH_DETECTIONS: TopicKind.DETECTIONS,
    TRACKS: TopicKind.TRACKS,
    GRID: TopicKind.GRID,
    GRID_FOXGLOVE: TopicKind.GRID_FOXGLOVE,
    NVP: TopicKind.NVP,
    PLAN: TopicKind.PLAN,
    RECORDED_PLAN: TopicKind.PLAN,
    EVENTS: TopicKind.EVENTS,
    MAVLINK_RAW: TopicKind.MAVLINK_RAW,
}


def uav_state_topic(uav_id: int) -> str:
    """``/uav/<id>/state`` for a UAV id >= 0."""
    return f"/uav/{_check_uav_id(uav_id)}/state"


def uav_fix_topic(uav_id: int) -> str:
    """``/uav/<id>/fix`` for a UAV id >= 0."""
    return f"/uav/{_check_uav_id(uav_id)}/fix"


def kind_of(topic: str) -> TopicKind | None:
    """The kind of a mission-log topic, or None for a topic this format does not define."""
    kind = _FIXED_TOPICS.get(topic)
    if kind is not None:
        return kind
    match = _UAV_TOPIC.match(topic)
    if match is None:
        return None
    return TopicKind.UAV_STATE if match.group(2) == "state" else TopicKind.UAV_FIX


def uav_id_of(topic: str) -> int | None:
    """The UAV id in ``/uav/<id>/...``, or None."""
    match = _UAV_TOPIC.match(topic)
    return int(match.group(1)) if match else None


def _check_uav_id(uav_id: int) -> int:
    if not isinstance(uav_id, int) or isinstance(uav_id, bool) or not 0 <= uav_id < 2**32:
        raise ValueError(f"uav_id must be an integer in [0, 2**32), got {uav_id!r}")
    return uav_id
