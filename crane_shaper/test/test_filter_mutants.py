"""Shaping-filter behaviour the mutation run (tools/mutation.py) found unpinned."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from crane_shaper.filter import FilterParams, ShapingFilter, shape_offline
from crane_shaper.shapers import make_shaper

DT = 0.01  # [s]
RATE = 0.15  # [demand/s]


def _values(filt: ShapingFilter, demand) -> np.ndarray:
    return np.array([filt.update(d).value for d in demand])


def test_a_damped_shaper_set_at_rest_shapes_as_one_built_damped():
    # Changing kind and damping before any input must give exactly the shaper that was
    # asked for, damping included (a damped ZV puts more weight on its first impulse).
    demand = np.ones(1500)
    switched = ShapingFilter(FilterParams(DT, RATE, "zv"), 0.7)
    switched.set_shaper("zvd", 0.2)
    built = ShapingFilter(FilterParams(DT, RATE, "zvd", damping_ratio=0.2), 0.7)
    undamped = ShapingFilter(FilterParams(DT, RATE, "zvd"), 0.7)
    out = _values(switched, demand)
    assert_allclose(out, _values(built, demand), atol=1e-12)
    assert np.max(np.abs(out - _values(undamped, demand))) > 1e-3


def test_offline_shaping_starts_from_rest_by_default():
    a, t = make_shaper("zvd", 0.7)
    values, rates = shape_offline(np.zeros(500), DT, RATE, a, t)
    assert np.all(values == 0.0) and np.all(rates == 0.0)
