"""Gaps the mutation run (tools/mutation.py) found in the sway loop: the positioning law's
integral (its sign), the correction the command reports, the laws' LQR weights and the
estimator's transition matrix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_drive.pendulum import pendulum_step
from crane_drive.sway_control import (
    ControlGains,
    MeasurementStatus,
    SwayAxisLoop,
    SwayControlMode,
    SwayControlParams,
    damping_gains,
    positioning_gains,
)
from crane_drive.sway_estimator import EstimatorParams, SwayEstimator


def test_positioning_holds_the_load_on_its_reference_against_a_steady_push() -> None:
    """The class docstring's setting (10 m rope, camera 20 Hz / 50 ms, the trolley an ideal
    acceleration source) in POSITIONING mode, the load released at 0.05 rad and pushed
    along +x at 0.05 m/s^2 throughout: the law's integral brings the load back onto the
    reference (the trolley's start), the trolley standing off upwind of it."""
    loop = SwayAxisLoop(SwayControlParams())
    th, om, x, v, dt, el, g, push = 0.05, 0.0, 0.0, 0.0, 0.01, 10.0, 9.81, 0.05
    history, errors = [], []
    for k in range(3000):
        t = k * dt
        history.append(th)
        reading = None
        if k % 5 == 0 and k >= 5:
            reading = ((k - 5) * dt, history[k - 5], MeasurementStatus.FRESH)
        cmd = loop.step(t, x, v, el, 0.0, 0.0, 0.0, reading, SwayControlMode.POSITIONING)
        u = cmd.acceleration_m_s2
        assert cmd.correction_m_s2 == u  # the reference asks for no acceleration
        th, om = pendulum_step(th, om, u, u, push, el, 0.0, g, dt)
        x, v = x + v * dt + 0.5 * u * dt * dt, v + u * dt
        errors.append(x + el * math.sin(th))  # the load's offset from the reference, 0
    assert cmd.disturbance_m_s2 == pytest.approx(push, rel=0.05)
    assert max(abs(e) for e in errors[-500:]) < 2e-3  # the last 5 s: on the reference
    assert abs(errors[-1]) < abs(errors[-1000]) + 1e-4  # and not drifting off
    # the trolley stands upwind so the rope's pull balances the push: tan(th) = push / g
    assert th == pytest.approx(math.atan(push / g), rel=0.02)
    assert x == pytest.approx(-el * math.sin(th), abs=2e-3)


def _bryson_lqr(a, b, weights, r_weight):
    from scipy.linalg import solve_continuous_are

    q = np.diag([1.0 / w**2 for w in weights])
    r = np.array([[1.0 / r_weight**2]])
    p = solve_continuous_are(a, b, q, r)
    return (np.linalg.solve(r, b.T @ p)).ravel()


@pytest.mark.parametrize("rope", [5.0, 10.0, 30.0])
def test_the_laws_gains_are_the_lqr_of_their_documented_model_and_weights(rope: float):
    """Bryson's rule (ControlGains): each state weighted by 1 / (its largest acceptable
    deviation)^2, the sway as the load's displacement L phi; the models as the laws'
    docstrings state them."""
    g, w = 9.81, ControlGains()
    # positioning: (int p, p, p', phi, phi'), p'' = -g phi, phi'' = -g/L phi - u/L
    a = np.zeros((5, 5))
    a[0, 1] = a[1, 2] = a[3, 4] = 1.0
    a[2, 3], a[4, 3] = -g, -g / rope
    b = np.array([[0.0], [0.0], [0.0], [0.0], [-1.0 / rope]])
    weights = (
        w.load_integral_m_s,
        w.load_offset_m,
        w.load_speed_m_s,
        w.sway_offset_m / rope,
        w.sway_speed_m_s / rope,
    )
    np.testing.assert_allclose(
        positioning_gains(rope, g, w), _bryson_lqr(a, b, weights, w.correction_m_s2), rtol=1e-8
    )
    # damping: (dx, dx', phi, phi'), dx'' = u, phi'' = -g/L phi - u/L
    a = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, -g / rope, 0]], dtype=float)
    b = np.array([[0.0], [1.0], [0.0], [-1.0 / rope]])
    weights = (
        w.trolley_offset_m,
        w.trolley_speed_m_s,
        w.damping_sway_offset_m / rope,
        w.damping_sway_speed_m_s / rope,
    )
    np.testing.assert_allclose(
        damping_gains(rope, g, w), _bryson_lqr(a, b, weights, w.damping_correction_m_s2), rtol=1e-8
    )


@pytest.mark.parametrize(("rope", "rate"), [(10.0, 0.0), (10.0, 0.5), (4.0, -1.5)])
def test_the_estimators_transition_is_the_matrix_exponential_of_its_model(rope, rate):
    """Phi = expm(A h) of A = [[0, 1, 0], [-g/L, -2 L'/L, 1/L], [0, 0, 0]] (the state
    theta, theta', w), to the third order its docstring keeps: below 1e-8 at h = 0.01 s."""
    from scipy.linalg import expm

    est = SwayEstimator(EstimatorParams())
    h, g = 0.01, est.params.gravity_m_s2
    a = np.array([[0.0, 1.0, 0.0], [-g / rope, -2.0 * rate / rope, 1.0 / rope], [0, 0, 0]])
    phi, phi_t, _ = est._transition(rope, rate, h)
    np.testing.assert_allclose(phi, expm(a * h), rtol=0, atol=1e-8)
    np.testing.assert_array_equal(phi_t, phi.T)
