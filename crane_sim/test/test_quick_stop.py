"""The drives' quick stop on a lost master, on the nonlinear plant."""

from __future__ import annotations

import math

import pytest

from crane_sim.model import CraneParams, CranePlant
from crane_sim.quick_stop import AxisStop, QuickStop, axis_force, ramp

P = CraneParams()
G = P.gravity


def _stop(v0: float, deceleration: float = 0.3) -> QuickStop:
    return QuickStop(
        trolley=AxisStop(P.trolley_mass + P.payload_mass, deceleration, 60_000.0),
        gantry=AxisStop(P.trolley_mass + P.gantry_mass + P.payload_mass, 0.2, 200_000.0),
        hoist_deceleration=1.0,
        t0=0.0,
        trolley_v0=v0,
        gantry_v0=0.0,
        hoist_v0=0.0,
    )


def test_ramp_reaches_zero_at_v0_over_a_and_stays_there():
    assert ramp(2.0, 0.5, 1.0) == pytest.approx((1.5, -0.5))
    assert ramp(-2.0, 0.5, 1.0) == pytest.approx((-1.5, 0.5))
    assert ramp(2.0, 0.5, 4.0) == (0.0, 0.0)
    assert ramp(2.0, 0.5, 9.0) == (0.0, 0.0)


@pytest.mark.parametrize("v0", [2.0, -1.2, 0.4])
def test_quick_stop_brings_the_trolley_to_rest_within_the_force_limit(v0):
    plant = CranePlant(P, trolley_velocity=v0, rope_length=20.0)
    stop = _stop(v0)
    dt, peak_force, peak_sway = 0.01, 0.0, 0.0
    for _ in range(int(30.0 / dt)):
        out = plant.output()
        ft, fg, hr = stop.command(out.time, out.trolley_velocity, out.gantry_velocity)
        peak_force = max(peak_force, abs(ft))
        peak_sway = max(peak_sway, abs(out.trolley_angle))
        plant.advance(ft, fg, hr, dt)
    out = plant.output()
    assert stop.ramp_done(out.time)
    assert peak_force <= 60_000.0
    # At rest except for what the swinging load still pulls: the P loop of gain k gives way
    # by m g theta / ((M + m) k) against the rope's horizontal pull.
    give = P.payload_mass * G * peak_sway / (stop.trolley.mass * stop.trolley.gain)
    assert abs(out.trolley_velocity) < 1.2 * give
    # Not sway-free: a rigid 0.3 m/s^2 ramp leaves a swing of about a/g (rad).
    assert 0.2 * 0.3 / G < peak_sway < 2.0 * 0.3 / G
    # The stopping distance is the ramp's v0^2 / 2a to within the sway's pull.
    assert out.trolley_position == pytest.approx(v0 * abs(v0) / 0.6, abs=0.25)


def test_force_is_clipped_at_the_limit():
    stop = AxisStop(mass=55_000.0, deceleration=0.3, max_force=1_000.0)
    assert axis_force(stop, 2.0, 0.0, 2.0) == -1_000.0
    assert axis_force(stop, 0.0, 0.0, -5.0) == 1_000.0


@pytest.mark.parametrize("field", ["mass", "deceleration", "max_force", "gain"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_invalid_axis_stop_is_refused(field, bad):
    kwargs = {"mass": 1.0, "deceleration": 1.0, "max_force": 1.0, "gain": 1.0, field: bad}
    with pytest.raises(ValueError, match=f"AxisStop.{field}"):
        AxisStop(**kwargs)
