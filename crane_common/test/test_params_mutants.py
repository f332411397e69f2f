"""Parameter checks the mutation run (tools/mutation.py) found unpinned.

A ParamSpec's range is inclusive (as a ROS FloatingPointRange / IntegerRange is), its
default's type is the parameter's type, and a refusal names what is wrong.
"""

from __future__ import annotations

import pytest

from crane_common.crane import CraneDescription
from crane_common.params import ParamSpec, checked


def test_the_range_is_inclusive_at_both_ends():
    spec = ParamSpec("gain", 1.0, "a gain", "1/s", min=0.5, max=2.0)
    assert spec.check(0.5) is None and spec.check(2.0) is None
    assert spec.check(0.49) == "gain = 0.49 1/s is below the minimum 0.5 1/s"
    assert spec.check(2.01) == "gain = 2.01 1/s is above the maximum 2.0 1/s"


def test_a_unitless_parameter_is_reported_without_a_unit():
    spec = ParamSpec("steps", 3, "steps", min=1)
    assert spec.check(0) == "steps = 0 is below the minimum 1"


def test_an_integer_parameter_takes_integers_only():
    spec = ParamSpec("steps", 3, "steps", min=1)
    assert spec.check(7) is None
    assert spec.check(2.5) == "steps must be an integer, got 2.5"
    assert spec.check(True) == "steps must be an integer, got True"


def test_a_float_parameter_given_an_integer_is_merged_as_a_float():
    specs = (ParamSpec("mass", 1.0, "mass", "kg"), ParamSpec("steps", 3, "steps"))
    merged = checked(specs, {"mass": 2, "steps": 4})
    assert merged == {"mass": 2.0, "steps": 4}
    assert type(merged["mass"]) is float and type(merged["steps"]) is int


def test_every_unknown_name_is_listed():
    specs = (ParamSpec("mass", 1.0, "mass", "kg"),)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\): knid, mas$"):
        checked(specs, {"mas": 1.0, "knid": 2.0})


def test_a_travel_range_of_zero_length_is_refused():
    with pytest.raises(ValueError, match="crane.trolley_min = 5.0 must be below"):
        CraneDescription(trolley_min=5.0, trolley_max=5.0)
