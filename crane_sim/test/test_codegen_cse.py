"""The generated code computes a repeated subexpression once, and gives the same floats."""

from __future__ import annotations

import ast
import math
import random

from crane_sim.codegen import _common_subexpressions


def _shared(src: str, args: list[str]) -> str:
    body = ast.parse(src).body
    return "\n".join(ast.unparse(s) for s in _common_subexpressions(body, args))


def test_a_repeated_product_is_computed_once_before_its_first_use():
    src = "ca = sqrt(1.0 - sa * sa)\nax = (rx - ca) / (m + sa * sa)\nreturn ax"
    assert _shared(src, ["sa", "rx", "m"]) == (
        "_c0 = sa * sa\nca = sqrt(1.0 - _c0)\nax = (rx - ca) / (m + _c0)\nreturn ax"
    )


def test_a_name_that_holds_the_expression_is_read_instead():
    src = "d = 2.0 * ld\nr = d * w + 2.0 * ld * c\nreturn r"
    assert _shared(src, ["ld", "w", "c"]) == "d = 2.0 * ld\nr = d * w + d * c\nreturn r"


def test_only_whole_subtrees_and_names_with_one_value_are_shared():
    # (a * b) * c and a * (b * c) are different floats: nothing is shared
    assert _shared("x = a * b * c\ny = a * (b * c)\nreturn x + y", ["a", "b", "c"]) == (
        "x = a * b * c\ny = a * (b * c)\nreturn x + y"
    )
    # t changes between the two t * t: they are not the same value
    src = "u = t * t\nt = t + 1.0\nv = t * t\nreturn u + v"
    assert _shared(src, ["t"]) == src
    # an argument assigned in the body is not one value either
    src = "u = a * a\na = 2.0\nreturn u + a * a"
    assert _shared(src, ["a"]) == src


def test_the_shared_code_gives_the_same_bits():
    src = (
        "def f(sa, wa, rope, m):\n"
        "    ca = math.sqrt(1.0 - sa * sa)\n"
        "    rx = rope * sa * wa * wa + m * sa * sa\n"
        "    ax = (rx - m * ca * sa * sa) / (m + sa * sa)\n"
        "    return (ax, rope * sa * wa * wa / (1.0 - sa * sa))"
    )
    fdef = ast.parse(src).body[0]
    assert isinstance(fdef, ast.FunctionDef)
    shared = ast.unparse(
        ast.fix_missing_locations(
            ast.Module(
                body=[
                    ast.FunctionDef(
                        name="f",
                        args=fdef.args,
                        body=_common_subexpressions(fdef.body, ["sa", "wa", "rope", "m"]),
                        decorator_list=[],
                        returns=None,
                        type_params=[],  # type: ignore[call-arg]
                        lineno=0,
                    )
                ],
                type_ignores=[],
            )
        )
    )
    # sa * sa, 1.0 - sa * sa and rope * sa * wa * wa once each; m * sa * sa is (m * sa) * sa
    assert shared.count("rope * sa * wa * wa") == 1 and shared.count("1.0 - ") == 1
    assert shared.count("(sa * sa)") == 0 and "m * sa * sa" in shared
    plain: dict = {"math": math}
    fast: dict = {"math": math}
    exec(src, plain)
    exec(shared, fast)
    rng = random.Random(3)
    for _ in range(1000):
        args = (rng.uniform(-0.9, 0.9), rng.gauss(0, 1), rng.uniform(2, 50), rng.uniform(1, 9))
        assert fast["f"](*args) == plain["f"](*args)
