"""Gaps the mutation run (tools/mutation.py) found in the plant kernels' rope limit: the
release from the lower limit while lowering slower than 1 m/s, and the contact flag that
makes every new contact count (kernels._constrain; the scalar CranePlant integrates
through these kernels)."""

from __future__ import annotations

import pytest

from crane_sim import kernels
from crane_sim.dynamics import ROPE_SNAP
from crane_sim.model import CraneParams, CranePlant

DT = 0.01


def _hoist(plant: CranePlant, rate: float, seconds: float):
    out = None
    for _ in range(round(seconds / DT)):
        out = plant.advance(0.0, 0.0, rate, DT)
    return out


def test_lowering_from_the_lower_rope_limit_is_free_from_the_first_step() -> None:
    """A rope at rest on rope_min, lowered at 0.5 m/s: the winch moves away from the limit,
    so the limit never holds it (not even while ld * dt is below ROPE_SNAP): the same
    motion, bit for bit, as on a crane without rope limits, and no contact counted."""
    limited = CranePlant(CraneParams(rope_limits=True, rope_length=2.0))
    free = CranePlant(CraneParams(rope_limits=False, rope_length=2.0))
    assert limited.output().rope_length == CraneParams().rope_min
    for _ in range(100):
        a = limited.advance(0.0, 0.0, 0.5, DT)
        b = free.advance(0.0, 0.0, 0.5, DT)
        assert (a.rope_length, a.rope_rate) == (b.rope_length, b.rope_rate)
    assert a.rope_length > 2.3 and limited.rope_limit_stops == 0


def test_every_new_contact_with_a_rope_limit_is_counted() -> None:
    p = CraneParams(rope_limits=True, rope_length=6.0)
    plant = CranePlant(p)
    for contact in (1, 2, 3):
        out = _hoist(plant, -2.0, 8.0)  # up into rope_min
        assert out.rope_length == pytest.approx(p.rope_min, abs=1e-9)
        assert plant.rope_limit_stops == contact
        out = _hoist(plant, 1.0, 2.0)  # away from it again
        assert out.rope_length > p.rope_min + 0.5
        assert plant.rope_limit_stops == contact  # leaving is not a contact


def test_a_rope_within_the_snap_distance_of_its_limit_is_put_on_it() -> None:
    """The winch's braking approach to a limit is asymptotic, so a rope closer than
    ROPE_SNAP that is not moving away is stopped exactly on the limit (a contact).

    The kernels' binders are cached per crane (kernels._binder): emptied first, so the
    limits' constants (kernels._plant_values) are computed in this test, not taken from
    whichever test (or mutmut's stats run, in the process it forks mutants from) built
    this crane first."""
    kernels._binder.cache_clear()
    for rate in (0.0, -0.5):  # at rest, or hoisting up into rope_min
        plant = CranePlant(CraneParams(rope_limits=True, rope_length=2.0 + 0.5 * ROPE_SNAP))
        out = plant.advance(0.0, 0.0, rate, DT)
        assert (out.rope_length, out.rope_rate) == (2.0, 0.0)
        assert plant.rope_limit_stops == 1
