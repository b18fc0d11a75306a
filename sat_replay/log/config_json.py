"""MissionConfig <-> the JSON of the mission metadata record, which makes a log enough to
replay its mission (scenario, parameters, seed, planner name and version, origin).

Reading checks the JSON's shape (:func:`config_from_json`); what uses the values checks their
ranges (:func:`check_config_fields` for the configuration's own fields; the scenario's
parameters go through the scenario's ``Params``), so that ``info`` still shows a log that a
replay refuses.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sat_replay.errors import ParameterError
from sat_replay.log.errors import LogContentError, MissionConfigFormatError
from sat_replay.params import Params, param
from sat_replay.scenarios import fields
from sat_replay.types import GeoOrigin, MissionConfig

MISSION_METADATA_NAME = "sat_replay.mission"
"""Name of the MCAP metadata record that holds the mission configuration."""
MISSION_METADATA_KEY = "mission_json"
"""The record's one key; its value is the JSON text of the configuration."""
MISSION_FORMAT = "sat_replay.mission"
MISSION_FORMAT_VERSION = 1


def config_to_json(config: MissionConfig) -> str:
    """The JSON text of a configuration (Python's json: non-finite floats as NaN/Infinity)."""
    doc = {
        "format": MISSION_FORMAT,
        "format_version": MISSION_FORMAT_VERSION,
        "scenario": config.scenario,
        "seed": config.seed,
        "duration_s": config.duration_s,
        "planner": config.planner,
        "planner_version": config.planner_version,
        "origin": {
            "latitude_deg": config.origin.latitude_deg,
            "longitude_deg": config.origin.longitude_deg,
            "altitude_m": config.origin.altitude_m,
        },
        "params": dict(config.params),
        "planner_params": dict(config.planner_params),
        "software": dict(config.software),
        "source": config.source,
        "provenance": dict(config.provenance),
    }
    return json.dumps(doc, separators=(",", ":"))


def config_from_json(text: str, source: str | Path = "mission JSON") -> MissionConfig:
    """Parse and check the JSON written by :func:`config_to_json` (json only, no eval).

    Raises MissionConfigFormatError naming ``source`` (the log) and the field at fault.
    """
    try:
        return _config_from(text)
    except _Invalid as exc:
        raise MissionConfigFormatError(source, str(exc)) from None


class _Invalid(ValueError):
    """What is wrong with the JSON (raised and caught here only)."""


def _config_from(text: str) -> MissionConfig:
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise _Invalid(f"mission metadata is not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise _Invalid("mission metadata JSON is not an object")
    version = doc.get("format_version")
    if doc.get("format") != MISSION_FORMAT or not _is_int(version):
        raise _Invalid(
            f"mission metadata lacks format {MISSION_FORMAT!r} with an integer format_version"
        )
    if version != MISSION_FORMAT_VERSION:
        raise _Invalid(
            f"mission metadata has format_version {version}; this sat_replay reads version "
            f"{MISSION_FORMAT_VERSION} (upgrade sat_replay to read newer logs)"
        )
    origin = _field(doc, "origin", dict)
    return MissionConfig(
        scenario=_field(doc, "scenario", str),
        seed=_int_field(doc, "seed"),
        duration_s=_number_field(doc, "duration_s"),
        planner=_field(doc, "planner", str),
        planner_version=_field(doc, "planner_version", str),
        origin=GeoOrigin(
            _number_field(origin, "latitude_deg", "origin."),
            _number_field(origin, "longitude_deg", "origin."),
            _number_field(origin, "altitude_m", "origin."),
        ),
        params=_params_field(doc, "params"),
        planner_params=_params_field(doc, "planner_params"),
        software=_str_map_field(doc, "software"),
        source=_field(doc, "source", str),
        provenance=_str_map_field(doc, "provenance"),
    )


@dataclass(frozen=True)
class MissionFields(Params):
    """The ranges of a configuration's own numbers (its scenario's parameters have theirs)."""

    owner = "mission configuration"

    seed: int = fields.seed()
    duration_s: float = param(
        0.0,
        "mission length (0: an imported flight of one fix)",
        "s",
        min=0.0,
        max=fields.MAX_DURATION_S,
    )
    latitude_deg: float = fields.latitude_deg(0.0)
    longitude_deg: float = fields.longitude_deg(0.0)
    altitude_m: float = fields.altitude_m(0.0)

    def fail(self, key: str, why: str) -> None:
        name = f"origin.{key}" if key in _ORIGIN_FIELDS else key
        raise self.error(f"{self.owner} field {name!r} {why}")


_ORIGIN_FIELDS = ("latitude_deg", "longitude_deg", "altitude_m")


def check_config_fields(config: MissionConfig, source: str | Path) -> None:
    """Raise LogContentError naming ``source`` and the field when the seed, the duration or
    the origin of ``config`` is out of its range (NaN, infinite but for a live recording,
    negative, past a day...)."""
    o = config.origin
    duration_s = config.duration_s
    if config.source.startswith("live:") and duration_s == math.inf:
        duration_s = 0.0  # a live flight recorded until stopped: its end is its last message
    try:
        MissionFields(
            seed=config.seed,
            duration_s=duration_s,
            latitude_deg=o.latitude_deg,
            longitude_deg=o.longitude_deg,
            altitude_m=o.altitude_m,
        )
    except ParameterError as exc:
        raise LogContentError(source, str(exc)) from None


_JSON_NAMES: dict[type, str] = {dict: "object", str: "string"}


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _field(doc: Mapping[str, Any], key: str, kind: type, prefix: str = "") -> Any:
    value = doc.get(key)
    if not isinstance(value, kind):
        raise _Invalid(
            f"mission metadata field {prefix}{key!r} must be a JSON {_JSON_NAMES[kind]}, "
            f"got {type(value).__name__}"
        )
    return value


def _int_field(doc: Mapping[str, Any], key: str) -> int:
    value = doc.get(key)
    if not _is_int(value):
        raise _Invalid(f"mission metadata field {key!r} must be an integer")
    return int(value)  # type: ignore[arg-type]


def _number_field(doc: Mapping[str, Any], key: str, prefix: str = "") -> float:
    value = doc.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _Invalid(f"mission metadata field {prefix}{key!r} must be a number")
    return value


def _params_field(doc: Mapping[str, Any], key: str) -> dict[str, float | int | str | bool]:
    params = _field(doc, key, dict)
    for name, value in params.items():
        if not isinstance(value, int | float | str | bool):
            raise _Invalid(f"mission metadata {key}[{name!r}] must be a number, string or boolean")
    return dict(params)


def _str_map_field(doc: Mapping[str, Any], key: str) -> dict[str, str]:
    values = _field(doc, key, dict)
    if not all(isinstance(v, str) for v in values.values()):
        raise _Invalid(f"mission metadata {key} values must be strings")
    return dict(values)
