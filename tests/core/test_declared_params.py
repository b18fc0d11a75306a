"""Every installed planner's and every scenario's parameters: valid defaults, a doc and a unit
for every field, every range enforced with one line naming the key, light modules, and a
recorded configuration that parses back to the same parameters."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sat_replay.errors import ParameterError
from sat_replay.log.config_json import config_from_json, config_to_json
from sat_replay.mission.run import prepare, resolve_planner_params
from sat_replay.mission.world import rng_stream
from sat_replay.params import Params, ParamSpec
from sat_replay.planning import registry
from sat_replay.scenarios import SCENARIOS

PLANNERS = {f"{info.name}@{info.version}": factory for info, factory in registry.installed()}
DECLARED: dict[str, type[Params]] = {
    **{f"planner-{name}": factory.Params for name, factory in PLANNERS.items()},
    **{f"scenario-{name}": s.params_type for name, s in SCENARIOS.items()},
}
HEAVY = ("casadi", "highspy", "pulp", "scipy")


def _bad_values(spec: ParamSpec) -> list[str]:
    """Values just outside the field's declared range (NaN for every float)."""
    if spec.kind is bool:
        return ["maybe"]
    if spec.kind is str:
        return ["not-a-choice"] if spec.choices else []
    bad = ["nan"] if spec.kind is float else ["1.5"]
    if spec.choices:
        bad += [str(v) for v in range(-1, int(max(spec.choices)) + 2) if v not in spec.choices]
    if spec.min is not None:
        bad.append(repr(spec.min if spec.min_open else spec.min - 1))
    if spec.max is not None:
        bad.append(repr(spec.max if spec.max_open else spec.max + 1))
    return bad


@pytest.mark.parametrize("params_type", DECLARED.values(), ids=DECLARED.keys())
def test_defaults_are_valid(params_type: type[Params]) -> None:
    assert params_type() == params_type.parse({})
    assert params_type.parse(params_type().as_dict()) == params_type()


@pytest.mark.parametrize("params_type", DECLARED.values(), ids=DECLARED.keys())
def test_every_field_has_a_doc_a_unit_and_a_range(params_type: type[Params]) -> None:
    assert params_type.specs(), "no parameters declared"
    for spec in params_type.specs():
        assert spec.doc.strip() and "\n" not in spec.doc, f"{spec.name}: a one-line doc"
        if spec.kind in (int, float):
            assert spec.unit, f"{spec.name}: a unit, or DIMENSIONLESS on purpose"
            has_range = spec.choices or (spec.min is not None and spec.max is not None)
            assert has_range, f"{spec.name}: bounded on both sides"
        if spec.kind is str:
            assert spec.choices, f"{spec.name}: a string parameter lists its choices"


@pytest.mark.parametrize("params_type", DECLARED.values(), ids=DECLARED.keys())
def test_out_of_range_values_are_refused_naming_the_key(params_type: type[Params]) -> None:
    for spec in params_type.specs():
        for raw in _bad_values(spec):
            with pytest.raises(ParameterError) as info:
                params_type.parse({spec.name: raw})
            text = str(info.value)
            assert "\n" not in text, text
            assert text.startswith(params_type.owner) and repr(spec.name) in text, text


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_a_recorded_config_parses_back_to_the_same_parameters(name: str) -> None:
    base = name.partition("@")[0]
    scenario = next((s for s in SCENARIOS.values() if s.default_planner == base), SCENARIOS["sat"])
    mission = prepare(scenario.name, name, 3, {}, {}, 20.0)
    back = config_from_json(config_to_json(mission.config))
    params_type = PLANNERS[name].Params
    assert params_type.parse(back.planner_params) == mission.planner.params  # type: ignore[attr-defined]
    assert dict(back.planner_params) == dict(mission.config.planner_params)
    assert scenario.resolve(back.params).as_dict() == dict(mission.config.params)
    assert back.params == mission.config.params


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_scenario_suggestions_fit_the_planners(scenario: str) -> None:
    """Every suggested planner parameter is one some planner takes, in that planner's range."""
    spec = SCENARIOS[scenario]
    world = spec.build(spec.resolve({}), rng_stream(0, "world"))
    for factory in PLANNERS.values():
        resolve_planner_params(factory.Params, world.planner_params, {})
    taken = {s.name for factory in PLANNERS.values() for s in factory.Params.specs()}
    assert set(world.planner_params) <= taken


def test_parameter_modules_do_not_load_the_solvers() -> None:
    """`sat-replay planners` reads the parameters; their modules stay light."""
    modules = sorted(
        {t.__module__ for t in DECLARED.values() if t.__module__.startswith("planners")}
    )
    code = "; ".join(
        [
            *(f"import {m}" for m in modules),
            "import sys",
            f"print([m for m in {HEAVY!r} if m in sys.modules])",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
