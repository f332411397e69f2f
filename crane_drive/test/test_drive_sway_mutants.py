"""Gaps the mutation run (tools/mutation.py) found in the sway loop: the positioning law's
integral (its sign) and the correction the command reports."""

from __future__ import annotations

import math

import pytest

from crane_drive.pendulum import pendulum_step
from crane_drive.sway_control import (
    MeasurementStatus,
    SwayAxisLoop,
    SwayControlMode,
    SwayControlParams,
)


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
