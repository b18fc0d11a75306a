from __future__ import annotations

from pathlib import Path

import pytest

from tests.support.paths import SHARED_DATA


@pytest.fixture
def shared_data() -> Path:
    """../shared/data beside the clone (real data from outside the project)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared test data not found at {SHARED_DATA}")
    return SHARED_DATA
