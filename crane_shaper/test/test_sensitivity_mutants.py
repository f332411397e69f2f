"""Sensitivity-analysis behaviour the mutation run (tools/mutation.py) found unpinned."""

from __future__ import annotations

import numpy as np
import pytest

from crane_shaper.sensitivity import (
    insensitivity_band,
    residual_vibration,
    sensitivity_curve,
    worst_residual,
)
from crane_shaper.shapers import make_shaper

OMEGA = 0.7  # [rad/s], a 20 m rope


def test_a_band_wider_than_the_search_range_ends_at_the_range_limit():
    # ZVD stays below 50 % residual well beyond +-10 % of the design frequency.
    a, t = make_shaper("zvd", OMEGA)
    band = insensitivity_band(a, t, OMEGA, tolerance=0.5, max_ratio=1.1, resolution=1e-3)
    assert band.high_ratio == pytest.approx(1.1)
    assert 0.0 < band.low_ratio < 0.9


def test_the_residual_at_one_frequency_is_a_plain_float():
    a, t = make_shaper("zv", OMEGA)
    assert isinstance(residual_vibration(a, t, OMEGA), float)
    assert residual_vibration(a, t, OMEGA) == pytest.approx(0.0, abs=1e-12)


def test_given_ratios_come_back_as_floats():
    a, t = make_shaper("zv", OMEGA)
    ratios, v = sensitivity_curve(a, t, OMEGA, ratios=[0, 1, 2])
    assert ratios.dtype == np.float64 and v[1] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda a, t: sensitivity_curve(a, t, -1.0), "design_omega_rad_s"),
        (lambda a, t: insensitivity_band(a, t, 0.0), "design_omega_rad_s"),
        (lambda a, t: worst_residual(a, t, -1.0, 1.0), "omega_low_rad_s"),
        (lambda a, t: worst_residual(a, t, 0.5, float("nan")), "omega_high_rad_s"),
    ],
)
def test_a_bad_frequency_is_refused_naming_the_argument(call, name):
    a, t = make_shaper("zv", OMEGA)
    with pytest.raises(ValueError, match=name):
        call(a, t)
