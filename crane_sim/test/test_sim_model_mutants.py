"""Gaps the mutation run (tools/mutation.py) found in the plant model: a refused input or
start value is named in the refusal (test_plant checks only that it is refused), and the
linearized planar model has no other test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_sim.dynamics import N_STATE, linearized_planar_rhs
from crane_sim.model import CraneParams, CranePlant
from crane_sim.params import FIELD_SPECS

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


START = (
    "rope_length",
    "trolley_rate",
    "gantry_rate",
    "trolley_position",
    "gantry_position",
    "trolley_velocity",
    "gantry_velocity",
    "rope_rate",
)


@pytest.mark.parametrize("name", START)
def test_a_non_finite_start_is_named_in_the_refusal(name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}=nan must be finite$"):
        CranePlant(CraneParams(), **{name: math.nan})


def test_from_state_refuses_a_state_that_is_not_finite_or_of_the_wrong_length() -> None:
    good = CranePlant(CraneParams(), trolley_angle=0.05).state
    assert len(good) == N_STATE
    for bad in ([*good[:-1], math.nan], list(good[:-1])):
        with pytest.raises(ValueError, match=rf"^state must be {N_STATE} finite numbers, got "):
            CranePlant.from_state(CraneParams(), bad)
    np.testing.assert_array_equal(CranePlant.from_state(CraneParams(), good).state, good)


def test_linearized_planar_rhs_is_paper_000_eqs_13_14() -> None:
    """theta'' = -[(M + m) g theta / (M l) + F / (M l)], x'' = m g theta / M + F / M."""
    big_m, m, g, el = 25_000.0, 30_000.0, 9.81, 12.0
    for state, force in (((1.0, 0.5, 0.02, -0.01), 3_000.0), ((0.0, -1.0, -0.04, 0.03), -500.0)):
        x, v, th, om = state
        expected = (
            v,
            m * g * th / big_m + force / big_m,
            om,
            -((big_m + m) * g * th / (big_m * el) + force / (big_m * el)),
        )
        got = linearized_planar_rhs(state, force, big_m, m, g, el)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


def test_the_rope_length_bias_scales_the_reported_rope_rate_too() -> None:
    """rope_length_bias is a miscalibrated rope encoder: length and rate read (1 + bias)
    times the truth (test_sensor checks the length)."""
    plant = CranePlant(CraneParams(rope_length_bias=0.1, rope_length=10.0))
    for _ in range(50):
        out = plant.advance(0.0, 0.0, 1.0, 0.01)  # lowering
    truth = plant.true_output()
    assert truth.rope_rate > 0.3
    assert out.rope_rate == pytest.approx(1.1 * truth.rope_rate, rel=1e-12)
    assert out.rope_length == pytest.approx(1.1 * truth.rope_length, rel=1e-12)


def test_range_texts_use_interval_brackets_and_dimensionless_fields_carry_no_unit() -> None:
    """The refusals show the allowed range in interval notation: '[' / ']' for a closed
    bound, '(' / ')' for an open one; a dimensionless field's unit "1" is left out."""
    closed = FIELD_SPECS["sensor_angle_noise"]  # [0, 1] rad
    assert (closed.low_open, closed.high_open, closed.unit) == (False, False, "rad")
    assert closed.range_text().endswith("[0, 1] rad")
    half_open = FIELD_SPECS["gravity"]  # (0, 100] m/s^2
    assert half_open.low_open and not half_open.high_open
    assert half_open.range_text().endswith("(0, 100] m/s^2")
    bias = FIELD_SPECS["rope_length_bias"]
    assert bias.unit == "1"
    reason = bias.check("rope_length_bias", 0.7)
    assert reason is not None and reason.endswith("allowed range [-0.5, 0.5]")
    assert bias.range_text().endswith("[-0.5, 0.5]")
