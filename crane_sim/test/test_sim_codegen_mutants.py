"""Gaps the mutation run (tools/mutation.py) found in crane_sim.codegen: its caches
(_TREES, _CACHE) are filled when the plant's kernels are first built, so mutmut, which
forks every mutant from a process whose stats run filled them, never ran the generator.
Here it runs with empty caches on a small definition of this module: inlining, folding
and the RK4 step against the same RK4 written out by hand."""

from __future__ import annotations

import pytest

from crane_sim import codegen


def _spring(x, stiffness):
    force = stiffness * x
    return force


def _oscillator(x, v, *, stiffness, drag, damped, gain):
    spring = _spring(x, stiffness)
    friction = drag * v if damped else 0.0
    return (-(spring + friction) * (0.5 * 2.0) * gain,)


def _rk4(x, v, h, accel):
    k1 = accel(x, v)
    v2 = v + h / 2 * k1
    k2 = accel(x + h / 2 * v, v2)
    v3 = v + h / 2 * k2
    k3 = accel(x + h / 2 * v2, v3)
    v4 = v + h * k3
    k4 = accel(x + h * v3, v4)
    return x + h / 6 * (v + 2.0 * (v2 + v3) + v4), v + h / 6 * (k1 + 2.0 * (k2 + k3) + k4)


@pytest.fixture
def fresh_caches(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(codegen, "_TREES", {})
    monkeypatch.setattr(codegen, "_CACHE", {})


@pytest.mark.usefixtures("fresh_caches")
@pytest.mark.parametrize("damped", [True, False])
def test_a_generated_step_is_rk4_of_the_definition(damped: bool) -> None:
    h = 0.01
    values = {"stiffness": 4.0, "drag": 0.3, "gain": 1.5, "h": h, "h2": h / 2}
    values |= {"h6": h / 6, "hh6": h * h / 6}
    step, f = codegen.make_step(
        _oscillator,
        pos=["x"],
        vel=["v"],
        flags={"damped": damped},
        values=values,
        namespace=codegen.MATH,
        inline={"_spring": _spring},
    )
    drag = 0.3 if damped else 0.0

    def accel(x, v):
        return -(4.0 * x + drag * v) * 1.5

    # f takes the arguments the folded definition still reads (undamped: not v)
    args = (0.2, -0.1) if damped else (0.2,)
    assert f(*args)[0] == pytest.approx(accel(0.2, -0.1), rel=1e-15)
    x, v = 0.2, -0.1
    ex, ev = x, v
    for _ in range(50):
        x, v = step(x, v)
        ex, ev = _rk4(ex, ev, h, accel)
    assert (x, v) == pytest.approx((ex, ev), rel=1e-13, abs=1e-15)
    assert len(codegen._CACHE) == 1  # generated here, once
