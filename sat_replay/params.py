"""Typed parameters: one frozen dataclass per planner and per scenario.

Each field is declared with :func:`param`: its default, a one-line description, its unit and its
valid range. From that one declaration come the parsing of ``--set key=value`` and
``--planner-param key=value`` (strings to the field's type), the checks (in ``__post_init__``,
so an instance is always valid, whether built in code, from the command line or from a log's
configuration), and the listing of ``sat-replay planners --json``. Ranges are written once,
here, beside the field.

    @dataclass(frozen=True)
    class LawnmowerParams(Params):
        owner = "planner 'lawnmower'"
        lane_spacing_m: float = param(0.0, "distance between lanes; 0: two FOV radii", "m",
                                      min=0.0)

A bad value raises the class's ``error`` (a :class:`~sat_replay.errors.ParameterError`) with one
line naming the owner, the key, the rule and the value.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self, cast

from sat_replay.errors import ParameterError
from sat_replay.types import ParamValue

_KINDS: dict[str, type] = {"bool": bool, "int": int, "float": float, "str": str}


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
    choices: tuple[str, ...] = ()
    allow_inf: bool = False
    """+inf is a meaningful value (e.g. 'never'); NaN is never one."""

    def rule(self) -> str:
        """The valid values in words, e.g. ``> 0 s`` or ``in [1000, 2200] m``."""
        unit = f" {self.unit}" if self.unit else ""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.min is not None and self.max is not None:
            lo, hi = "(" if self.min_open else "[", ")" if self.max_open else "]"
            return f"in {lo}{_fmt(self.min)}, {_fmt(self.max)}{hi}{unit}"
        if self.min is not None:
            return f"{'>' if self.min_open else '>='} {_fmt(self.min)}{unit}"
        if self.max is not None:
            return f"{'<' if self.max_open else '<='} {_fmt(self.max)}{unit}"
        return f"a {self.kind.__name__}"

    def parse(self, raw: str | ParamValue) -> ParamValue:
        """``raw`` (a command-line string or a value from a log) as this field's type; the range
        is checked by :meth:`check`. Raises ``ValueError`` naming what was expected."""
        if self.kind is bool:
            if isinstance(raw, bool):
                return raw
            text = str(raw).strip().lower()
            if text in ("1", "true", "yes", "on"):
                return True
            if text in ("0", "false", "no", "off"):
                return False
            raise ValueError("true or false")
        if self.kind is int:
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
        if self.kind is str:
            if not isinstance(value, str):
                return "must be a string"
            return "" if not self.choices or value in self.choices else f"must be {self.rule()}"
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"must be {'an integer' if self.kind is int else 'a number'}"
        if self.kind is int and not isinstance(value, int):
            return "must be an integer"
        if isinstance(value, float) and (
            math.isnan(value) or (math.isinf(value) and not (self.allow_inf and value > 0))
        ):
            return "must be a finite number"
        if not _in_range(self, float(value)):
            return f"must be {self.rule()}"
        return ""

    def describe(self) -> dict[str, Any]:
        """The field for ``--json`` listings: name, type, default, unit, range, doc."""
        out: dict[str, Any] = {
            "name": self.name,
            "type": self.kind.__name__,
            "default": self.default,
            "unit": self.unit,
            "doc": self.doc,
            "valid": self.rule(),
        }
        if self.choices:
            out["choices"] = list(self.choices)
        return out


def _in_range(spec: ParamSpec, v: float) -> bool:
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
    choices: tuple[str, ...] = (),
    allow_inf: bool = False,
) -> Any:
    """A parameter field: its default, a one-line ``doc``, its ``unit`` and its valid range."""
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


@dataclass(frozen=True)
class Params:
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
        out = []
        for f in dataclasses.fields(cls):
            rules = f.metadata.get("param")
            if rules is None:
                continue
            kind = f.type if f.type in _KINDS.values() else _KINDS.get(str(f.type))
            if not isinstance(kind, type):
                raise TypeError(f"{cls.__name__}.{f.name}: a parameter is bool, int, float or str")
            default = cast(ParamValue, f.default)
            out.append(ParamSpec(f.name, kind, default, **rules))
        return tuple(out)

    @classmethod
    def spec(cls, key: str) -> ParamSpec | None:
        return next((s for s in cls.specs() if s.name == key), None)

    @classmethod
    def parse(cls, given: Mapping[str, str | ParamValue], base: Self | None = None) -> Self:
        """``given`` (strings from the command line, or values read from a log) over ``base``
        (the defaults when None); unknown keys and bad values raise ``error``."""
        values: dict[str, ParamValue] = {} if base is None else base.as_dict()
        specs = {s.name: s for s in cls.specs()}
        for key, raw in given.items():
            spec = specs.get(key)
            if spec is None:
                known = ", ".join(sorted(specs)) or "none"
                raise cls.error(f"{cls.owner} has no parameter {key!r} (known: {known})")
            try:
                values[key] = spec.parse(raw)
            except ValueError as exc:
                raise cls.error(
                    f"{cls.owner}: parameter {key!r} must be {exc}, got {raw!r}"
                ) from None
        return cls(**values)

    def as_dict(self) -> dict[str, ParamValue]:
        return {s.name: getattr(self, s.name) for s in self.specs()}

    def changed(self, **changes: ParamValue) -> Self:
        """A copy with ``changes`` applied and checked."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        return [s.describe() for s in cls.specs()]
