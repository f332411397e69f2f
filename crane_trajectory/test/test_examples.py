"""The Examples sections of the planner's public API run and give what they say."""

import doctest

import pytest

from crane_trajectory import laws, planner


@pytest.mark.parametrize("module", [laws, planner], ids=lambda m: m.__name__)
def test_the_docstring_examples_hold(module) -> None:
    failures, tried = doctest.testmod(module)
    assert tried > 0, f"{module.__name__} has no examples"
    assert failures == 0
