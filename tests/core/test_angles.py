"""The angle wrap into (-π, π], and headings against bearings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sat_replay.angles import TAU, bearing_from_heading, heading_from_bearing, wrap_pi

angles = st.floats(-1e9, 1e9) | st.sampled_from(
    [0.0, -0.0, math.pi, -math.pi, 3 * math.pi, -3 * math.pi, TAU, -TAU, 5e-324, -5e-324]
)


@settings(max_examples=500, deadline=None)
@given(angles)
def test_wrap_is_the_exact_remainder_in_the_half_open_interval(angle_rad: float) -> None:
    wrapped = wrap_pi(angle_rad)
    assert -math.pi < wrapped <= math.pi
    remainder = math.remainder(angle_rad, TAU)  # exact: x - 2πk with no rounding
    assert wrapped == (math.pi if remainder == -math.pi else remainder)


@settings(max_examples=100, deadline=None)
@given(st.lists(angles, min_size=1, max_size=20))
def test_arrays_convert_bit_for_bit_like_floats(values: list[float]) -> None:
    got = wrap_pi(np.array(values))
    want = np.array([wrap_pi(v) for v in values])
    assert got.dtype == np.float64 and got.tobytes() == want.tobytes()
    headings = heading_from_bearing(np.array(values))
    assert headings.tobytes() == np.array([heading_from_bearing(v) for v in values]).tobytes()


def test_the_boundary_goes_to_plus_pi_and_nan_stays() -> None:
    assert wrap_pi(-math.pi) == math.pi and wrap_pi(math.pi) == math.pi
    assert wrap_pi(-3 * math.pi) == math.pi  # math.remainder gives -π here (ties to even)
    assert wrap_pi(np.array([-math.pi]))[0] == math.pi
    assert math.isnan(wrap_pi(math.nan)) and np.isnan(wrap_pi(np.array([math.nan])))[0]
    # the modulo form rounds: (a + π) % 2π - π is not the exact remainder near 0
    a = 1e-17
    assert wrap_pi(a) == a and (a + math.pi) % TAU - math.pi != a


@pytest.mark.parametrize(
    ("heading_rad", "bearing_rad"),
    [(0.0, math.pi / 2), (math.pi / 2, 0.0), (math.pi, 3 * math.pi / 2), (-math.pi / 2, math.pi)],
    ids=["east", "north", "west", "south"],
)
def test_headings_turn_into_bearings(heading_rad: float, bearing_rad: float) -> None:
    assert bearing_from_heading(heading_rad) == pytest.approx(bearing_rad)
    assert heading_from_bearing(bearing_rad) == pytest.approx(wrap_pi(heading_rad))


@settings(max_examples=300, deadline=None)
@given(st.floats(-50.0, 50.0))
def test_bearing_and_heading_are_inverse(heading_rad: float) -> None:
    bearing = bearing_from_heading(heading_rad)
    assert 0.0 <= bearing < 2 * math.pi
    back = heading_from_bearing(bearing)
    assert -math.pi < back <= math.pi
    assert math.cos(back) == pytest.approx(math.cos(heading_rad), abs=1e-9)
    assert math.sin(back) == pytest.approx(math.sin(heading_rad), abs=1e-9)
