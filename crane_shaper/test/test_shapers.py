"""Shaper table: closed forms, invariants, zero residual at the design point, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_shaper.sensitivity import insensitivity_band, residual_vibration
from crane_shaper.shapers import (
    EI_VIBRATION_TOLERANCE,
    SHAPER_KINDS,
    SHAPERS,
    get_spec,
    make_shaper,
    shaper_phases,
    zv_dn_shaper,
)

V = EI_VIBRATION_TOLERANCE
OMEGA = math.sqrt(9.81 / 10.0)  # speed-controlled trolley, 10 m rope [rad/s]
#: kinds whose residual vanishes at the design frequency; EI and EI3 put a hump of height V there
ZERO_AT_DESIGN = ("zv", "mzv", "zvd", "zvdd", "ei2")
HUMP_AT_DESIGN = ("ei", "ei3")


def _k(zeta: float) -> float:
    return math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def _half_period(omega: float, zeta: float) -> float:
    return math.pi / (omega * math.sqrt(1.0 - zeta * zeta))


def test_table_has_the_issue_kinds():
    assert set(SHAPER_KINDS) == {"none", "zv", "zvd", "zvdd", "mzv", "ei", "ei2", "ei3"}
    for spec in SHAPERS.values():
        assert 0.0 < spec.max_damping_ratio < 1.0
        assert spec.min_frequency_rad_s > 0.0


@pytest.mark.parametrize("kind", SHAPER_KINDS)
@pytest.mark.parametrize("zeta_fraction", [0.0, 0.3, 1.0])
def test_amplitudes_positive_sum_one_first_time_zero(kind, zeta_fraction):
    zeta = zeta_fraction * SHAPERS[kind].max_damping_ratio
    a, t = make_shaper(kind, OMEGA, zeta)
    assert a.shape == t.shape
    assert np.all(a > 0.0)
    assert a.sum() == pytest.approx(1.0, abs=1e-12)
    assert t[0] == 0.0
    assert np.all(np.diff(t) > 0.0)


@pytest.mark.parametrize("kind", ZERO_AT_DESIGN)
@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1])
def test_zero_residual_at_design_frequency(kind, zeta):
    a, t = make_shaper(kind, OMEGA, zeta)
    assert residual_vibration(a, t, OMEGA, zeta) < 1e-12


@pytest.mark.parametrize("kind", HUMP_AT_DESIGN)
@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1])
def test_one_and_three_hump_ei_sit_at_the_tolerance(kind, zeta):
    # By the EI definition the residual at the modelled frequency is the tolerance V (the
    # curve's hump), with zeros on either side. Damping (A_j ~ a_j exp(-z w t_j), normalized)
    # scales that value by exp(-z w t_N) / sum_k a_k exp(-z w t_k).
    a, t = make_shaper(kind, OMEGA, zeta)
    a0, _ = make_shaper(kind, OMEGA, 0.0)
    decay = np.exp(-zeta * OMEGA * t)
    expected = V * decay[-1] / np.sum(a0 * decay)
    assert residual_vibration(a, t, OMEGA, zeta) == pytest.approx(expected, rel=1e-9)
    assert expected <= V


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2])
def test_zv_zvd_zvdd_closed_forms(zeta):
    k = _k(zeta)
    half = _half_period(OMEGA, zeta)
    a, t = make_shaper("zv", OMEGA, zeta)
    assert_allclose(a, [1.0 / (1.0 + k), k / (1.0 + k)], rtol=1e-12)
    assert_allclose(t, [0.0, half], rtol=1e-12)
    a, t = make_shaper("zvd", OMEGA, zeta)  # docs/design.md §3: [1, 2K, K^2]/(1+K)^2
    assert_allclose(a, np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2, rtol=1e-12)
    assert_allclose(t, [0.0, half, 2.0 * half], rtol=1e-12)
    a, t = make_shaper("zvdd", OMEGA, zeta)  # paper 000 Eqs. 35-39
    d = 1.0 + 3.0 * k + 3.0 * k * k + k**3
    assert_allclose(a, np.array([1.0, 3.0 * k, 3.0 * k * k, k**3]) / d, rtol=1e-12)
    assert_allclose(t, half * np.arange(4), rtol=1e-12, atol=1e-15)


def test_paper_timing_for_both_drive_modes():
    # docs/design.md §3: speed loop sqrt(g/l) -> half period 3.172 s, force drive 2.139 s.
    assert make_shaper("zv", math.sqrt(9.81 / 10.0))[1][1] == pytest.approx(3.172, abs=1e-3)
    omega_force = math.sqrt((25e3 + 30e3) * 9.81 / (25e3 * 10.0))
    assert make_shaper("zv", omega_force)[1][1] == pytest.approx(2.139, abs=1e-3)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_zv_dn_residual_is_power_of_zv(n):
    # Undamped ZV-D^n: V(r) = |cos(pi r / 2)|^(n+1).
    a, t = zv_dn_shaper(OMEGA, 0.0, n)
    r = np.linspace(0.0, 2.0, 201)
    assert_allclose(
        residual_vibration(a, t, r * OMEGA), np.abs(np.cos(np.pi * r / 2)) ** (n + 1), atol=1e-12
    )
    assert a.size == n + 2
    assert_allclose(a, [math.comb(n + 1, j) / 2 ** (n + 1) for j in range(n + 2)], rtol=1e-12)


@pytest.mark.parametrize("kind", ["ei", "ei2", "ei3"])
def test_ei_family_humps_stay_near_tolerance_up_to_the_damping_limit(kind):
    a, t = make_shaper(kind, OMEGA, 0.0)
    band = insensitivity_band(a, t, OMEGA)
    for zeta in np.linspace(0.0, SHAPERS[kind].max_damping_ratio, 4):
        a, t = make_shaper(kind, OMEGA, zeta)
        r = np.linspace(band.low_ratio, band.high_ratio, 4001)
        assert np.max(residual_vibration(a, t, r * OMEGA, zeta)) <= 1.25 * V


def test_zv_dn_rejects_bad_order():
    with pytest.raises(ValueError, match="derivatives"):
        zv_dn_shaper(OMEGA, 0.0, -1)
    with pytest.raises(ValueError, match="derivatives"):
        zv_dn_shaper(OMEGA, 0.0, 1.5)


def test_mzv_closed_form_and_second_zero():
    a, t = make_shaper("mzv", OMEGA, 0.0)
    period = 2.0 * math.pi / OMEGA
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    assert_allclose(a, [a1, math.sqrt(2.0) - 1.0, a1], rtol=1e-12)
    assert_allclose(t, [0.0, 3.0 * period / 8.0, 3.0 * period / 4.0], rtol=1e-12)
    # Its second zero, at 5/3 of the design frequency (phase spacing 5 pi / 4).
    assert residual_vibration(a, t, 5.0 / 3.0 * OMEGA) < 1e-12


def test_ei_closed_form():
    a, t = make_shaper("ei", OMEGA, 0.0)
    assert_allclose(a, [(1 + V) / 4, (1 - V) / 2, (1 + V) / 4], rtol=1e-12)
    assert_allclose(t, [0.0, math.pi / OMEGA, 2 * math.pi / OMEGA], rtol=1e-12)
    # Zeros where (1+V)/2 cos(pi r) + (1-V)/2 = 0, symmetric about r = 1.
    r0 = math.acos(-(1 - V) / (1 + V)) / math.pi
    for r in (r0, 2.0 - r0):
        assert residual_vibration(a, t, r * OMEGA) < 1e-12


@pytest.mark.parametrize("kind, humps", [("ei2", 2), ("ei3", 3)])
def test_multi_hump_ei_humps_reach_exactly_the_tolerance(kind, humps):
    # The closed forms are built so that every hump of the curve touches V and no more.
    a, t = make_shaper(kind, OMEGA, 0.0)
    r = np.linspace(0.4, 1.6, 120_001)
    v = residual_vibration(a, t, r * OMEGA)
    inner = (v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])
    peaks = v[1:-1][inner]
    peaks = peaks[peaks > 0.5 * V]
    assert peaks.size == humps
    assert_allclose(peaks, V, rtol=1e-6)


def test_ei2_and_ei3_closed_form_values():
    x = (V * V * (math.sqrt(1 - V * V) + 1)) ** (1 / 3)
    a1 = (3 * x * x + 2 * x + 3 * V * V) / (16 * x)
    assert_allclose(make_shaper("ei2", OMEGA)[0], [a1, 0.5 - a1, 0.5 - a1, a1], rtol=1e-12)
    b1 = (1 + 3 * V + 2 * math.sqrt(2 * V * (V + 1))) / 16
    b2 = (1 - V) / 4
    assert_allclose(make_shaper("ei3", OMEGA)[0], [b1, b2, 1 - 2 * (b1 + b2), b2, b1], rtol=1e-12)


def test_none_is_a_unit_impulse():
    a, t = make_shaper("none", OMEGA)
    assert_allclose(a, [1.0])
    assert_allclose(t, [0.0])


def test_phases_form_scales_with_frequency():
    for kind in SHAPER_KINDS:
        a, phases = shaper_phases(kind, 0.05)
        a2, t2 = make_shaper(kind, 0.7, 0.05)
        assert_allclose(a, a2, rtol=1e-12)
        assert_allclose(phases / 0.7, t2, rtol=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "abc"])
def test_frequency_is_validated(bad):
    with pytest.raises(ValueError, match="natural_frequency_rad_s"):
        make_shaper("zvd", bad, 0.0)


def test_frequency_below_the_table_minimum_is_rejected():
    spec = get_spec("ei3")
    with pytest.raises(ValueError, match="natural_frequency_rad_s"):
        make_shaper("ei3", 0.5 * spec.min_frequency_rad_s)


@pytest.mark.parametrize(
    "kind, zeta", [("zvd", -0.1), ("zvd", 1.0), ("ei3", 0.5), ("zv", math.nan)]
)
def test_damping_is_validated(kind, zeta):
    with pytest.raises(ValueError, match="damping_ratio"):
        make_shaper(kind, OMEGA, zeta)


def test_unknown_kind_names_the_valid_ones():
    with pytest.raises(ValueError, match="zvd"):
        make_shaper("posicast", OMEGA)
    assert get_spec(" ZVD ").name == "zvd"
