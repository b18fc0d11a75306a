"""The one quantile of the project's reports."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sat_replay.metrics import quantile


def test_quantiles_interpolate_between_order_statistics() -> None:
    assert quantile([4.0, 1.0, 3.0, 2.0], 0.5) == 2.5  # the mean of the two middle values
    assert quantile(range(1, 11), 0.95) == pytest.approx(9.55)  # h = 9 * 0.95 = 8.55
    assert quantile([7.0], 0.95) == 7.0
    assert quantile([1.0, 2.0], 0.0) == 1.0 and quantile([1.0, 2.0], 1.0) == 2.0
    assert math.isnan(quantile([], 0.5))


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=40),
    st.floats(0.0, 1.0),
)
def test_is_numpys_default_quantile(values: list[float], q: float) -> None:
    assert quantile(values, q) == float(np.quantile(values, q))
