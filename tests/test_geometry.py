"""The one angle wrap (the compiled core's)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from parasafe.model.geometry import wrap


@settings(deadline=None)
@given(st.floats(-1e6, 1e6))
def test_wrap_is_the_angle_modulo_two_pi_in_the_half_open_interval(a):
    w = wrap(a)
    assert -np.pi < w <= np.pi
    k = (a - w) / (2 * np.pi)  # a whole number of turns removed
    assert abs(k - round(k)) < 1e-9 * max(1.0, abs(k))
    np.testing.assert_allclose(wrap(np.array([a, a + 2 * np.pi])), [w, w], atol=1e-8)


def test_wrap_keeps_pi_and_maps_minus_pi_to_pi():
    assert wrap(np.pi) == np.pi
    assert wrap(-np.pi) == np.pi
    assert wrap(0.0) == 0.0
