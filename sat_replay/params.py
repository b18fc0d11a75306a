"""Typed parameters: one frozen dataclass per planner and per scenario.

Each field is declared with :func:`param`: its default, a one-line description, its unit and its
valid range. From that one declaration come the parsing of ``--set key=value`` and
``--planner-param key=value`` (strings to the field's type), the checks (in ``__post_init__``,
so an instance is always valid, whether built in code, from the command line or from a log's
configuration), and the listings of ``sat-replay planners --json`` and ``sat-replay scenarios``.
Ranges are written once, here, beside the field.

    @dataclass(frozen=True)
    class LawnmowerParams(Params):
        owner = "planner 'lawnmower'"
        lane_spacing_m: float = param(0.0, "distance between lanes; 0: two FOV radii", "m",
                                      min=0.0, max=5000.0)

A bad value raises the class's ``error`` (a :class:`~sat_replay.errors.ParameterError`) with one
line naming the owner, the key, the rule and the value. An instance is also a read-only mapping
from key to value, which is what a mission configuration records (``as_dict()``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self, cast

from sat_replay.errors import ParameterError
from sat_replay.types import ParamValue

_KINDS: dict[str, type] = {"bool": bool, "int": int, "float": float, "str": str}

DIMENSIONLESS = "1"
"""The unit of a number that has none on purpose (a count, a probability, a ratio)."""


@dataclass(frozen=True)
class ParamSpec:
    """What :func:`param` declares about one field; ``kind`` is bool, int, float or str."""

    name: str
    kind: type
    default: ParamValue
    doc: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    min_open: bool = False
    """``min`` itself is excluded (a strictly positive quantity: ``min=0, min_open=True``)."""
    max_open: bool = False
    choices: tuple[ParamValue, ...] = ()
    """The only valid values (strings, or integers such as the boat's 1 or 3 UAVs)."""
    allow_inf: bool = False
    """+inf is a meaningful value (e.g. 'never', 'open-ended'), valid whatever ``max`` is; NaN
    is never one."""

    def rule(self) -> str:
        """The valid values in words, e.g. ``> 0 s`` or ``in [1000, 2200] m``."""
        unit = f" {self.unit}" if self.unit and self.unit != DIMENSIONLESS else ""
        if self.kind is bool:
            return "true or false"
        if self.choices:
            return "one of " + ", ".join(str(c) for c in self.choices)
        if self.min is not None and self.max is not None:
            lo, hi = "(" if self.min_open else "[", ")" if self.max_open else "]"
            return f"in {lo}{_fmt(self.min)}, {_fmt(self.max)}{hi}{unit}"
        if self.min is not None:
            return f"{'>' if self.min_open else '>='} {_fmt(self.min)}{unit}"
        if self.max is not None:
            return f"{'<' if self.max_open else '<='} {_fmt(self.max)}{unit}"
        return "any text" if self.kind is str else f"any {self.kind.__name__}"

    def parse(self, raw: str | ParamValue) -> ParamValue:
        """``raw`` (a command-line string or a value from a log) as this field's type; the range
        is checked by :meth:`check`. Raises ``ValueError`` naming what was expected."""
        if self.kind is bool:
            return _parse_bool(raw)
        if self.kind is int:
            return _parse_int(raw)
        if self.kind is float:
            if isinstance(raw, bool):
                raise ValueError("a number")
            try:
                return float(raw)
            except (TypeError, ValueError):
                raise ValueError("a number") from None
        return str(raw)

    def check(self, value: Any) -> str:
        """Why ``value`` is not valid for this field, or "" when it is."""
        if self.kind is bool:
            return "" if isinstance(value, bool) else "must be true or false"
        if self.kind is str and not isinstance(value, str):
            return "must be a string"
        if self.kind is not str:
            why = _number_check(self, value)
            if why:
                return why
        if self.choices and value not in self.choices:
            return f"must be {self.rule()}"
        if self.kind is not str and not _in_range(self, float(value)):
            return f"must be {self.rule()}"
        return ""

    def describe(self) -> dict[str, Any]:
        """The field for listings: name, type, default, unit, valid range (in words and as
        bounds), doc and choices."""
        return {
            "name": self.name,
            "type": self.kind.__name__,
            "default": self.default,
            "unit": self.unit,
            "valid": self.rule(),
            "min": self.min,
            "min_open": self.min_open,
            "max": self.max,
            "max_open": self.max_open,
            "choices": list(self.choices),
            "doc": self.doc,
        }


def _parse_bool(raw: str | ParamValue) -> bool:
    if isinstance(raw, bool):
        return raw
    text = str(raw).strip().lower()
    if text in ("1", "true", "yes", "on"):
        return True
    if text in ("0", "false", "no", "off"):
        return False
    raise ValueError("true or false")


def _parse_int(raw: str | ParamValue) -> int:
    if isinstance(raw, bool):
        raise ValueError("an integer")
    if isinstance(raw, float):
        if not raw.is_integer():
            raise ValueError("an integer")
        return int(raw)
    if isinstance(raw, int):
        return raw
    try:
        return int(str(raw).strip(), 10)
    except ValueError:
        raise ValueError("an integer") from None


def _number_check(spec: ParamSpec, value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be {'an integer' if spec.kind is int else 'a number'}"
    if spec.kind is int and not isinstance(value, int):
        return "must be an integer"
    if isinstance(value, float) and (
        math.isnan(value) or (math.isinf(value) and not (spec.allow_inf and value > 0))
    ):
        return "must be a finite number"
    return ""


def _in_range(spec: ParamSpec, v: float) -> bool:
    if spec.allow_inf and v == math.inf:
        return True
    if spec.min is not None and (v < spec.min or (spec.min_open and v == spec.min)):
        return False
    return not (spec.max is not None and (v > spec.max or (spec.max_open and v == spec.max)))


def _fmt(x: float) -> str:
    return f"{x:g}"


def param(
    default: ParamValue,
    doc: str,
    unit: str = "",
    *,
    min: float | None = None,
    max: float | None = None,
    min_open: bool = False,
    max_open: bool = False,
    choices: tuple[ParamValue, ...] = (),
    allow_inf: bool = False,
) -> Any:
    """A parameter field: its default, a one-line ``doc``, its ``unit`` (:data:`DIMENSIONLESS`
    for a number without one) and its valid range."""
    rules = {
        "doc": doc,
        "unit": unit,
        "min": min,
        "max": max,
        "min_open": min_open,
        "max_open": max_open,
        "choices": choices,
        "allow_inf": allow_inf,
    }
    return dataclasses.field(default=default, metadata={"param": rules})


@functools.cache
def _specs_of(cls: type) -> tuple[ParamSpec, ...]:
    out = []
    for f in dataclasses.fields(cls):
        rules = f.metadata.get("param")
        if rules is None:
            continue
        kind = f.type if f.type in _KINDS.values() else _KINDS.get(str(f.type))
        if not isinstance(kind, type):
            raise TypeError(f"{cls.__name__}.{f.name}: a parameter is bool, int, float or str")
        default = cast(ParamValue, f.default)
        if kind is float and isinstance(default, int) and not isinstance(default, bool):
            default = float(default)
        out.append(ParamSpec(f.name, kind, default, **rules))
    return tuple(out)


@dataclass(frozen=True)
class Params(Mapping[str, ParamValue]):
    """Base of every parameter dataclass: checks each field against its declared range when an
    instance is made, then calls :meth:`validate` for rules that join several fields."""

    owner: ClassVar[str] = "parameters"
    """Who the parameters belong to, for messages: "planner 'sat'", "scenario 'boat'"."""
    error: ClassVar[type[ParameterError]] = ParameterError

    def __post_init__(self) -> None:
        for spec in self.specs():
            value = getattr(self, spec.name)
            if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)  # 2000 and 2000.0 are the same length; keep the type
                object.__setattr__(self, spec.name, value)
            why = spec.check(value)
            if why:
                self.fail(spec.name, f"{why}, got {value!r}")
        self.validate()

    def validate(self) -> None:
        """Checks that join several fields; raise through :meth:`fail`."""

    def fail(self, key: str, why: str) -> None:
        raise self.error(f"{self.owner}: parameter {key!r} {why}")

    @classmethod
    def specs(cls) -> tuple[ParamSpec, ...]:
        return _specs_of(cls)

    @classmethod
    def spec(cls, key: str) -> ParamSpec | None:
        return next((s for s in cls.specs() if s.name == key), None)

    @classmethod
    def parse_value(cls, key: str, raw: str | ParamValue) -> ParamValue:
        """One value, ``raw``, for ``key``: parsed to the field's type and checked against its
        range (a rule joining several fields is checked when the instance is made)."""
        spec = cls.spec(key)
        if spec is None:
            known = ", ".join(s.name for s in cls.specs()) or "none"
            raise cls.error(f"{cls.owner} has no parameter {key!r} (known: {known})")
        try:
            value = spec.parse(raw)
        except ValueError as exc:
            raise cls.error(f"{cls.owner}: parameter {key!r} must be {exc}, got {raw!r}") from None
        why = spec.check(value)
        if why:
            raise cls.error(f"{cls.owner}: parameter {key!r} {why}, got {raw!r}")
        return value

    @classmethod
    def parse(cls, given: Mapping[str, str | ParamValue], base: Self | None = None) -> Self:
        """``given`` (strings from the command line, or values read from a log) over ``base``
        (the defaults when None); unknown keys and bad values raise ``error``."""
        values: dict[str, ParamValue] = {} if base is None else base.as_dict()
        for key, raw in given.items():
            values[key] = cls.parse_value(key, raw)
        return cls(**values)

    def as_dict(self) -> dict[str, ParamValue]:
        return {s.name: getattr(self, s.name) for s in self.specs()}

    def changed(self, **changes: ParamValue) -> Self:
        """A copy with ``changes`` applied and checked."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        return [s.describe() for s in cls.specs()]

    # A read-only mapping of the parameters, for code that reads any configuration by key.
    def __getitem__(self, key: str) -> ParamValue:
        if self.spec(key) is None:
            raise KeyError(key)
        return cast(ParamValue, getattr(self, key))

    def __iter__(self) -> Iterator[str]:
        return (s.name for s in self.specs())

    def __len__(self) -> int:
        return len(self.specs())
