"""The typed parameter core (sat_replay.params): parsing of each kind, every range form, NaN and
infinities, unknown keys, one-line messages, int defaults kept as floats, and round trips."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from sat_replay.errors import ParameterError
from sat_replay.params import DIMENSIONLESS, Params, param
from sat_replay.planning.contract import PlannerParameterError, PlannerParams


@dataclass(frozen=True)
class Sample(Params):
    owner = "sample 'x'"

    length_m: float = param(2000, "a length declared with an int default", "m", min=1000, max=2200)
    rate_hz: float = param(1.0, "strictly positive", "Hz", min=0.0, min_open=True)
    share: float = param(0.5, "open both ends", DIMENSIONLESS, min=0, max=1, min_open=True,
                         max_open=True)  # fmt: skip
    margin_m: float = param(0.0, "at most 10", "m", max=10.0)
    below_m: float = param(-1.0, "strictly below 0", "m", max=0.0, max_open=True)
    never_s: float = param(math.inf, "+inf means never", "s", min=0.0, allow_inf=True)
    count: int = param(5, "a count", DIMENSIONLESS, min=0, max=100)
    uavs: int = param(3, "1 or 3", DIMENSIONLESS, choices=(1, 3))
    solver: str = param("highs", "a choice", choices=("highs", "cbc"))
    label: str = param("", "free text")
    wrap: bool = param(True, "a switch")

    def validate(self) -> None:
        if self.solver == "cbc" and not self.wrap:
            self.fail("wrap", "must be true with solver cbc")


def _refused(given: dict[str, object], key: str, match: str) -> str:
    with pytest.raises(ParameterError, match=match) as info:
        Sample.parse(given)  # type: ignore[arg-type]
    text = str(info.value)
    assert "\n" not in text and text.startswith("sample 'x'") and repr(key) in text
    return text


@pytest.mark.parametrize(
    ("raw", "value"),
    [
        *[("true", True), ("Yes", True), ("on", True), ("1", True), (True, True)],
        *[("false", False), ("NO", False), ("off", False), ("0", False), (False, False)],
    ],
)
def test_bool_parses_the_usual_spellings(raw: str | bool, value: bool) -> None:
    assert Sample.parse({"wrap": raw}).wrap is value


@pytest.mark.parametrize(
    ("key", "raw", "value"),
    [
        ("count", "12", 12),
        ("count", " 7 ", 7),
        ("count", 12.0, 12),  # a recorded 12.0 is the integer 12
        ("length_m", "1e3", 1000.0),
        ("length_m", 1500, 1500.0),
        ("solver", "cbc", "cbc"),
        ("label", 42, "42"),
    ],
)
def test_numbers_and_strings_parse_to_the_field_type(key: str, raw: object, value: object) -> None:
    got = getattr(Sample.parse({key: raw}), key)  # type: ignore[dict-item]
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize(
    ("key", "raw", "match"),
    [
        ("wrap", "maybe", "'wrap' must be true or false, got 'maybe'"),
        ("wrap", 1.0, "'wrap' must be true or false"),
        ("count", "five", "'count' must be an integer, got 'five'"),
        ("count", "2.5", "'count' must be an integer"),
        ("count", 2.5, "'count' must be an integer"),
        ("count", True, "'count' must be an integer"),
        ("count", "0x10", "'count' must be an integer"),
        ("length_m", "long", "'length_m' must be a number, got 'long'"),
        ("length_m", False, "'length_m' must be a number"),
    ],
)
def test_values_of_the_wrong_kind_are_refused(key: str, raw: object, match: str) -> None:
    _refused({key: raw}, key, match)


@pytest.mark.parametrize(
    ("key", "accepted", "refused", "rule"),
    [
        ("length_m", (1000, 2200), (999.9, 2200.1), r"in \[1000, 2200\] m"),
        ("rate_hz", (1e-9, 1e9), (0.0, -1.0), "> 0 Hz"),
        ("share", (1e-9, 0.999), (0.0, 1.0), r"in \(0, 1\)"),
        ("margin_m", (10.0, -5.0), (10.5,), "<= 10 m"),
        ("below_m", (-1e-9,), (0.0, 1.0), "< 0 m"),
        ("count", (0, 100), (-1, 101), r"in \[0, 100\]"),
        ("uavs", (1, 3), (2, 0, 4), "one of 1, 3"),
        ("solver", ("highs", "cbc"), ("gurobi", "HIGHS"), "one of highs, cbc"),
    ],
)
def test_every_range_form(
    key: str, accepted: tuple[object, ...], refused: tuple[object, ...], rule: str
) -> None:
    for value in accepted:
        assert getattr(Sample.parse({key: str(value)}), key) == Sample.spec(key).parse(value)  # type: ignore[union-attr]
    for value in refused:
        _refused({key: str(value)}, key, f"'{key}' must be {rule}, got '{value}'")
        with pytest.raises(ParameterError, match=rule):  # built in code, the same check
            Sample(**{key: Sample.spec(key).parse(value)})  # type: ignore[arg-type, union-attr]


def test_nan_is_never_a_value_and_inf_only_where_allowed() -> None:
    for key in ("length_m", "rate_hz", "margin_m", "never_s"):
        _refused({key: "nan"}, key, f"'{key}' must be a finite number, got 'nan'")
        with pytest.raises(ParameterError, match="finite"):
            Sample(**{key: math.nan})  # type: ignore[arg-type]
    _refused({"rate_hz": "inf"}, "rate_hz", "'rate_hz' must be a finite number")
    _refused({"margin_m": "-inf"}, "margin_m", "finite")
    assert Sample.parse({"never_s": "inf"}).never_s == math.inf
    _refused({"never_s": "-inf"}, "never_s", "'never_s' must be a finite number")


def test_unknown_keys_name_the_key_and_the_known_ones() -> None:
    text = _refused({"lenght_m": "1"}, "lenght_m", "has no parameter 'lenght_m'")
    assert "(known: length_m, rate_hz, share," in text


def test_rules_joining_fields_are_checked_at_construction() -> None:
    with pytest.raises(ParameterError, match="sample 'x': parameter 'wrap' must be true with"):
        Sample.parse({"solver": "cbc", "wrap": "false"})
    with pytest.raises(ParameterError, match="'wrap' must be true with solver cbc"):
        Sample.parse({"solver": "cbc"}).changed(wrap=False)


def test_int_defaults_of_float_fields_are_floats() -> None:
    spec = Sample.spec("length_m")
    assert spec is not None and spec.default == 2000.0 and type(spec.default) is float
    p = Sample()
    assert type(p.length_m) is float and type(p.count) is int
    assert type(Sample(length_m=1500).length_m) is float  # type: ignore[arg-type]
    assert Sample(length_m=1500) == Sample(length_m=1500.0)  # type: ignore[arg-type]


def test_round_trip_through_as_dict_and_strings() -> None:
    p = Sample.parse({"length_m": "1234.5", "count": "9", "uavs": "1", "wrap": "no"})
    assert Sample.parse(p.as_dict()) == p
    assert Sample.parse({k: str(v) for k, v in p.as_dict().items()}) == p
    assert dict(p) == p.as_dict() and list(p) == [s.name for s in Sample.specs()]
    assert p["count"] == 9 and "count" in p and "nope" not in p and len(p) == 11
    with pytest.raises(KeyError):
        p["nope"]


def test_parse_applies_given_values_over_a_base() -> None:
    base = Sample.parse({"count": "9", "solver": "cbc"})
    got = Sample.parse({"count": "10"}, base=base)
    assert (got.count, got.solver) == (10, "cbc")


def test_describe_lists_type_default_unit_range_and_doc() -> None:
    rows = {row["name"]: row for row in Sample.describe()}
    assert rows["length_m"] == {
        "name": "length_m",
        "type": "float",
        "default": 2000.0,
        "unit": "m",
        "valid": "in [1000, 2200] m",
        "min": 1000,
        "min_open": False,
        "max": 2200,
        "max_open": False,
        "choices": [],
        "doc": "a length declared with an int default",
    }
    assert rows["uavs"]["valid"] == "one of 1, 3" and rows["uavs"]["choices"] == [1, 3]
    assert rows["share"]["valid"] == "in (0, 1)"  # a dimensionless number shows no unit
    assert rows["wrap"]["valid"] == "true or false" and rows["label"]["valid"] == "any text"


def test_planner_params_raise_planner_parameter_errors() -> None:
    @dataclass(frozen=True)
    class Tiny(PlannerParams):
        owner = "planner 'tiny'"
        step_s: float = param(1.0, "a step", "s", min=0.0, min_open=True)

    with pytest.raises(PlannerParameterError, match="planner 'tiny': parameter 'step_s'"):
        Tiny.parse({"step_s": "0"})
    assert issubclass(PlannerParameterError, ParameterError)


def test_a_field_of_another_type_is_a_declaration_error() -> None:
    @dataclass(frozen=True)
    class Bad(Params):
        values: tuple = param((), "not a parameter type")  # type: ignore[type-arg]

    with pytest.raises(TypeError, match="bool, int, float or str"):
        Bad()
