"""Speed loop and force mode: limits, anti-windup, and the linear closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_drive.speed_loop import (
    AxisDrive,
    AxisParams,
    AxisState,
    DriveMode,
    force_mode_step,
    speed_loop_step,
)

G = 9.81


def test_force_and_rate_limits_hold_for_any_input() -> None:
    p = AxisParams()
    rng = np.random.default_rng(1)
    state = AxisState()
    dt = 0.01
    previous = 0.0
    for k in range(2000):
        v_ref = 3.0 * math.sin(0.01 * k) + rng.normal(0.0, 0.5)
        force, state = speed_loop_step(p, state, v_ref, rng.normal(0, 2.0), rng.normal(), dt)
        assert abs(force) <= p.force_max_n * (1 + 1e-12)
        assert abs(force - previous) <= p.force_rate_max_n_s * dt * (1 + 1e-9)
        previous = force


def _mass_step_overshoot(tracking_time_s: float | None) -> float:
    """Pure mass, 1 m/s step without feed-forward, force limit active: peak overshoot [m/s]."""
    p = AxisParams(force_max_n=10_000.0, feedforward=False)
    if tracking_time_s is not None:
        p = p.replace_checked(tracking_time_s=tracking_time_s)
    mass = p.total_mass_kg
    state = AxisState()
    v, dt, peak = 0.0, 0.01, 0.0
    for _ in range(4000):
        force, state = speed_loop_step(p, state, 1.0, 0.0, v, dt)
        v += force / mass * dt
        peak = max(peak, v)
    if tracking_time_s is None:
        assert v == pytest.approx(1.0, abs=1e-3)
    return peak - 1.0


def test_back_calculation_prevents_windup() -> None:
    with_aw = _mass_step_overshoot(None)  # the default T_t
    without_aw = _mass_step_overshoot(1e9)  # back-calculation effectively off
    # 10 kN on 55 t needs 5.5 s for the step: without anti-windup the integrator
    # accumulates about ki * 2.75 m and overshoots by metres per second-ish
    assert without_aw > 0.2
    assert with_aw < 0.02


def test_back_calculation_also_tracks_the_force_rate_limit() -> None:
    """The integrator is driven by the force actually applied after the *rate* limit too, not
    only the force limit: with 20 kN/s and a force limit out of reach, a 1 m/s step
    overshoots by about 0.66 m/s; tracking only the force limit, by about 10 m/s."""
    p = AxisParams(force_max_n=1e7, force_rate_max_n_s=20_000.0, feedforward=False)
    state, v, dt, peak = AxisState(), 0.0, 0.01, 0.0
    for _ in range(6000):
        force, state = speed_loop_step(p, state, 1.0, 0.0, v, dt)
        v += force / p.total_mass_kg * dt
        peak = max(peak, v)
    assert peak - 1.0 < 1.0
    assert v == pytest.approx(1.0, abs=0.05)  # and it settles


def _closed_loop_matrix(p: AxisParams, rope: float) -> np.ndarray:
    """Linearized trolley + pendulum (paper 000, eqs. 13-14) under the continuous PI.

    z = [v, theta, theta_dot, I]; F = -kp v + I (zero reference).
    """
    big_m, m = p.axis_mass_kg, p.payload_mass_kg
    kp, ki = p.kp_n_s_m, p.ki_n_m
    # M v' = F + m g th;  M L th'' = -(M + m) g th - F
    return np.array(
        [
            [-kp / big_m, m * G / big_m, 0.0, 1.0 / big_m],
            [0.0, 0.0, 1.0, 0.0],
            [kp / (big_m * rope), -(big_m + m) * G / (big_m * rope), 0.0, -1.0 / (big_m * rope)],
            [-ki, 0.0, 0.0, 0.0],
        ]
    )


@pytest.mark.parametrize("rope", [2.0, 10.0, 50.0])
def test_default_tuning_stable_stiff_and_sway_at_speed_mode_frequency(rope: float) -> None:
    for p in (
        AxisParams(),
        AxisParams.tuned(175_000.0, 30_000.0, force_max_n=250_000.0),  # gantry
    ):
        eig = np.linalg.eigvals(_closed_loop_matrix(p, rope))
        assert np.max(eig.real) < 0.0
        # the fastest mode is well above the ~1 rad/s sway: a stiff speed loop
        assert np.max(np.abs(eig)) > 3.0
        # the sway pair sits at sqrt(g/L) (the load sees a speed source), not sqrt((M+m)g/(ML))
        # (a finite loop lowers it a little: the pendulum force pushes the axis back)
        sway = eig[np.argmin(np.abs(np.abs(eig) - math.sqrt(G / rope)))]
        assert abs(sway) == pytest.approx(math.sqrt(G / rope), rel=0.08 if rope < 10 else 0.025)
        total = p.axis_mass_kg + p.payload_mass_kg
        force_driven = math.sqrt(total * G / (p.axis_mass_kg * rope))
        assert abs(abs(sway) - math.sqrt(G / rope)) < abs(abs(sway) - force_driven)


def test_tuned_gains_follow_the_rule() -> None:
    p = AxisParams.tuned(25_000.0, 30_000.0, bandwidth_rad_s=8.0, integral_ratio=0.25)
    assert p.kp_n_s_m == pytest.approx(25_000.0 * 8.0)
    assert p.ki_n_m == pytest.approx(25_000.0 * 8.0 * 2.0)
    assert AxisParams().kp_n_s_m == pytest.approx(AxisParams.tuned(25_000.0, 30_000.0).kp_n_s_m)
    assert AxisParams().ki_n_m == pytest.approx(AxisParams.tuned(25_000.0, 30_000.0).ki_n_m)


def test_force_mode_sets_force_from_demand() -> None:
    p = AxisParams(mode=DriveMode.FORCE, force_max_n=20_000.0, force_rate_max_n_s=math.inf)
    force, _ = force_mode_step(p, AxisState(), 0.25, 0.01)
    assert force == pytest.approx(5_000.0)
    force, _ = force_mode_step(p, AxisState(), -3.0, 0.01)  # clipped to -1
    assert force == pytest.approx(-20_000.0)
    limited = p.replace_checked(force_rate_max_n_s=100_000.0)
    force, state = force_mode_step(limited, AxisState(), 1.0, 0.01)
    assert force == pytest.approx(1_000.0)  # 100 kN/s * 10 ms
    force, _ = force_mode_step(limited, state, 1.0, 0.01)
    assert force == pytest.approx(2_000.0)
    # the wrapper maps a velocity reference to the demand v / v_max
    drive = AxisDrive(p)
    assert drive.step(1.0, 0.0, 0.0, 0.01) == pytest.approx(0.5 * 20_000.0)


def test_axis_params_validation() -> None:
    with pytest.raises(ValueError, match=r"force_max_n=-1.*allowed range \(0, inf\]"):
        AxisParams(force_max_n=-1.0)
    with pytest.raises(ValueError, match="kp_n_s_m=nan"):
        AxisParams(kp_n_s_m=float("nan"))
    with pytest.raises(ValueError, match="mode='torque'"):
        AxisParams(mode="torque")  # type: ignore[arg-type]
    assert AxisParams(force_rate_max_n_s=math.inf).force_rate_max_n_s == math.inf
    with pytest.raises(ValueError, match="tracking_time_s=0"):
        AxisParams().replace_checked(tracking_time_s=0.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        AxisParams().replace_checked(kd=1.0)
    drive = AxisDrive(AxisParams())
    with pytest.raises(ValueError, match="payload_mass_kg"):
        drive.set_params(payload_mass_kg=-5.0)
    assert drive.params == AxisParams()  # a rejected change leaves the params alone
