"""MissionEnd <-> the log's ``sat_replay.mission_end`` metadata record: how the mission ended.

The record is written once, after the last message and before the summary, with four string
values::

    cut_short   "true" or "false"
    t_s         the mission time the loop reached, s (e.g. "439.0")
    duration_s  the planned duration, s (e.g. "600.0"; "inf" for a recording without end)
    reason      the signal that stopped it ("SIGINT", "SIGTERM", "SIGHUP"), or why the recorder
                ended the log itself; "" for a mission that ran its course

A record that does not read as above is reported and ignored: the log's end is then judged from
its summary and its last message time (:func:`sat_replay.log.recovery.inspect`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from sat_replay.types import MissionEnd

MISSION_END_NAME = "sat_replay.mission_end"
"""Name of the MCAP metadata record that says how the mission ended."""
_KEYS = ("cut_short", "t_s", "duration_s", "reason")
_MAX_REASON = 200


def mission_end_to_metadata(end: MissionEnd) -> dict[str, str]:
    return {
        "cut_short": "true" if end.cut_short else "false",
        "t_s": repr(float(end.t_s)),
        "duration_s": repr(float(end.duration_s)),
        "reason": end.reason,
    }


def mission_end_from_metadata(values: Mapping[str, str]) -> MissionEnd:
    """Parse the record's values; raises ValueError naming the field at fault."""
    missing = [k for k in _KEYS if k not in values]
    if missing:
        raise ValueError(f"{MISSION_END_NAME} lacks {', '.join(missing)}")
    flag = values["cut_short"]
    if flag not in ("true", "false"):
        raise ValueError(f"{MISSION_END_NAME} cut_short must be true or false, got {flag[:20]!r}")
    t_s = _seconds(values, "t_s", allow_inf=False)
    duration_s = _seconds(values, "duration_s", allow_inf=True)
    reason = values["reason"]
    if len(reason) > _MAX_REASON or not reason.isprintable():
        raise ValueError(f"{MISSION_END_NAME} reason is not a short line of text")
    return MissionEnd(flag == "true", t_s, duration_s, reason)


def _seconds(values: Mapping[str, str], key: str, allow_inf: bool) -> float:
    text = values[key]
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{MISSION_END_NAME} {key} is not a number: {text[:20]!r}") from None
    if math.isnan(value) or value < 0 or (math.isinf(value) and not allow_inf):
        raise ValueError(f"{MISSION_END_NAME} {key} must be a time >= 0, got {text[:20]!r}")
    return value
