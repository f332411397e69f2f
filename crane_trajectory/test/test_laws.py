"""Sway-angle laws and their corrected design equations, against paper 001's own relations.

Paper 001 (docs/design.md §1): Eq. (17) is the integrated jerk-limited angle, Eq. (18) its
boundary values, Eq. (19) the force at constant rope, Eq. (20) the design conditions. The
tests rebuild (17) and (19) here from the printed formulas and check the designs against
them, so a slip in the design code cannot hide behind itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from crane_trajectory.bounds import impulse_bound, sway_free_bound
from crane_trajectory.laws import (
    HarmonicShape,
    JerkLimitedShape,
    acceleration_channel,
    force_channel,
    jerk_t12,
)
from crane_trajectory.speed_change import (
    SpeedChangeDesign,
    SpeedChangeDesigner,
    design_speed_change,
)

G = 9.81
M1, M2 = 25_000.0, 30_000.0  # paper 000 Table 1 (trolley, payload)


def paper_alpha_17(t: np.ndarray, t11: float, t12: float, j: float) -> np.ndarray:
    """Eq. (17) as printed (first half of the rise, 0 <= t <= 2 t11 + t12)."""
    t = np.asarray(t, dtype=float)
    a1 = j * t**3 / 6
    tau = t - t11
    a2 = j * (t11**3 / 6 + t11**2 * tau / 2 + t11 * tau**2 / 2)
    tau = t - (t11 + t12)
    a3 = j * (
        t11**3 / 6
        + t11**2 * t12 / 2
        + t11 * t12**2 / 2
        + (t11**2 / 2 + t11 * t12) * tau
        + t11 * tau**2 / 2
        - tau**3 / 6
    )
    return np.where(t <= t11, a1, np.where(t <= t11 + t12, a2, a3))


def paper_force_19(
    alpha: np.ndarray, alpha_dd: np.ndarray, m1: float, m2: float, rope: float
) -> np.ndarray:
    """Eq. (19): F = (m1 + m2) g alpha + m1 L alpha''."""
    return (m1 + m2) * G * alpha + m1 * rope * alpha_dd


def profile(design: SpeedChangeDesign, n: int = 20001) -> tuple[np.ndarray, ...]:
    t = np.linspace(0.0, design.duration, n)
    u = design.unit(t)
    return (t,) + tuple(design.peak * v for v in u)


GRID = [
    (rope, m2, rate)
    for rope in (5.0, 10.0, 20.0, 35.0, 50.0)
    for m2 in (3_000.0, 30_000.0, 80_000.0)
    for rate in (5_000.0, 20_000.0, 200_000.0)
]


def test_eq17_matches_the_shape_and_corrected_eq18() -> None:
    t11, t12 = 0.3, 0.9
    sh = JerkLimitedShape(t11, t12)
    peak = 0.04
    j = peak * sh.jerk
    t = np.linspace(0.0, sh.half, 2001)
    assert_allclose(peak * sh.evaluate(t)[0], paper_alpha_17(t, t11, t12, j), rtol=0, atol=1e-15)
    # (18), middle line corrected: alpha(t11 + t12) includes t11^2 t12 / 2 (printed: dropped)
    a_mid = float(paper_alpha_17(np.array([t11 + t12]), t11, t12, j)[0])
    corrected = j * (t11**3 / 6 + t11**2 * t12 / 2 + t11 * t12**2 / 2)
    printed = j * (t11**3 / 6 + t11 * t12**2 / 2)
    assert a_mid == pytest.approx(corrected, rel=1e-12)
    assert a_mid - printed == pytest.approx(j * t11**2 * t12 / 2, rel=1e-9)
    # (18) last line is right: alpha(2 t11 + t12) = J (t11^3 + 3 t11^2 t12/2 + t11 t12^2/2)
    a_end = float(paper_alpha_17(np.array([sh.half]), t11, t12, j)[0])
    assert a_end == pytest.approx(j * sh.h, rel=1e-12)
    assert a_end == pytest.approx(peak / 2, rel=1e-12)  # half the peak: point symmetry


@pytest.mark.parametrize(("rope", "m2", "rate"), GRID)
def test_corrected_design_meets_eq20(rope: float, m2: float, rate: float) -> None:
    """The design satisfies the conditions (20) evaluated with (17) and (19)."""
    f_max = 20_000.0
    ch = force_channel(M1, m2, rope, G, f_max, rate)
    d = design_speed_change(10.0, (ch,), G)  # long change: full peak
    sh = d.shape
    big_m = M1 + m2
    assert d.peak == pytest.approx(f_max / (big_m * G), rel=1e-12)
    j = d.peak * sh.jerk
    t11, t12 = sh.t11, sh.t12
    # condition 2: alpha(2 t11 + t12) = alpha_max / 2
    a_half = float(paper_alpha_17(np.array([sh.half]), t11, t12, j)[0])
    assert a_half == pytest.approx(f_max / (2 * big_m * G), rel=1e-11)
    lam = M1 * rope / (big_m * G)
    f_peak = float(
        paper_force_19(
            paper_alpha_17(np.array([t11 + t12]), t11, t12, j), np.array([j * t11]), M1, m2, rope
        )[0]
    )
    rate_t11 = big_m * G * j * t11**2 / 2 + M1 * rope * j  # (20) line 3
    if t11 <= math.sqrt(6 * lam / 11):
        # corrected (22): 11 t11^2 + 15 t11 t12 + 3 t12^2 = 6 lambda, and (20) line 1
        assert 11 * t11**2 + 15 * t11 * t12 + 3 * t12**2 == pytest.approx(6 * lam, rel=1e-10)
        assert f_peak == pytest.approx(f_max, rel=1e-10)
    else:
        assert t12 == 0.0 and f_peak < f_max
    # the rate condition is met, with equality when (20) line 3 is the binding term
    assert rate_t11 <= rate * (1 + 1e-9)


@pytest.mark.parametrize(("rope", "m2", "rate"), GRID)
@pytest.mark.parametrize("dv", [0.05, 0.6, 2.0])
def test_force_bounds_sign_and_rate_eq19(rope: float, m2: float, rate: float, dv: float) -> None:
    """0 <= F <= F_max (constant sign) and |F'| <= F'_max over the whole speed change."""
    f_max = 20_000.0
    ch = force_channel(M1, m2, rope, G, f_max, rate)
    d = design_speed_change(dv, (ch,), G)
    t, a0, a1, a2, a3 = profile(d)
    force = paper_force_19(a0, a2, M1, m2, rope)
    assert force.min() >= -1e-9 * f_max
    assert force.max() <= f_max * (1 + 1e-9)
    rate_v = (M1 + m2) * G * a1 + M1 * rope * a3  # dF/dt from (19)
    assert np.abs(rate_v).max() <= rate * (1 + 1e-9)
    # the speed change is exactly dv: g * integral(alpha) (trapezoid on a fine grid)
    assert G * np.trapezoid(a0, t) == pytest.approx(dv, rel=1e-6)
    # the angle and its rate are back to zero, continuous second derivative (no force step)
    assert a0[-1] == pytest.approx(0.0, abs=1e-15) and a1[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.abs(np.diff(force)).max() < rate * (t[1] - t[0]) * 1.01


def test_long_change_reaches_the_force_limit_and_the_rate_limit() -> None:
    ch = force_channel(M1, M2, 10.0, G, 20_000.0, 50_000.0)
    d = design_speed_change(2.0, (ch,), G)
    t, a0, a1, a2, a3 = profile(d)
    force = paper_force_19(a0, a2, M1, M2, 10.0)
    assert force.max() == pytest.approx(20_000.0, rel=1e-4)
    rate = (M1 + M2) * G * a1 + M1 * 10.0 * a3
    assert np.abs(rate).max() <= 50_000.0 * (1 + 1e-9)
    # (20) line 3 binds just before t11: F' = m1 L J + (m1 + m2) g J t11^2 / 2
    u = d.unit(np.array([d.shape.t11 * (1 - 1e-12)]))
    rate_t11 = (M1 + M2) * G * d.peak * u[1][0] + M1 * 10.0 * d.peak * u[3][0]
    assert rate_t11 == pytest.approx(50_000.0, rel=1e-9)
    # a much higher rate limit no longer binds: t11 stops at the T_h minimiser
    fast = design_speed_change(2.0, (force_channel(M1, M2, 10.0, G, 20_000.0, 1e7),), G)
    lam = M1 * 10.0 / ((M1 + M2) * G)
    assert fast.shape.t11 == pytest.approx(math.sqrt(18 * lam / 217), rel=1e-12)
    assert fast.shape.half == pytest.approx(1.3440 * math.sqrt(lam), rel=1e-4)
    # duration = impulse time + one rise (the mean acceleration is g alpha_max)
    t_imp = impulse_bound(2.0, M1 + M2, 20_000.0)
    assert d.duration == pytest.approx(t_imp + d.shape.duration, rel=1e-12)


def test_printed_chain_overshoots_and_changes_sign() -> None:
    """Paper's printed (22)-(26): the force overshoots F_max by ~7 % and changes sign."""
    m1, m2, rope, f_max, rate = M1, M2, 10.0, 20_000.0, 100_000.0
    big_m = m1 + m2
    lam = m1 * rope / (big_m * G)

    def t12_printed(t11: float) -> float:  # (26) as printed
        return -3 * t11 + math.sqrt(32 / 6 * t11**2 + 2 * lam)

    def jerk(t11: float) -> float:  # (25)
        return rate / (m1 * rope + big_m * G * t11**2 / 2)

    def line1(t11: float) -> float:  # (20) line 1 as printed (with the erroneous (18))
        b = t12_printed(t11)
        return jerk(t11) * (big_m * G * (t11**3 / 6 + t11 * b * b / 2) + m1 * rope * t11) - f_max

    t11 = brentq(line1, 1e-3, math.sqrt(6 * lam / 11))
    sh = JerkLimitedShape(t11, t12_printed(t11))
    j = jerk(t11)
    d = SpeedChangeDesign(sh, 2 * j * sh.h, 0.0)
    t, a0, a1, a2, a3 = profile(d)
    force = paper_force_19(a0, a2, m1, m2, rope)
    assert 1.04 < force.max() / f_max < 1.10
    assert force.min() < -0.04 * f_max
    # the corrected design for the same case stays inside [0, F_max]
    ok = design_speed_change(
        0.99 * G * d.peak * sh.duration, (force_channel(m1, m2, rope, G, f_max, rate),), G
    )
    _, b0, _, b2, _ = profile(ok)
    good = paper_force_19(b0, b2, m1, m2, rope)
    assert good.min() >= -1e-9 * f_max and good.max() <= f_max * (1 + 1e-9)


