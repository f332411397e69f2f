"""Shaper timing the mutation run (tools/mutation.py) found no unit test of."""

from __future__ import annotations

import math

import pytest

from crane_shaper.shapers import shaper_duration


@pytest.mark.parametrize("zeta", [0.0, 0.1])
def test_a_zv_lasts_half_a_damped_period_and_a_zvd_a_whole_one(zeta):
    omega = 0.7
    half_period = math.pi / (omega * math.sqrt(1.0 - zeta**2))
    assert shaper_duration("zv", omega, zeta) == pytest.approx(half_period)
    assert shaper_duration("zvd", omega, zeta) == pytest.approx(2.0 * half_period)
    assert shaper_duration("none", omega) == 0.0
