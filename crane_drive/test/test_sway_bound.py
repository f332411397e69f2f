"""The LQG hold bound: its exact covariance against a simulation of the same loop."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from crane_drive import sway_bound
from crane_drive.sway_bound import bound_at_accel, hold_bound, hold_design

MODEL = {"gust_std_m_s2": 0.05, "gust_time_s": 3.0, "angle_noise_rad": 1e-3}


def simulate(rope_m: float, rho: float, steps: int, seed: int) -> tuple[float, float]:
    """Run the designed filter and regulator on the model with sampled noise."""
    d = hold_design(rope_m, rho, **MODEL)
    rng = np.random.default_rng(seed)
    n = d.a.shape[0]
    chol = np.linalg.cholesky(d.q[4:5, 4:5])  # only the gusts are driven
    x, xh = np.zeros(n), np.zeros(n)
    e, u_all = np.empty(steps), np.empty(steps)
    for i in range(steps):
        (c, r), k = d.phases[i % len(d.phases)], d.gains[i % len(d.gains)]
        y = c @ x + np.sqrt(np.diag(r)) * rng.standard_normal(c.shape[0])
        xf = xh + k @ (y - c @ xh)
        u = -float((d.f @ xf)[0])
        e[i], u_all[i] = x[0] + x[2], u
        x = d.a @ x + d.b[:, 0] * u
        x[4] += chol[0, 0] * rng.standard_normal()
        xh = d.a @ xf + d.b[:, 0] * u
    return float(e[3000:].std()), float(u_all[3000:].std())


@pytest.mark.parametrize("rope", [10.0, 30.0])
def test_exact_covariance_matches_simulation(rope):
    bound = hold_bound(rope, 0.1, **MODEL)
    e, a = simulate(rope, 0.1, 100_000, seed=int(rope))
    # 1000 s of a process correlated over a few seconds: a few per cent of sampling error
    assert e == pytest.approx(bound.error_rms_m, rel=0.1)
    assert a == pytest.approx(bound.accel_rms_m_s2, rel=0.1)


def test_more_acceleration_buys_less_error_and_a_better_camera_helps():
    rhos = [1.0, 0.1, 0.01]
    bounds = [hold_bound(20.0, rho, **MODEL) for rho in rhos]
    errors = [b.error_rms_m for b in bounds]
    accels = [b.accel_rms_m_s2 for b in bounds]
    assert errors == sorted(errors, reverse=True)
    assert accels == sorted(accels)
    sharp = hold_bound(20.0, 0.1, **{**MODEL, "angle_noise_rad": 1e-4})
    assert sharp.error_rms_m < 0.8 * bounds[1].error_rms_m


def test_calm_air_needs_nothing():
    b = hold_bound(10.0, 0.1, **{**MODEL, "gust_std_m_s2": 1e-9})
    assert b.error_rms_m < 1e-3
    assert b.accel_rms_m_s2 < 1e-2


def test_bound_at_accel_spends_what_it_is_given():
    b = bound_at_accel(10.0, 0.2, **MODEL)
    assert b.accel_rms_m_s2 == pytest.approx(0.2, rel=1e-3)
    assert b.error_rms_m < hold_bound(10.0, 1.0, **MODEL).error_rms_m


def test_held_load_leans_with_the_gusts():
    # the load's acceleration is -g theta + w: a well held load has theta close to w / g,
    # so the swing about that lean is smaller than the sway itself
    b = hold_bound(10.0, 0.01, **MODEL)
    assert b.swing_std_rad < b.sway_std_rad
    assert b.sway_std_rad > 0.8 * MODEL["gust_std_m_s2"] / 9.81


def test_docstring_examples():
    failures, tried = doctest.testmod(sway_bound)
    assert tried > 0
    assert failures == 0
