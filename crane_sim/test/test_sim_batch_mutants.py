"""Gaps the mutation run (tools/mutation.py) found in CraneBatch: the refusal names the
input, a start on an end stop is allowed, an out-of-plane sway rate alone keeps the batch
off its planar path, and lowering from rope_min is free from the first step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_sim.batch import CraneBatch
from crane_sim.dynamics import IB, IL, IWB, IX, N_STATE
from crane_sim.model import CraneParams, CranePlant

DT = 0.01


@pytest.mark.parametrize("index", range(3))
def test_a_non_finite_input_is_named_in_the_refusal(index: int) -> None:
    name = ("trolley_force", "gantry_force", "hoist_rate")[index]
    batch = CraneBatch(CraneParams(), 2)
    args = [0.0, 0.0, 0.0]
    args[index] = math.nan
    with pytest.raises(ValueError, match=rf"^{name} must be finite$"):
        batch.advance(*args, DT)


def test_a_start_on_an_end_stop_is_allowed_and_beyond_it_refused() -> None:
    p = CraneParams(end_stops=True)
    state = np.zeros((2, N_STATE))
    state[:, IL] = p.rope_length
    state[0, IX], state[1, IX] = p.trolley_min, p.trolley_max
    batch = CraneBatch(p, 2, state=state)
    assert_allclose(batch.state[:, IX], [p.trolley_min, p.trolley_max])
    state[0, IX] = p.trolley_min - 0.1
    with pytest.raises(ValueError, match="end stops"):
        CraneBatch(p, 2, state=state)


def test_an_out_of_plane_sway_rate_alone_is_integrated() -> None:
    """Hanging straight down but swinging out of the trolley's plane (beta rate only, no
    gantry force): the batch must take the spatial step and agree with the scalar plant."""
    p = CraneParams()
    s = CranePlant(p).state
    s[IWB] = 0.05
    plant = CranePlant.from_state(p, s)
    batch = CraneBatch(p, 1, state=s)
    for _ in range(100):
        plant.advance(0.0, 0.0, 0.0, DT)
        batch.advance(0.0, 0.0, 0.0, DT)
    assert abs(plant.state[IB]) > 0.01  # it did swing out
    assert_allclose(batch.state[0], plant.state, rtol=0, atol=1e-9)


def test_lowering_from_the_lower_rope_limit_is_free_from_the_first_step() -> None:
    limited = CraneBatch(CraneParams(rope_limits=True, rope_length=2.0), 2)
    free = CraneBatch(CraneParams(rope_limits=False, rope_length=2.0), 2)
    for _ in range(100):
        a = limited.advance(0.0, 0.0, 0.5, DT)
        b = free.advance(0.0, 0.0, 0.5, DT)
        np.testing.assert_array_equal(a.rope_length, b.rope_length)
    assert np.all(a.rope_length > 2.3) and not np.any(limited.rope_limit_stops)
