"""An exact comparison of domain objects, for the tests that read back what they wrote (the
sample missions themselves are :mod:`tests.support.synthetic_mission`)."""

from __future__ import annotations

import struct
from dataclasses import fields, is_dataclass
from typing import Any


def float_bits(value: float) -> bytes:
    return struct.pack("<d", value)


def assert_identical(a: Any, b: Any, where: str = "value") -> None:
    """Equal, with floats compared bit for bit (so -0.0 != 0.0 and NaN == NaN) and types kept."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, float):
        assert float_bits(a) == float_bits(b), f"{where}: {a!r} != {b!r}"
    elif is_dataclass(a):
        for f in fields(a):
            assert_identical(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), f"{where}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_identical(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), f"{where}: keys differ"
        for k in a:
            assert_identical(a[k], b[k], f"{where}[{k!r}]")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"
