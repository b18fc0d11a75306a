"""``--json`` output: strict JSON, one object a line (NaN and infinities, which JSON has no
spelling for, become null)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any


def strict(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (dicts, lists, tuples walked)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def json_text(value: Any, default: Callable[[Any], Any] | None = None) -> str:
    """The strict JSON text of ``value`` (``default`` as for :func:`json.dumps`)."""
    if default is not None:
        value = json.loads(json.dumps(value, default=default))
    return json.dumps(strict(value), allow_nan=False)
