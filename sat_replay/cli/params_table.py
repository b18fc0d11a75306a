"""A typed parameter set as a terminal table: one row per parameter."""

from __future__ import annotations

from rich.table import Table

from sat_replay.params import DIMENSIONLESS, Params, ParamSpec


def params_table(title: str, params_type: type[Params]) -> Table:
    """Name, default (with its unit), valid values and doc of every field of ``params_type``."""
    table = Table("parameter", "default", "valid", "doc", title=title, title_justify="left")
    for spec in params_type.specs():
        table.add_row(spec.name, _default(spec), spec.rule(), spec.doc)
    return table


def _default(spec: ParamSpec) -> str:
    value = spec.default
    if isinstance(value, bool):
        return str(value).lower()
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{text} {spec.unit}" if spec.unit and spec.unit != DIMENSIONLESS else text