def test_harmonic_law_eq8_and_eq13() -> None:
    rope = 35.0
    ch = force_channel(M1, M2, rope, G, 20_000.0, 20_000.0)
    d = design_speed_change(2.0, (ch,), G, law="harmonic")
    sh = d.shape
    assert isinstance(sh, HarmonicShape)
    assert sh.time_constant == pytest.approx(math.sqrt(rope * M1 / (2 * G * (M1 + M2))))  # (8)
    t, a0, a1, a2, _ = profile(d)
    force = paper_force_19(a0, a2, M1, M2, rope)
    assert force.min() >= -1e-9 and force.max() <= 20_000.0 * (1 + 1e-9)
    # (13) corrected at t = pi T_G: 2a(m1+m2) - a m1 L/(g T_G^2) with a = g alpha_m
    a = G * d.peak / 2
    tg = sh.time_constant
    k = int(np.searchsorted(t, sh.duration)) - 1
    assert force[k] == pytest.approx(
        2 * a * (M1 + M2) - a * M1 * rope / (G * tg**2), abs=20_000.0 * 2e-3
    )
    # and the force steps at t = 0 (the reason for the jerk-limited law): a m1 L/(g T_G^2)
    assert force[1] == pytest.approx(a * M1 * rope / (G * tg**2), rel=1e-3)


