"""The shared sway frequency and shaper table: examples, and the bits of the copies replaced."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from crane_common import shapers
from crane_common.shapers import shaper_phases, sway_frequency, zv_shaper

ROPES = np.linspace(0.5, 60.0, 119)
GRAVITIES = (9.81, 9.80665, 1.62, 20.0)
MASSES = ((25_000.0, 30_000.0), (175_000.0, 30_000.0), (100.0, 1e7), (1e7, 1.0))


def test_examples_in_the_docstrings_hold():
    result = doctest.testmod(shapers)
    assert result.attempted > 0 and result.failed == 0


def test_sway_frequency_has_the_bits_of_every_former_copy():
    # crane_sim.model, crane_shaper.design and crane_drive.shaped_ramp each wrote these
    for g in GRAVITIES:
        for rope in map(float, ROPES):
            assert sway_frequency(rope, g) == math.sqrt(g / rope)
            assert sway_frequency(rope, g) == math.sqrt(g / rope)
            for big_m, m in MASSES:
                total = big_m + m  # the drive's copy named the sum first
                expected = math.sqrt((big_m + m) * g / (big_m * rope))
                assert math.sqrt(total * g / (big_m * rope)) == expected
                got = sway_frequency(rope, g, axis_mass_kg=big_m, payload_mass_kg=m)
                assert got == expected


def test_sway_frequency_needs_both_masses_or_neither():
    with pytest.raises(ValueError, match="both"):
        sway_frequency(10.0, 9.81, axis_mass_kg=25_000.0)
    with pytest.raises(ValueError, match="both"):
        sway_frequency(10.0, 9.81, payload_mass_kg=30_000.0)


def test_undamped_zv_has_the_bits_of_the_drive_copy():
    # the drive's closed form, [1, K] / (1 + K) at pi / (omega sqrt(1 - zeta^2)); every run
    # uses zeta = 0, where the bits agree exactly (with damping they agree to a few ulp)
    for omega in np.linspace(0.05, 5.0, 97):
        for zeta in (0.0, 0.01, 0.1, 0.5, 0.89):
            root = math.sqrt(1.0 - zeta**2)
            k = math.exp(-zeta * math.pi / root)
            a, t = zv_shaper(float(omega), zeta)
            assert t.tolist() == [0.0, math.pi / (float(omega) * root)]
            if zeta == 0.0:
                assert a.tolist() == [1.0 / (1.0 + k), k / (1.0 + k)]
            else:
                assert a.tolist() == pytest.approx([1.0 / (1.0 + k), k / (1.0 + k)], rel=4e-15)


@pytest.mark.parametrize("kind", ["none", "zv", "zvd"])
def test_phases_give_the_planner_robust_taps_bit_for_bit(kind):
    # the planner's taps: ZV (1/2, 1/2), ZVD (1/4, 1/2, 1/4), one half period
    # pi sqrt(L / g) of the speed-controlled pendulum apart
    amplitudes, phases = shaper_phases(kind)
    for g in GRAVITIES:
        for rope in map(float, ROPES):
            scale = math.sqrt(rope / g)  # 1 / omega of the held pendulum [s/rad]
            taps = tuple(
                (float(a), float(p * scale)) for a, p in zip(amplitudes, phases, strict=True)
            )
            half = math.pi * math.sqrt(rope / g)
            expected = {
                "none": ((1.0, 0.0),),
                "zv": ((0.5, 0.0), (0.5, half)),
                "zvd": ((0.25, 0.0), (0.5, half), (0.25, 2.0 * half)),
            }[kind]
            assert taps == expected
