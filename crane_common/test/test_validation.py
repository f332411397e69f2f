"""The one range validator: its examples, bounds open and closed, and what is never a number."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from crane_common import validation
from crane_common.validation import check_range, range_reason


def test_examples_in_the_docstrings_hold():
    result = doctest.testmod(validation)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(
    ("value", "kwargs", "allowed"),
    [
        (0.0, {"low_open": True}, False),
        (0.0, {}, True),
        (1.0, {"high_open": True}, False),
        (1.0, {}, True),
        (0.5, {}, True),
        (-1e-300, {}, False),
    ],
)
def test_bounds_are_closed_unless_open(value, kwargs, allowed):
    assert (range_reason("x", value, 0.0, 1.0, **kwargs) is None) is allowed


def test_nan_never_inf_only_when_allowed():
    assert "must be finite" in range_reason("x", math.nan, allow_inf=True)
    assert "must be finite" in range_reason("x", math.inf)
    assert range_reason("x", math.inf, 0.0, allow_inf=True) is None
    assert "out of range" in range_reason("x", -math.inf, 0.0, allow_inf=True)


def test_bools_strings_and_non_integers_are_refused():
    assert "is not a number" in range_reason("x", True)
    assert "is not a number" in range_reason("x", "fast")
    assert "is not a number" in range_reason("x", "3.0")  # float() would take it
    assert range_reason("x", np.float32(0.5), 0.0, 1.0) is None
    assert "must be an integer" in range_reason("n", 2.0, integer=True)
    assert range_reason("n", 2, 1.0, integer=True) is None


def test_check_range_returns_the_float_and_names_the_range_with_its_unit():
    assert check_range("speed", 2, 0.0) == 2.0
    with pytest.raises(ValueError, match=r"^speed=-1 is out of range; allowed range \[0, 3\] m/s$"):
        check_range("speed", -1, 0.0, 3.0, unit="m/s")
