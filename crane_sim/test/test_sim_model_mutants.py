"""Gaps the mutation run (tools/mutation.py) found in the plant model: a refused input is
named in the refusal (test_plant checks only that it is refused)."""

from __future__ import annotations

import math

import pytest

from crane_sim.model import CraneParams, CranePlant

ARGS = ("trolley_force", "gantry_force", "hoist_rate", "duration")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("index", range(len(ARGS)))
def test_a_non_finite_input_is_named_in_the_refusal(index: int, bad: float) -> None:
    plant = CranePlant(CraneParams(), trolley_angle=0.05)
    args = [0.0, 0.0, 0.0, 0.01]
    args[index] = bad
    with pytest.raises(ValueError, match=rf"^{ARGS[index]}=.* must be finite$"):
        plant.advance(*args)
    assert plant.time == 0.0  # nothing was integrated
