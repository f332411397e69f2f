"""The closed sway loop's cores: pendulum model, estimator, control law (no ROS, no plant)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_drive.pendulum import angular_acceleration, pendulum_step, rope_pull
from crane_drive.sway_control import (
    ControlGains,
    SwayAxisLoop,
    SwayControlMode,
    SwayControlParams,
    damping_gains,
    positioning_gains,
)
from crane_drive.sway_estimator import (
    EstimatorHealth,
    EstimatorParams,
    MeasurementStatus,
    SwayEstimator,
)

G = 9.81


# --------------------------------------------------------------------------- pendulum
def test_free_pendulum_conserves_energy():
    """Fixed rope, fixed suspension point: E = g L (1 - cos th) + L^2 om^2 / 2 is constant."""
    el, dt = 12.0, 0.01
    th, om = 0.3, 0.0
    e0 = G * el * (1 - math.cos(th)) + 0.5 * el * el * om * om
    for _ in range(3000):
        th, om = pendulum_step(th, om, 0.0, 0.0, 0.0, el, 0.0, G, dt)
    e1 = G * el * (1 - math.cos(th)) + 0.5 * el * el * om * om
    assert abs(e1 - e0) / e0 < 1e-6


def test_angular_acceleration_matches_a_finite_difference_of_the_load_path():
    """The load at (x + L sin th, -L cos th): its acceleration perpendicular to the rope
    equals (w - g sin th)... checked by differentiating the positions numerically."""
    el0, ld, a, w = 15.0, -0.7, 0.25, 0.08
    th0, om0 = 0.04, -0.02

    def state(t):  # exact Taylor path to second order, built from the model's own alpha
        al = angular_acceleration(th0, om0, a, w, el0, ld, G)
        return th0 + om0 * t + 0.5 * al * t * t, el0 + ld * t, 0.5 * a * t * t

    h = 1e-4
    pts = []
    for t in (-h, 0.0, h):
        th, el, x = state(t)
        pts.append(np.array([x + el * math.sin(th), -el * math.cos(th)]))
    acc = (pts[0] - 2 * pts[1] + pts[2]) / (h * h)
    # the load's equation: m acc = T (-sin, cos) + m (w, -g); perpendicular to the rope
    perp = np.array([math.cos(th0), math.sin(th0)])
    assert acc @ perp == pytest.approx(w * math.cos(th0) - G * math.sin(th0), rel=1e-5)


def test_small_swing_has_the_pendulum_frequency_and_a_lags_as_minus_a_over_g():
    el = 10.0
    assert angular_acceleration(0.0, 0.0, 0.3, 0.0, el, 0.0, G) == pytest.approx(-0.03)
    # steady acceleration: the pendulum swings about -a/g
    th, om, dt, a = 0.0, 0.0, 0.005, 0.3
    seen = []
    for _ in range(int(2 * math.pi * math.sqrt(el / G) / dt)):
        th, om = pendulum_step(th, om, a, a, 0.0, el, 0.0, G, dt)
        seen.append(th)
    assert (max(seen) + min(seen)) / 2 == pytest.approx(-math.atan(a / G), rel=2e-3)


def test_rope_pull_of_a_load_leaning_in_the_wind_is_g_tan_theta():
    w = 0.1
    th = math.atan(w / G)  # the equilibrium lean
    assert angular_acceleration(th, 0.0, 0.0, w, 20.0, 0.0, G) == pytest.approx(0.0, abs=1e-15)
    assert rope_pull(th, 0.0, 0.0, w, 20.0, G) == pytest.approx(G * math.tan(th))


# -------------------------------------------------------------------------- estimator
def _swing(est, t_end, el=10.0, amp=0.02, latency=0.05, frame=0.05, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    w = math.sqrt(G / el)
    dt = 0.01
    for k in range(int(round(t_end / dt)) + 1):
        t = k * dt
        est.predict(t, 0.0, el, 0.0)
        sample_t = t - latency
        if sample_t >= 0 and abs(sample_t / frame - round(sample_t / frame)) < 1e-6:
            est.measure(sample_t, amp * math.cos(w * sample_t) + noise * rng.standard_normal())
    return amp * math.cos(w * t_end), -amp * w * math.sin(w * t_end)


def test_estimator_predicts_over_the_latency():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-4))
    angle, rate = _swing(est, 20.0, latency=0.1)
    assert est.angle == pytest.approx(angle, abs=2e-4)
    assert est.rate == pytest.approx(rate, abs=5e-4)
    # the newest reading is 0.1 s old: a held reading would be off by about rate * 0.1
    assert abs(est.angle - angle) < 0.2 * abs(rate) * 0.1 + 1e-4
    assert est.health() is EstimatorHealth.OK


def test_estimator_averages_noise():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    errors = []
    for t_end in np.arange(10.0, 30.0, 1.0):
        est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
        angle, _ = _swing(est, float(t_end), noise=1e-3, seed=int(t_end))
        errors.append(est.angle - angle)
    assert np.std(errors) < 0.7e-3  # better than one 1 mrad reading


def test_estimator_rejects_nan_lost_and_outliers_and_counts_them():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    _swing(est, 5.0, noise=1e-3)
    t = 5.0
    assert est.measure(t, math.nan) == "non_finite"
    assert est.measure(t, 0.0, MeasurementStatus.LOST) == "lost"
    assert est.measure(t, 0.0, MeasurementStatus.HELD) == "held"
    assert est.measure(t, est.angle + 0.5) == "outlier"
    assert est.measure(t - 10.0, est.angle) == "too_old"
    c = est.counters
    assert (c.non_finite, c.lost, c.held, c.outliers, c.too_old) == (1, 1, 1, 1, 1)


def test_estimator_health_without_measurements_and_relock_after_outliers():
    p = EstimatorParams(angle_noise_rad=1e-3, max_age_s=0.5, relock_after=4)
    est = SwayEstimator(p)
    assert est.health() is EstimatorHealth.NO_MEASUREMENT
    _swing(est, 5.0, noise=1e-3)
    assert est.health() is EstimatorHealth.OK
    for k in range(1, 61):  # 0.6 s of prediction without a reading
        est.predict(5.0 + 0.01 * k, 0.0, 10.0, 0.0)
    assert est.health() is EstimatorHealth.NO_MEASUREMENT
    for k in range(4):
        assert est.measure(est._t - 0.05, 0.3 + 0.001 * k) == "outlier"
    assert est.counters.relocks == 1
    assert est.measure(est._t - 0.05, 0.31) == "accepted"  # wide covariance: locks on again


def test_a_stuck_sensor_is_named_while_the_load_moves():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    _swing(est, 5.0, amp=0.05, noise=1e-3)
    frozen = 0.01234
    results = []
    for k in range(1, 40):
        t = 5.0 + 0.01 * k
        est.predict(t, 0.0, 10.0, 0.0)
        if k % 5 == 0:
            results.append(est.measure(t - 0.05, frozen))
    assert "stuck" in results
    assert est.health() in (EstimatorHealth.STUCK, EstimatorHealth.OUTLIERS)


def test_a_load_at_rest_repeating_one_reading_is_not_stuck():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    for k in range(500):
        t = 0.01 * k
        est.predict(t, 0.0, 10.0, 0.0)
        if k % 5 == 0:
            assert est.measure(t, 0.01) in ("accepted",)
    assert est.health() is EstimatorHealth.OK


# ---------------------------------------------------------------------------- the loop
@pytest.mark.parametrize("rope", [2.0, 10.0, 30.0, 50.0])
def test_both_laws_are_stable_on_the_linear_model(rope):
    w = ControlGains()
    k = damping_gains(rope, G, w)
    a = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, -G / rope, 0]])
    b = np.array([0, 1, 0, -1 / rope])
    assert np.all(np.linalg.eigvals(a - np.outer(b, k)).real < 0)
    k = positioning_gains(rope, G, w)
    a = np.zeros((5, 5))
    a[0, 1] = a[1, 2] = a[3, 4] = 1.0
    a[2, 3], a[4, 3] = -G, -G / rope
    b = np.array([0, 0, 0, 0, -1 / rope])
    assert np.all(np.linalg.eigvals(a - np.outer(b, k)).real < 0)


def test_gain_schedule_interpolates_between_grid_points():
    loop = SwayAxisLoop()
    k10 = loop.schedule.gains(SwayControlMode.DAMPING, 10.0)
    assert_allclose(k10, damping_gains(10.0, G, ControlGains()), rtol=0.02)


def _release(mode, th0=0.05, el=10.0, steps=1500, lost=None, noise=0.0):
    """An ideal acceleration-source trolley under a pendulum released at th0 (reading 20 Hz,
    50 ms late). Returns the true angle, position and correction per step."""
    rng = np.random.default_rng(1)
    loop = SwayAxisLoop(SwayControlParams())
    th, om, x, v, dt = th0, 0.0, 0.0, 0.0, 0.01
    hist, out = [], []
    for k in range(steps):
        t = k * dt
        hist.append(th)
        reading = None
        if k % 5 == 0 and k >= 5:
            status = MeasurementStatus.FRESH
            angle = hist[k - 5] + noise * rng.standard_normal()
            if lost is not None and lost[0] <= t < lost[1]:
                status, angle = MeasurementStatus.LOST, math.nan
            reading = ((k - 5) * dt, angle, status)
        cmd = loop.step(t, x, v, el, 0.0, 0.0, 0.0, reading, mode)
        u = cmd.acceleration_m_s2
        out.append((th, x, u, cmd.weight))
        th, om = pendulum_step(th, om, u, u, 0.0, el, 0.0, G, dt)
        x, v = x + v * dt + 0.5 * u * dt * dt, v + u * dt
    return np.array(out), loop


def test_damping_takes_out_an_initial_sway_and_the_trolley_returns():
    out, loop = _release(SwayControlMode.DAMPING, noise=1e-3)
    th, x, u = out[:, 0], out[:, 1], out[:, 2]
    t = np.arange(len(th)) * 0.01
    assert np.all(np.abs(10.0 * th[t >= 8.0]) < 0.05)
    assert abs(x[-1]) < 0.1
    assert np.all(np.abs(u) <= 0.3 + 1e-12)
    # the same with the loop off: the load swings on
    off, _ = _release(SwayControlMode.OFF)
    assert np.abs(10.0 * off[:, 0][t >= 8.0]).max() > 0.4


def test_sensor_loss_fades_the_loop_out_without_a_jump_and_back_in():
    out, loop = _release(SwayControlMode.DAMPING, lost=(4.0, 6.0), steps=1200)
    weight, u = out[:, 3], out[:, 2]
    t = np.arange(len(u)) * 0.01
    assert weight[(t > 3.0) & (t < 4.0)].min() == pytest.approx(1.0)
    assert weight[(t > 6.0) & (t < 6.2)].max() < 1e-9  # faded out after the loss
    assert weight[-1] == pytest.approx(1.0)  # and back in
    assert np.abs(np.diff(u)).max() <= 3.0 * 0.01 + 1e-12  # never more than the jerk limit
    assert loop.counters.fade_outs == 1 and loop.counters.fade_ins == 2


def test_a_saturated_correction_is_counted():
    out, loop = _release(SwayControlMode.DAMPING, th0=0.2, steps=300)
    assert np.abs(out[:, 2]).max() == pytest.approx(0.3)
    assert loop.counters.saturated_steps > 0


def test_params_are_validated():
    with pytest.raises(ValueError, match="accel_max_m_s2"):
        SwayControlParams(accel_max_m_s2=0.0)
    with pytest.raises(ValueError, match="gains.load_offset_m"):
        SwayControlParams(gains=ControlGains(load_offset_m=-1.0))


def test_bridge_warns_while_the_loop_is_out_and_counts_on_diagnostics():
    from crane_drive.arbitration import Reference, Source
    from crane_drive.bridge import BridgeParams, DriveBridge, DriveState, SwayReading

    bridge = DriveBridge(BridgeParams(sway_mode=SwayControlMode.POSITIONING))
    levels, notes = [], []
    for k in range(300):
        t = 0.01 * k
        bridge.on_state(DriveState(t, rope_length=10.0))
        bridge.on_reference(Source.SHAPER, Reference(t, active=False))
        if 100 <= k < 200 and k % 5 == 0:  # the camera sees the load for one second
            bridge.on_sway(SwayReading(t, 1e-4 * math.sin(k), 0.0, age_s=0.0))
        cmd = bridge.step(t)
        levels.append(cmd.level)
        notes.append(cmd.sway_note)
    assert levels[50] == 1 and "trolley no_measurement" in notes[50]
    assert levels[180] == 0 and notes[180] == ""
    assert levels[299] == 1  # lost again after max_age_s
    counters = bridge.sway_counters()
    assert counters["trolley_estimator_accepted"] == 20
    assert "trolley_sway_saturated_steps" in counters
    # a reading not newer than the last one is not applied twice
    assert not bridge.on_sway(SwayReading(1.0, 0.0, 0.0))


def test_a_reset_forgets_the_estimate_but_keeps_the_counts():
    est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    _swing(est, 2.0, noise=1e-3)
    est.measure(2.0, math.nan)
    accepted = est.counters.accepted
    assert accepted > 0
    est.reset()
    assert est.health() is EstimatorHealth.NO_MEASUREMENT and est.angle == 0.0
    assert (est.counters.accepted, est.counters.non_finite) == (accepted, 1)


def test_the_gain_tables_are_designed_once_per_design_and_shared():
    import dataclasses

    from crane_drive.sway_control import ControlGains, GainSchedule, damping_gains

    params = SwayControlParams()
    a, b = GainSchedule(params), GainSchedule(SwayControlParams())
    assert a._tables is b._tables  # the same design: one set of tables
    # what is shared is what a schedule of its own computes, bit for bit
    rope = math.exp(a._log_ropes[7])
    assert (
        list(a._tables[SwayControlMode.DAMPING][7])
        == damping_gains(rope, params.gravity_m_s2, params.gains).tolist()
    )
    stiffer = dataclasses.replace(params, gains=ControlGains(trolley_offset_m=0.25))
    c = GainSchedule(stiffer)
    assert c._tables is not a._tables
    assert c.gains(SwayControlMode.DAMPING, 10.0) != a.gains(SwayControlMode.DAMPING, 10.0)
    # the shared tables cannot be changed, nor through a schedule's answer
    with pytest.raises(TypeError):
        a._tables[SwayControlMode.DAMPING] = ()  # type: ignore[index]
    k = a.gains(SwayControlMode.DAMPING, 1.0)
    k[0] = 0.0
    assert a.gains(SwayControlMode.DAMPING, 1.0)[0] != 0.0
