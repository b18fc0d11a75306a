"""The sample mission itself: a seeded mission gives a byte-identical log."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from sat_replay.types import UavState
from tests.support.sample_logs import assert_identical
from tests.support.synthetic_mission import SMALL, write_mission


def test_same_mission_gives_byte_identical_logs(tmp_path: Path) -> None:
    """DESIGN: the same seed gives the same log (no wall-clock time, no random ids inside)."""
    write_mission(tmp_path / "a.mcap", replace(SMALL, seed=3))
    write_mission(tmp_path / "b.mcap", replace(SMALL, seed=3))
    write_mission(tmp_path / "c.mcap", replace(SMALL, seed=4))
    a, b, c = ((tmp_path / n).read_bytes() for n in ("a.mcap", "b.mcap", "c.mcap"))
    assert a == b
    assert a != c


def test_assert_identical_tells_signed_zeros_and_nans_apart() -> None:
    state = UavState(0, 0.0, math.nan, 1.0, 2.0, 3.0)
    assert_identical(state, UavState(0, 0.0, math.nan, 1.0, 2.0, 3.0))
    for a, b in [(0.0, -0.0), (1.0, math.nan)]:
        try:
            assert_identical(UavState(0, 0.0, a, 1.0, 2.0, 3.0), UavState(0, 0.0, b, 1.0, 2.0, 3.0))
        except AssertionError:
            continue
        raise AssertionError(f"{a} and {b} compared identical")
