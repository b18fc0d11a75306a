"""The campaign's grid: planners × settings × runs, and the world seed of every run.

A *setting* is one point of the cartesian product of the ``--set KEY=V1,V2,...`` lists. A run key
is (planner, setting, run). Its world seed depends on the campaign seed, the setting and the run
index only, never on the planner, so every planner flies the same targets and noise in the same
(setting, run) pair and their scores can be compared pair by pair (5.7.2).
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from sat_replay.errors import ParameterError, PlannerError
from sat_replay.planning import registry
from sat_replay.scenarios import get_scenario
from sat_replay.scenarios.fields import PerceptionParams
from sat_replay.types import ParamValue

SPREADS = ("std", "iqr")
"""The plot's bars: mean +- one standard deviation, or the median and the quartiles."""
PLOT_FORMATS = ("png", "pdf", "svg", "eps", "ps", "jpg", "jpeg", "tif", "tiff")
"""The plot's file formats, told by the name's suffix (what matplotlib's Agg backend writes)."""

Setting = tuple[tuple[str, ParamValue], ...]
"""One grid point: (key, typed value) pairs in the order the axes were given."""

SEED_BITS = 63
"""Seeds stay below 2**63 so that they fit the Parquet int64 column."""


def setting_label(setting: Setting) -> str:
    """The canonical text of a setting, e.g. ``area_x=1000.0,objects=5`` (``""`` for none)."""
    return ",".join(f"{key}={value!r}" for key, value in setting)


SENSOR_KEYS = frozenset(spec.name for spec in PerceptionParams.specs())
"""The sensor's and the observers' parameters: they change neither the targets nor the sensor's
noise (the sensor's errors draw from streams of their own), so they are left out of the seed
and a run flies the same world at every sensor setting (paired, like the planners)."""


def derive_seed(campaign_seed: int, setting: Setting, run: int) -> int:
    """The world seed of run ``run`` in ``setting``: BLAKE2b of the campaign seed, the canonical
    setting text without the :data:`SENSOR_KEYS` and the run index, cut to 63 bits. The planner
    is deliberately not an input."""
    world = tuple((key, value) for key, value in setting if key not in SENSOR_KEYS)
    text = f"sat_replay.campaign|{campaign_seed}|{setting_label(world)}|{run}"
    digest = hashlib.blake2b(text.encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big") >> (64 - SEED_BITS)


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs to fly one run; small and picklable."""

    scenario: str
    planner: str
    setting: Setting
    run: int
    seed: int
    duration_s: float | None
    planner_params: Mapping[str, str] = field(default_factory=dict)
    log_path: str | None = None

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.planner, setting_label(self.setting), self.run)


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign: a scenario, planners, grid axes, runs per setting and a campaign seed.

    ``axes`` holds each ``--set`` key with its values parsed to the scenario parameter's type;
    a single value is an axis of length one. ``planner_params`` maps planner name to its
    ``key=value`` strings. ``duration_s`` of None means the scenario's own duration.
    """

    scenario: str
    planners: tuple[str, ...]
    axes: tuple[tuple[str, tuple[ParamValue, ...]], ...]
    runs: int
    campaign_seed: int = 0
    duration_s: float | None = None
    planner_params: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise ParameterError(f"--runs must be at least 1, got {self.runs}")
        if not self.planners:
            raise ParameterError("--planners needs at least one planner name")
        if len(set(self.planners)) != len(self.planners):
            raise ParameterError(f"--planners lists a planner twice: {','.join(self.planners)}")
        if self.campaign_seed < 0:
            raise ParameterError(f"--seed must be non-negative, got {self.campaign_seed}")
        if self.duration_s is not None and not self.duration_s > 0:
            raise ParameterError(f"--duration must be positive, got {self.duration_s}")
        unknown = set(self.planner_params) - set(self.planners)
        if unknown:
            raise ParameterError(
                f"--planner-param names planner(s) not in --planners: {', '.join(sorted(unknown))}"
            )

    @property
    def axis_keys(self) -> tuple[str, ...]:
        return tuple(key for key, _ in self.axes)

    def settings(self) -> list[Setting]:
        """The cartesian product of the axes, first axis slowest."""
        keys = self.axis_keys
        values = [vals for _, vals in self.axes]
        return [tuple(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]

    def tasks(self, log_dir: str | None = None) -> list[RunTask]:
        """Every run of the campaign, run-major (all settings and planners of run 0 first), so
        a campaign cut short holds complete paired comparisons of its first runs."""
        out = []
        for run in range(self.runs):
            for setting in self.settings():
                seed = derive_seed(self.campaign_seed, setting, run)
                for planner in self.planners:
                    log = _log_path(log_dir, planner, setting, run) if log_dir else None
                    out.append(
                        RunTask(
                            self.scenario,
                            planner,
                            setting,
                            run,
                            seed,
                            self.duration_s,
                            dict(self.planner_params.get(planner, {})),
                            log,
                        )
                    )
        return out


def _log_path(log_dir: str, planner: str, setting: Setting, run: int) -> str:
    name = "_".join(f"{key}-{value}" for key, value in setting) or "default"
    return f"{log_dir}/{planner}/{name}/run-{run:04d}.mcap"


def parse_axes(scenario: str, assignments: Sequence[str]) -> tuple[tuple[str, tuple], ...]:
    """``["area_x=1000,1200", "objects=5"]`` -> typed axes; a key twice or an empty list is an
    error naming it; values are parsed and range-checked by the scenario's parameters (so 1000
    and 1000.0 are the same setting and the same seed)."""
    spec = get_scenario(scenario)
    axes: dict[str, tuple[ParamValue, ...]] = {}
    for item in assignments:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--set expects key=v1,v2,..., got {item!r}")
        if key in axes:
            raise ParameterError(f"--set gives {key!r} twice; put all its values in one list")
        parts = [p.strip() for p in raw.split(",")]
        if not parts or any(not p for p in parts):
            raise ParameterError(f"--set {key}: empty value in {raw!r}")
        values = tuple(spec.params_type.parse_value(key, p) for p in parts)
        if len(set(values)) != len(values):
            raise ParameterError(f"--set {key}: a value is listed twice in {raw!r}")
        axes[key] = values
    return tuple(axes.items())


def parse_planner_params(
    items: Sequence[str], planners: Sequence[str]
) -> dict[str, dict[str, str]]:
    """``["sat.time_budget_s=0.5"]`` -> {"sat": {"time_budget_s": "0.5"}}; each parameter names
    its planner, since planners take different keys."""
    out: dict[str, dict[str, str]] = {}
    for item in items:
        lhs, sep, value = item.partition("=")
        planner, dot, key = lhs.strip().partition(".")
        if not sep or not dot or not planner or not key:
            raise ParameterError(f"--planner-param expects PLANNER.key=value, got {item!r}")
        if planner not in planners:
            raise ParameterError(f"--planner-param {item!r}: planner {planner!r} not in --planners")
        out.setdefault(planner, {})[key] = value.strip()
    return out


def check_planners(planners: Sequence[str]) -> dict[str, str]:
    """Fail early, naming the planner, when one is not installed; -> {name: version}."""
    versions = {}
    for ref in planners:
        try:
            info, _ = registry.get(ref)
        except registry.UnknownPlannerError as exc:
            raise PlannerError(str(exc)) from None
        versions[ref] = info.version
    return versions
