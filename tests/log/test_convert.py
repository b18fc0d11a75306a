"""Domain <-> protobuf conversions: exact round trips (hypothesis), the struct-built wire
encoders against the protobuf API, the Foxglove views, and the mission metadata JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sat_replay.errors import SatReplayError
from sat_replay.geodesy import LocalProjection
from sat_replay.log import MissionReader, MissionWriter
from sat_replay.log.config_json import config_from_json, config_to_json
from sat_replay.log.decode import decode_event, decode_fix, decode_grid_foxglove, decoder_for
from sat_replay.log.encode import DOMAIN_TYPES
from sat_replay.log.encode import Encoder as ConvertEncoder
from sat_replay.log.errors import LogError, LogWriteError, MissionConfigFormatError
from sat_replay.log.fix import fix_colour, fix_from_state
from sat_replay.log.pb import detections_pb2, truth_pb2, uav_pb2
from sat_replay.log.topics import TopicKind
from sat_replay.types import (
    Detection,
    DetectionSet,
    Event,
    GeoOrigin,
    MissionConfig,
    Plan,
    ProbabilityGrid,
    SolverStats,
    TargetTruth,
    TruthSet,
    UavState,
)
from tests.support.sample_logs import assert_identical
from tests.support.strategies import (
    detection_sets,
    domain_objects,
    events,
    grids,
    nvp_sets,
    plans,
    text,
    track_sets,
    truth_sets,
    uav_states,
)
from tests.support.synthetic_mission import SMALL

KIND_OF_TYPE = {
    t: k for k, t in DOMAIN_TYPES.items() if k not in (TopicKind.UAV_FIX, TopicKind.GRID_FOXGLOVE)
}
ENCODER = ConvertEncoder()
ANY_TIME = st.floats(allow_nan=True, allow_infinity=True)


def round_trip(obj: Any, kind: TopicKind | None = None) -> Any:
    kind = kind or KIND_OF_TYPE[type(obj)]
    return decoder_for(kind, 0)(ENCODER.encode(kind, obj))


# --- exact round trips through the protobuf bytes ------------------------------------------


@pytest.mark.parametrize(
    "strategy",
    [uav_states, detection_sets, truth_sets, track_sets, grids, nvp_sets, plans],
    ids=lambda s: s.__name__,
)
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_type_round_trips_bit_for_bit(strategy: Any, data: st.DataObject) -> None:
    """NaN, ±inf, -0.0 and extreme integers included; floats compared by their bits."""
    obj = data.draw(strategy(nan=True, t=ANY_TIME))
    assert_identical(round_trip(obj), obj)


@settings(max_examples=150, deadline=None)
@given(events(t=ANY_TIME))
def test_events_round_trip_through_foxglove_log(event: Event) -> None:
    assert_identical(round_trip(event), event)


@settings(max_examples=50, deadline=None)
@given(plans(nan=False))
def test_plans_compare_equal_after_a_round_trip(plan: Plan) -> None:
    """The domain ``==`` (NaN-aware for SolverStats), not only the bitwise comparison."""
    assert round_trip(plan) == plan


def test_plan_with_stages_and_nan_objective_round_trips() -> None:
    stats = SolverStats("time_limit", math.nan, 1.5, 7, math.nan, "gap open")
    plan = Plan(3.0, "sat", "2", (), stats, (), (("F1", math.inf),))
    back = round_trip(plan)
    assert back == plan
    assert math.isnan(back.stats.objective) and math.isnan(back.stats.gap)


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(objs=st.lists(domain_objects(nan=True), min_size=1, max_size=15))
def test_objects_written_to_a_log_read_back_identical(tmp_path: Path, objs: list[Any]) -> None:
    objs.sort(key=lambda o: o.t_s)
    path = tmp_path / "rt.mcap"
    with MissionWriter(path, SMALL.config(), chunk_size_bytes=512) as writer:
        writer.write_all(objs)
    with MissionReader(path) as reader:
        back = list(reader.messages())
    assert [type(o) for _, _, o in back] == [type(o) for o in objs]
    for (_, t_s, got), want in zip(back, objs, strict=True):
        assert_identical(got, want)
        assert t_s == round(want.t_s * 1e9) / 1e9


# --- the wire-format encoders against the protobuf API -------------------------------------


@settings(max_examples=200, deadline=None)
@given(uav_states(nan=False, t=ANY_TIME.filter(lambda t: not math.isnan(t))))
def test_uav_state_bytes_parse_to_the_api_message(state: UavState) -> None:
    api = uav_pb2.UavState(
        t_s=state.t_s,
        uav_id=state.uav_id,
        x_m=state.x_m,
        y_m=state.y_m,
        heading_rad=state.heading_rad,
        speed_mps=state.speed_mps,
        turn_rate_rps=state.turn_rate_rps,
    )
    assert uav_pb2.UavState.FromString(ENCODER.uav_state(state)) == api


@settings(max_examples=200, deadline=None)
@given(detection_sets(nan=False, t=st.floats(allow_nan=False)))
def test_detection_set_bytes_parse_to_the_api_message(ds: DetectionSet) -> None:
    api = detections_pb2.DetectionSet(t_s=ds.t_s, uav_id=ds.uav_id)
    for d in ds.detections:
        api.detections.add(target_id=d.target_id, x_m=d.x_m, y_m=d.y_m)
    assert detections_pb2.DetectionSet.FromString(ENCODER.detections(ds)) == api


@settings(max_examples=200, deadline=None)
@given(truth_sets(nan=False, t=st.floats(allow_nan=False)))
def test_truth_set_bytes_parse_to_the_api_message(ts: TruthSet) -> None:
    api = truth_pb2.TruthSet(t_s=ts.t_s)
    for g in ts.targets:
        api.targets.add(
            target_id=g.target_id, x_m=g.x_m, y_m=g.y_m, vx_mps=g.vx_mps, vy_mps=g.vy_mps
        )
    assert truth_pb2.TruthSet.FromString(ENCODER.truth(ts)) == api


local = st.floats(min_value=-1e7, max_value=1e7)


@settings(max_examples=200, deadline=None)
@given(
    st.builds(
        UavState, st.integers(0, 2**32 - 1), st.floats(0.0, 1e9), local, local, local, local, local
    )
)
def test_fix_bytes_are_the_api_location_fix_of_the_state(state: UavState) -> None:
    """The fix written beside a state is foxglove.LocationFix as the API builds it from
    fix.fix_from_state, and decodes back to exactly that GeoFix."""
    projection = LocalProjection(GeoOrigin(63.43, 10.39, 12.0))
    data = ENCODER.fix_of_state(state, projection)
    fix = fix_from_state(state, projection)
    t_ns = round(state.t_s * 1e9)
    api = LocationFix(
        frame_id="map",
        latitude=fix.latitude_deg,
        longitude=fix.longitude_deg,
        altitude=fix.altitude_m,
        heading=fix.bearing_rad,
    )
    api.timestamp.seconds, api.timestamp.nanos = divmod(t_ns, 10**9)
    api.velocity.x, api.velocity.y = fix.velocity_east_mps, fix.velocity_north_mps
    api.color.r, api.color.g, api.color.b, api.color.a = fix_colour(state.uav_id)
    parsed = LocationFix.FromString(data)
    parsed.DiscardUnknownFields()  # the sat_replay trailer (field 1000)
    assert parsed == api
    assert parsed.HasField("heading") and parsed.HasField("velocity")
    assert_identical(decode_fix(data, state.uav_id), fix)


@pytest.mark.parametrize("value", [-1, 2**32])
def test_out_of_range_uav_ids_are_refused_like_the_api_does(value: int) -> None:
    with pytest.raises(ValueError):
        uav_pb2.UavState(uav_id=value)
    with pytest.raises(ValueError):
        ENCODER.uav_state(UavState(value, 0.0, 0.0, 0.0, 0.0, 0.0))


def test_out_of_range_target_ids_are_refused() -> None:
    for value in (2**63, -(2**63) - 1):
        with pytest.raises(ValueError):
            ENCODER.truth(TruthSet(0.0, (TargetTruth(value, 0.0, 0.0, 0.0, 0.0),)))
        with pytest.raises(ValueError):
            ENCODER.detections(DetectionSet(0.0, 0, (Detection(value, 0.0, 0.0),)))


# --- foxglove views and messages from other writers ----------------------------------------


@settings(max_examples=100, deadline=None)
@given(grids(nan=False))
def test_foxglove_grid_lays_cells_out_as_the_probability_grid(grid: ProbabilityGrid) -> None:
    data = ENCODER.grid_foxglove(grid)
    fox = Grid.FromString(data)
    cells = np.frombuffer(fox.data, dtype="<f8").reshape(-1, fox.row_stride // fox.cell_stride)
    # foxglove: row-major, y-major, the corner closest to the pose at byte 0
    np.testing.assert_array_equal(cells, grid.array)
    assert (fox.pose.position.x, fox.pose.position.y) == (grid.origin_x_m, grid.origin_y_m)
    assert fox.cell_size.x == fox.cell_size.y == grid.cell_size_m
    assert [(f.name, f.offset, f.type) for f in fox.fields] == [("probability", 0, 8)]  # FLOAT64
    assert (fox.frame_id, fox.cell_stride, fox.column_count) == ("map", 8, grid.nx)
    assert fox.row_stride == 8 * grid.nx and fox.pose.orientation.w == 1.0
    assert_identical(decode_grid_foxglove(data), grid)


@pytest.mark.parametrize(
    ("level", "enum"),
    [
        ("info", Log.INFO),
        ("warning", Log.WARNING),
        ("WARN", Log.WARNING),
        ("error", Log.ERROR),
        ("debug", Log.DEBUG),
        ("fatal", Log.FATAL),
        ("notice", Log.UNKNOWN),
    ],
)
def test_event_levels_map_to_foxglove_log_levels(level: str, enum: int) -> None:
    data = ENCODER.event(Event(1.25, "replan", "hello", level))
    log = Log.FromString(data)
    assert (log.level, log.name, log.message) == (enum, "replan", "hello")
    assert (log.timestamp.seconds, log.timestamp.nanos) == (1, 250_000_000)
    assert decode_event(data).level == level


def test_foxglove_messages_without_trailer_take_their_timestamp() -> None:
    """A Log or LocationFix written by another tool (no sat_replay trailer) still decodes."""
    log = Log(level=Log.ERROR, message="m", name="n")
    log.timestamp.seconds, log.timestamp.nanos = 12, 500_000_000
    assert decode_event(log.SerializeToString()) == Event(12.5, "n", "m", "error")
    fix = LocationFix(latitude=1.0, longitude=2.0)
    fix.timestamp.seconds = 3
    got = decode_fix(fix.SerializeToString(), 4)
    assert (got.uav_id, got.t_s, got.latitude_deg, got.longitude_deg) == (4, 3.0, 1.0, 2.0)


def test_garbage_bytes_raise_a_decode_error_not_something_else() -> None:
    from sat_replay.log.decode import MessageDecodeError

    for kind in KIND_OF_TYPE.values():
        with pytest.raises(MessageDecodeError):
            decoder_for(kind, 0)(b"\xff\xff\xff\xff\xff\xff")


# --- mission configuration JSON ------------------------------------------------------------

params = st.dictionaries(
    text,
    st.one_of(st.floats(allow_nan=False), st.integers(-(2**70), 2**70), text, st.booleans()),
    max_size=6,
)


@settings(max_examples=150, deadline=None)
@given(
    scenario=text,
    seed=st.integers(-(2**70), 2**70),
    duration=st.floats(allow_nan=False),
    p=params,
    pp=params,
    software=st.dictionaries(text, text, max_size=3),
)
def test_mission_config_json_round_trips(
    scenario: str, seed: int, duration: float, p: dict, pp: dict, software: dict
) -> None:
    config = MissionConfig(
        scenario, seed, duration, "sat", "1", GeoOrigin(1.5, -2.5, 3.0), p, pp, software
    )
    back = config_from_json(config_to_json(config))
    assert back == config
    for key, value in p.items():  # ints stay ints, bools stay bools, floats keep their bits
        assert_identical(back.params[key], value)


def test_mission_json_is_plain_json_with_a_format_version() -> None:
    doc = json.loads(config_to_json(SMALL.config()))
    assert doc["format"] == "sat_replay.mission" and doc["format_version"] == 1
    assert doc["scenario"] == "sat" and doc["planner_version"] == "1.2.0"


@pytest.mark.parametrize(
    ("text_", "needle"),
    [
        ("not json", "not valid JSON"),
        ("[1, 2]", "not an object"),
        ('{"format": "sat_replay.mission"}', "format_version"),
        ('{"format": "sat_replay.mission", "format_version": 2}', "upgrade"),
        ('{"format": "sat_replay.mission", "format_version": 1, "origin": 3}', "origin"),
        ('{"a": "' + "[" * 100000 + '"}', "format"),
        ("[" * 100000, "not valid JSON"),
    ],
    ids=["text", "array", "no-version", "newer", "bad-field", "deep-string", "deep-nesting"],
)
def test_malformed_mission_json_gives_a_clear_error(text_: str, needle: str) -> None:
    with pytest.raises(MissionConfigFormatError, match=needle):
        config_from_json(text_)


def test_a_malformed_mission_json_is_a_one_line_log_error_naming_the_log() -> None:
    with pytest.raises(MissionConfigFormatError) as info:
        config_from_json('{"format": "sat_replay.mission"}', Path("f.mcap"))
    assert isinstance(info.value, LogError) and isinstance(info.value, SatReplayError)
    assert str(info.value).startswith("f.mcap: not a sat_replay mission log: mission metadata")
    assert "format_version" in info.value.reason


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("params", {"bad": [1, 2]}, "params"),
        ("scenario", 3, "'scenario' must be a JSON string"),
        ("seed", True, "'seed' must be an integer"),
        ("duration_s", "long", "'duration_s' must be a number"),
        ("software", {"x": 1}, "software values"),
    ],
)
def test_mission_json_fields_are_type_checked(key: str, value: Any, needle: str) -> None:
    doc = json.loads(config_to_json(SMALL.config()))
    doc[key] = value
    with pytest.raises(MissionConfigFormatError, match=needle):
        config_from_json(json.dumps(doc))


# --- what the writer refuses ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("obj", "needle"),
    [
        (UavState(0, -1.0, 0.0, 0.0, 0.0, 0.0), "t_s must be"),
        (UavState(0, math.nan, 0.0, 0.0, 0.0, 0.0), "t_s must be"),
        (UavState(0, math.inf, 0.0, 0.0, 0.0, 0.0), "t_s must be"),
        (UavState(-1, 0.0, 0.0, 0.0, 0.0, 0.0), "uav_id"),
        (Event(0.0, "bad \ud800 name", ""), "/events"),
        (TruthSet(0.0, (TargetTruth(2**63, 0.0, 0.0, 0.0, 0.0),)), "/truth/targets"),
    ],
    ids=["negative-time", "nan-time", "inf-time", "negative-uav", "surrogate", "huge-id"],
)
def test_writer_refuses_what_it_cannot_store(tmp_path: Path, obj: Any, needle: str) -> None:
    with MissionWriter(tmp_path / "x.mcap", SMALL.config()) as writer:
        with pytest.raises(LogWriteError, match=needle):
            writer.write_all([obj])
        writer.write_uav_state(UavState(0, 1.0, 0.0, 0.0, 0.0, 0.0))  # the log goes on
    with MissionReader(tmp_path / "x.mcap") as reader:
        assert [o.t_s for _, _, o in reader.messages()] == [1.0]


def test_generic_write_checks_topic_and_type(tmp_path: Path) -> None:
    state = UavState(3, 0.0, 0.0, 0.0, 0.0, 0.0)
    with MissionWriter(tmp_path / "x.mcap", SMALL.config()) as writer:
        writer.write("/uav/3/state", 0.0, state)
        for topic, obj, needle in [
            ("/camera", state, "not a mission-log topic"),
            ("/detections", state, "carries DetectionSet"),
            ("/uav/4/state", state, "UAV 3"),
        ]:
            with pytest.raises(LogWriteError, match=needle):
                writer.write(topic, 0.0, obj)
    with pytest.raises(LogWriteError, match="after close"):
        writer.write("/uav/3/state", 1.0, state)
