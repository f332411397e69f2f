"""drive_node's parameters onto the bridge (no unit test reached build_params before the
mutation run, tools/mutation.py): every parameter must land where the bridge reads it."""

from __future__ import annotations

import pytest

from crane_common import crane as crane_desc
from crane_common.params import defaults
from crane_drive.config import NODE_SPECS, build_params


def values(**overrides) -> dict:
    merged = {**defaults(NODE_SPECS), **defaults(crane_desc.SPECS)}
    merged.update({k.replace("__", "."): v for k, v in overrides.items()})
    return merged


def test_the_node_parameters_reach_the_bridge():
    params = build_params(
        values(
            drive_mode="force",
            control_rate=250.0,
            command_timeout=0.3,
            state_timeout=0.4,
            soft_limit_margin=1.5,
            sway_control__mode="damping",
            sway_control__sensor_noise=2e-3,
            sway_control__fade_time=3.0,
        )
    )
    assert params.trolley.mode.value == "force" and params.gantry.mode.value == "force"
    assert params.control_period_s == pytest.approx(1.0 / 250.0)
    assert params.arbiter.command_timeout_s == pytest.approx(0.3)
    assert params.arbiter.state_timeout_s == pytest.approx(0.4)
    assert params.trolley_limits.margin_m == pytest.approx(1.5)
    assert params.gantry_limits.margin_m == pytest.approx(1.5)
    assert params.sway_mode.value == "damping"
    for sway in (params.trolley_sway, params.gantry_sway):
        assert sway.fade_time_s == pytest.approx(3.0)
        assert sway.estimator.angle_noise_rad == pytest.approx(2e-3)


def test_the_crane_description_sets_each_axis_limits_masses_and_gravity():
    crane = crane_desc.CraneDescription()
    params = build_params(values(crane__gravity=9.5))
    assert params.gravity_m_s2 == pytest.approx(9.5)
    assert params.trolley_sway.estimator.gravity_m_s2 == pytest.approx(9.5)
    t, g = params.trolley, params.gantry
    assert t.axis_mass_kg == pytest.approx(crane.trolley_mass)
    # the gantry drive moves the portal and the trolley on it
    assert g.axis_mass_kg == pytest.approx(crane.gantry_mass + crane.trolley_mass)
    assert t.force_max_n == pytest.approx(crane.trolley_max_force)
    assert g.force_max_n == pytest.approx(crane.gantry_max_force)
    assert t.force_rate_max_n_s == pytest.approx(crane.max_force_rate)
    assert g.force_rate_max_n_s == pytest.approx(crane.max_force_rate)
    assert (t.speed_max_m_s, g.speed_max_m_s) == pytest.approx(
        (crane.trolley_max_speed, crane.gantry_max_speed)
    )
    assert (t.decel_max_m_s2, g.decel_max_m_s2) == pytest.approx(
        (crane.trolley_max_accel, crane.gantry_max_accel)
    )
    assert (params.trolley_limits.position_min_m, params.trolley_limits.position_max_m) == (
        pytest.approx((crane.trolley_min, crane.trolley_max))
    )


def test_the_speed_loop_bandwidth_sets_the_crossover_of_both_axes():
    # K_p = M_axis omega_c: the gain scales with the bandwidth asked for.
    slow = build_params(values(speed_loop_bandwidth=5.0))
    fast = build_params(values(speed_loop_bandwidth=20.0))
    for axis in ("trolley", "gantry"):
        kp_slow, kp_fast = slow.axis(axis).kp_n_s_m, fast.axis(axis).kp_n_s_m
        assert kp_slow == pytest.approx(5.0 * slow.axis(axis).axis_mass_kg)
        assert kp_fast == pytest.approx(4.0 * kp_slow)