def test_acceleration_channel_bounds_the_suspension_point() -> None:
    rope = 20.0
    fch = force_channel(M1, M2, rope, G, 60_000.0, 200_000.0)
    ach = acceleration_channel(rope, G, 0.3, 0.6)
    d = design_speed_change(2.0, (fch, ach), G)
    t, a0, a1, a2, a3 = profile(d)
    acc = G * a0 + rope * a2  # suspension point, small angles
    assert acc.min() >= -1e-12 and acc.max() <= 0.3 * (1 + 1e-9)
    assert np.abs(G * a1 + rope * a3).max() <= 0.6 * (1 + 1e-9)
    force = paper_force_19(a0, a2, M1, M2, rope)
    assert force.min() >= 0.0 and force.max() <= 60_000.0


def test_designer_duration_curve_matches_designs() -> None:
    ch = force_channel(M1, M2, 10.0, G, 20_000.0, 20_000.0)
    des = SpeedChangeDesigner((ch,), G, "jerk_limited", ch.lam, ch.peak / ch.gain)
    dvs = np.linspace(0.01, 3.0, 40)
    exact = np.array([des.design(v).duration for v in dvs])
    assert_allclose(des.duration(dvs), exact, atol=2e-3)
    assert np.all(np.diff(exact) >= 0)  # monotone: a larger speed change never takes less


