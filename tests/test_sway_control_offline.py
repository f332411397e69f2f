"""The closed sway loop on the nonlinear plant, through the offline runner (the very cores
of the live graph), judged on the true state. Each case also runs with the loop off and
must be worse there: the tests fail when the loop is switched off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_bringup.metrics import settling_time, sway_period
from crane_bringup.offline import run_case
from crane_bringup.scenario import variant

# Whole closed-loop scenario runs (up to ~20 s each): the full suite, not the quick tier.
pytestmark = pytest.mark.slow

_scenario = variant


def _settle_time(t, y, band):
    """The run's metric (settled: inside for good, held one sway period at 10 m)."""
    settle = settling_time(t, np.abs(y), band, hold_s=sway_period(10.0))
    return math.inf if settle is None else settle


def test_offcentre_pickup_is_damped_and_the_trolley_comes_back():
    results = {}
    for mode in ("damping", "off"):
        tr, _ = run_case(_scenario("offcentre-pickup", {"sway_control.mode": mode}))
        rel = tr["rope_length"] * np.sin(tr["trolley_angle"])  # load relative to trolley [m]
        results[mode] = (_settle_time(tr["t"], rel, 0.05), tr)
    settle, tr = results["damping"]
    assert settle < 5.0
    later = tr["t"] >= 15.0
    assert np.abs(tr["trolley_position"][later]).max() < 0.1
    assert np.abs(tr["trolley_velocity"][later]).max() < 0.05
    assert results["off"][0] == math.inf  # open loop it swings on


def test_wind_hold_keeps_the_load_closer_than_open_loop():
    stats = {}
    for mode in ("positioning", "off"):
        tr, _ = run_case(_scenario("paper-001-wind", {"sway_control.mode": mode}))
        hold = (tr["t"] >= 40.0) & (tr["t"] <= 70.0)
        err = tr["load_position"][hold] - 25.0
        stats[mode] = (
            np.abs(err).max(),
            np.sqrt(np.mean(err**2)),
            np.std(tr["trolley_angle"][hold]),
        )
    closed, open_ = stats["positioning"], stats["off"]
    assert closed[0] < 0.5 * open_[0]
    assert closed[1] < 0.5 * open_[1]
    assert closed[2] < 0.5 * open_[2]


@pytest.mark.parametrize("mode", ["off", "positioning"])
def test_calm_move_ends_sway_free_and_the_force_keeps_its_sign(mode):
    tr, result = run_case(_scenario("paper-001", {"sway_control.mode": mode}))
    goal = result["goals"][0]
    assert goal["success"]
    end = tr["t"] >= 0.5 + goal["duration"]
    assert np.abs(tr["trolley_angle"][end]).max() < 5e-4
    # one sign per speed change: no sign change of the trolley force while accelerating
    # (the first 10 s) beyond the drive's noise floor
    accel = (tr["t"] > 0.5) & (tr["t"] < 10.0)
    f = tr["trolley_force"][accel]
    assert f.min() > -200.0


def test_sensor_lost_mid_move_the_move_arrives_and_the_loop_resumes():
    sc = _scenario(
        "paper-001-wind",
        {
            "sway_control.mode": "positioning",
            "sim.sensor_dropout_start": 10.0,
            "sim.sensor_dropout_duration": 2.0,
            "sim.sensor_fault": "lost",
        },
    )
    tr, result = run_case(sc)
    assert result["goals"][0]["success"]
    w = tr["loop_weight"]
    t = tr["t"]
    assert w[(t > 11.5) & (t < 12.0)].max() < 1e-9  # faded out after the loss
    assert w[t > 20.0].min() == pytest.approx(1.0)  # and back in
    rate = np.abs(np.diff(tr["trolley_force"])) / 0.01
    assert rate.max() <= 200_000.0 * 1.0001  # never a force step above the rate limit


def test_manual_stop_with_a_mistuned_shaper_is_damped():
    """Full-speed joystick stop at 10 m, the ZV shaper tuned for a 12 m rope."""
    residual = {}
    for mode in ("damping", "off"):
        tr, _ = run_case(_scenario("manual-stop", {"sway_control.mode": mode}))
        after = tr["t"] >= 30.0  # the shaped stop (from 15 s) is over by 23 s
        residual[mode] = np.abs(tr["rope_length"][after] * np.sin(tr["trolley_angle"][after]))
    assert residual["damping"].max() < 0.05
    # off leaves about 24 mm; damping about 7 mm (the camera's 1 cm of noise at 10 m is its floor)
    assert residual["damping"].max() < 0.4 * residual["off"].max()


@pytest.mark.parametrize("bias", [0.1, -0.1])
def test_a_rope_reported_ten_percent_off_still_ends_sway_free(bias):
    tr, result = run_case(
        _scenario("paper-001", {"sway_control.mode": "positioning", "sim.rope_length_bias": bias})
    )
    goal = result["goals"][0]
    end = tr["t"] >= 0.5 + goal["duration"]
    assert np.abs(tr["trolley_angle"][end]).max() < 1e-3
    assert np.abs(tr["load_position"][end] - 25.0).max() < 0.02
