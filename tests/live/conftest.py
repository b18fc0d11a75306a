"""Every test here is marked ``live``: they keep real-time links over loopback (a tlog streamed
at 20x, a vehicle process at 10 Hz), so ``make test`` runs them on their own after the tests that
share the two cores."""

from __future__ import annotations

from pathlib import Path

import pytest

_HERE = Path(__file__).parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if _HERE in Path(item.path).parents:
            item.add_marker(pytest.mark.live)