def test_t12_formula_is_the_positive_root() -> None:
    lam = 0.8
    for t11 in (0.01, 0.2, 0.5):
        t12 = jerk_t12(t11, lam)
        assert 11 * t11**2 + 15 * t11 * t12 + 3 * t12**2 == pytest.approx(6 * lam)
    assert jerk_t12(math.sqrt(6 * lam / 11) * 1.1, lam) == 0.0


def _residual_linear(force: np.ndarray, t: np.ndarray, omega: float) -> float:
    """|int F e^{i w t} dt| (zero iff the force-driven pendulum ends without sway).

    Midpoint rule on the grid ``t`` with ``force`` sampled at the midpoints; put the grid's
    nodes on the force steps (the harmonic law) so they cost no accuracy.
    """
    mid = 0.5 * (t[1:] + t[:-1])
    return abs(np.sum(force * np.exp(1j * omega * mid) * np.diff(t)))


def _piece_grid(d: SpeedChangeDesign, n: int = 8000) -> np.ndarray:
    """Grid with nodes on every piece boundary of the design."""
    b = d.breaks()
    return np.unique(
        np.concatenate([np.linspace(x0, x1, n) for x0, x1 in zip(b[:-1], b[1:], strict=True)])
    )


def test_sway_free_bound_is_a_lower_bound_and_tight_for_whole_periods() -> None:
    omega = 1.4
    # impulse time a whole number of periods: constant F_max is sway-free, bound = T_imp
    t_imp = 3 * 2 * math.pi / omega
    assert sway_free_bound(t_imp, omega) == pytest.approx(t_imp)
    # otherwise strictly above, and below any sway-free profile found here
    for t_imp in (0.5, 2.0, 5.5, 9.0):
        b = sway_free_bound(t_imp, omega)
        assert b > t_imp
        assert b - t_imp >= (2 / omega) * abs(math.sin(omega * b / 2)) - 1e-9
        # F_max, a centred gap, F_max (k = smallest admissible): sway-free, longer than b
        k = 0
        while (2 * k + 1) * math.pi / omega < t_imp / 2:
            k += 1
        total = t_imp / 2 + (2 * k + 1) * math.pi / omega
        gap = total - t_imp
        t = np.linspace(0.0, total, 200_001)
        mid = 0.5 * (t[1:] + t[:-1])
        force = np.where(np.abs(mid - total / 2) < gap / 2, 0.0, 1.0)
        assert _residual_linear(force, t, omega) < 1e-3 * total
        assert total >= b - 1e-9


@pytest.mark.parametrize(("rope", "m2", "rate"), GRID[::4])
def test_laws_respect_both_bounds(rope: float, m2: float, rate: float) -> None:
    f_max = 20_000.0
    ch = force_channel(M1, m2, rope, G, f_max, rate)
    omega = math.sqrt((M1 + m2) * G / (M1 * rope))
    for law in ("jerk_limited", "harmonic"):
        for dv in (0.1, 2.0):
            d = design_speed_change(dv, (ch,), G, law=law)
            t_imp = impulse_bound(dv, M1 + m2, f_max)
            assert d.duration >= sway_free_bound(t_imp, omega) - 1e-9 >= t_imp - 1e-9
            # and it is sway-free for the force-driven linear pendulum (force from (19))
            t = _piece_grid(d)
            u = d.unit(0.5 * (t[1:] + t[:-1]))
            force = paper_force_19(d.peak * u[0], d.peak * u[2], M1, m2, rope)
            assert _residual_linear(force, t, omega) < 1e-6 * f_max * d.duration
