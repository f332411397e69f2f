"""Shaped ramps and the ZV shaper against closed forms and the linear pendulum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_common.shapers import sway_frequency
from crane_drive.shaped_ramp import (
    ImpulseShaper,
    ShapedRamp,
    zv_shaper,
)

G = 9.81


def test_zv_closed_form() -> None:
    omega = math.sqrt(G / 10.0)
    zv = zv_shaper(omega)
    assert_allclose(zv.amplitudes, [0.5, 0.5])
    assert_allclose(zv.times_s, [0.0, math.pi / omega])
    assert zv.centroid_s == pytest.approx(math.pi / omega / 2.0)  # T_s / 2 for ZV
    damped = zv_shaper(omega, 0.1)
    k = math.exp(-0.1 * math.pi / math.sqrt(1 - 0.01))
    assert_allclose(damped.amplitudes, [1 / (1 + k), k / (1 + k)])
    assert damped.times_s[1] == pytest.approx(math.pi / (omega * math.sqrt(1 - 0.01)))


def test_frequencies_match_design_brief() -> None:
    # docs/design.md §3: 0.990 rad/s under a stiff speed loop, 1.469 rad/s force driven
    assert sway_frequency(10.0, G) == pytest.approx(0.990, abs=1e-3)
    assert sway_frequency(
        10.0, G, axis_mass_kg=25_000.0, payload_mass_kg=30_000.0
    ) == pytest.approx(1.469, abs=1e-3)


@pytest.mark.parametrize("v0", [2.0, -1.3])
def test_ramp_value_derivative_distance(v0: float) -> None:
    shaper = zv_shaper(0.99)
    ramp = ShapedRamp(start_s=1.0, initial=v0, rate=0.3, shaper=shaper)
    t = np.linspace(0.0, ramp.end_s + 2.0, 200_001)
    v = np.array([ramp.value(x) for x in t])
    assert v[0] == pytest.approx(v0)
    assert v[-1] == pytest.approx(0.0, abs=1e-12)
    assert ramp.value(ramp.end_s) == pytest.approx(0.0, abs=1e-12)
    # numerical integral from the start equals v0|v0|/(2a) + v0 t_c
    mask = t >= 1.0
    numeric = np.trapezoid(v[mask], t[mask])
    expected = v0 * abs(v0) / (2 * 0.3) + v0 * shaper.centroid_s
    assert numeric == pytest.approx(expected, rel=1e-5)
    assert ramp.distance == pytest.approx(expected)
    assert ramp.integral(1.0, ramp.end_s + 1.0) == pytest.approx(expected, rel=1e-12)
    # derivative against finite differences away from the edges
    for x in (1.5, 3.0, 5.0, 7.0):
        fd = (ramp.value(x + 1e-6) - ramp.value(x - 1e-6)) / 2e-6
        assert ramp.derivative(x) == pytest.approx(fd, abs=1e-6)
    # |dv/dt| never exceeds the rate: a shaped ramp is no harder than the unshaped one
    assert np.max(np.abs(np.diff(v) / np.diff(t))) <= 0.3 * (1 + 1e-6)


def test_mean_derivative_gives_exact_impulse() -> None:
    """Held for a step, the mean derivative moves a mass by exactly the ramp's change."""
    ramp = ShapedRamp(0.0037, 2.0, 0.3, zv_shaper(0.99))  # edges off the sampling grid
    dt = 0.01
    steps = dt * np.arange(int((ramp.end_s + 1.0) / dt))
    mean_sum = sum(ramp.mean_derivative(t, dt) * dt for t in steps)
    assert mean_sum == pytest.approx(-2.0, abs=1e-12)


def _residual_sway(accel, t_end: float, length: float, dt: float = 1e-3) -> float:
    """Linear pendulum under suspension acceleration a(t): L th'' = -g th - a.

    Returns the residual amplitude sqrt(th^2 + (th'/w)^2) at t_end (semi-implicit Euler).
    """
    w2 = G / length
    th = thd = 0.0
    for k in range(int(round(t_end / dt))):
        a = accel(k * dt + 0.5 * dt)
        thd += dt * (-w2 * th - a / length)
        th += dt * thd
    return math.hypot(th, thd / math.sqrt(w2))


def test_zv_shaped_ramp_leaves_no_sway_and_unshaped_does() -> None:
    length = 10.0
    omega = math.sqrt(G / length)
    shaped = ShapedRamp(0.0, 2.0, 0.3, zv_shaper(omega))
    unshaped = ShapedRamp(0.0, 2.0, 0.3, ImpulseShaper((1.0,), (0.0,)))
    t_end = shaped.end_s + 1.0
    res_shaped = _residual_sway(shaped.derivative, t_end, length)
    res_unshaped = _residual_sway(unshaped.derivative, t_end, length)
    # unshaped: each acceleration edge excites a/g; two edges 6.67 s apart
    single = 0.3 / G
    expected_unshaped = 2 * single * abs(math.sin(omega * (2.0 / 0.3) / 2))
    assert res_unshaped == pytest.approx(expected_unshaped, rel=0.02)
    assert res_shaped < 0.01 * res_unshaped


def test_shaper_validation() -> None:
    with pytest.raises(ValueError, match="sum to"):
        ImpulseShaper((0.5, 0.4), (0.0, 1.0))
    with pytest.raises(ValueError, match="non-decreasing"):
        ImpulseShaper((0.5, 0.5), (1.0, 0.0))
    with pytest.raises(ValueError, match=r"times_s\[0\]"):
        ImpulseShaper((1.0,), (-1.0,))
    with pytest.raises(ValueError, match="omega_rad_s"):
        zv_shaper(0.0)
    with pytest.raises(ValueError, match="rate"):
        ShapedRamp(0.0, 1.0, 0.0, zv_shaper(1.0))
