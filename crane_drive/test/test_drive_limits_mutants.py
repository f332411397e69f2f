"""Gaps the mutation run (tools/mutation.py) found in the drive's cores: the stale-reference
counter, the winch rate limit's lower bound, and the soft-limit guard with its own braking
model, and the force-mode latch's lookahead."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_drive.arbitration import Arbiter, ArbiterParams, Reference, Source
from crane_drive.bridge import BridgeParams, DriveBridge, DriveState
from crane_drive.hoist import HoistParams
from crane_drive.shaped_ramp import zv_shaper
from crane_drive.soft_limits import (
    SoftLimitGuard,
    SoftLimitParams,
    braking_distance,
    max_speed_within,
    speed_caps,
)
from crane_drive.speed_loop import AxisParams, DriveMode
from crane_sim.model import CraneParams


def test_every_reference_stale_on_arrival_is_counted() -> None:
    arb = Arbiter(ArbiterParams(command_timeout_s=0.2))
    assert arb.on_reference(Source.SHAPER, Reference(1.0), now_s=1.1)  # fresh: not counted
    assert arb.counters.rejected_stale == 0
    for k, now in enumerate((1.5, 1.6, 1.7), start=1):
        assert not arb.on_reference(Source.TRAJECTORY, Reference(1.0), now_s=now)
        assert arb.counters.rejected_stale == k


@pytest.mark.parametrize("rate", [0.0, -1.0])
def test_the_winch_rate_limit_must_be_positive(rate: float) -> None:
    with pytest.raises(ValueError, match="rate_max_m_s"):
        HoistParams(rate_max_m_s=rate)
    with pytest.raises(ValueError, match="rate_max_m_s"):
        HoistParams().replace_checked(rate_max_m_s=rate)
    assert HoistParams(rate_max_m_s=1e-3).rate_max_m_s == 1e-3


def test_guard_inverts_its_own_braking_model() -> None:
    p = SoftLimitParams(-17.0, 37.0, 0.5)
    shaper = zv_shaper(math.sqrt(9.81 / 10.0))
    tc = shaper.centroid_s
    # the shaped-ramp distance as a generic model: its inverse is the closed form
    guard = SoftLimitGuard(p, 0.3, braking_model=lambda v: braking_distance(v, 0.3, tc))
    for x in (0.0, 30.0, 36.0):
        expected = max_speed_within(37.0 - 0.5 - x, 0.3, tc)
        assert guard.allowed_speed(x, 1, shaper) == pytest.approx(expected, abs=1e-5)
        expected_lo = max_speed_within(x + 17.0 - 0.5, 0.3, tc)
        assert guard.allowed_speed(x, -1, shaper) == pytest.approx(expected_lo, abs=1e-5)
    assert guard.allowed_speed(36.8, 1, shaper) == 0.0  # inside the margin
    # a model that always fits: the search's upper bound, as speed_caps gives it
    free = SoftLimitGuard(p, 0.3, braking_model=lambda v: 0.0)
    assert free.allowed_speed(30.0, 1, shaper) == speed_caps(p, 30.0, 0.3, tc, lambda v: 0.0)[1]
    assert free.allowed_speed(30.0, 1, shaper) > 10.0


def test_force_mode_latches_the_limit_stop_one_and_a_half_steps_ahead() -> None:
    """Coasting at 2 m/s toward +37 m in force mode, an axis that follows the stop
    reference exactly (x += v dt each step): the stop latches at the first step whose
    position 1.5 control periods ahead leaves no more than the stop's distance d(v), and
    the axis halts within the margin's edge (the lookahead covers the step of detection
    delay and the half step a zero-order-held falling speed adds)."""
    dt, speed = 0.01, 2.0
    params = BridgeParams.from_crane(
        CraneParams(rope_length=10.0),
        trolley={"mode": DriveMode.FORCE, "force_max_n": 20_000.0},
        control_period_s=dt,
    )
    bridge = DriveBridge(params)
    lim = params.trolley_limits
    x, v = 20.0, speed
    xs, refs, latch = [], [], None
    for k in range(3000):
        t = k * dt
        bridge.on_state(DriveState(t, trolley_position=x, trolley_velocity=v))
        bridge.on_reference(Source.SHAPER, Reference(t))  # demand 0: coast
        cmd = bridge.step(t)
        xs.append(x)
        refs.append(cmd.trolley_reference[0])
        if latch is None and "trolley:soft_limit_max" in cmd.events:
            latch = k
        if latch is not None:
            v = cmd.trolley_reference[0]
            if v == 0.0:
                break
        x += v * dt
    assert latch is not None and refs[-1] == 0.0
    # the stop's distance: the shaped ramp's integral (trapezoid: exact to ~1e-6 m here)
    d = float(np.trapezoid(refs[latch:], dx=dt))
    assert d > braking_distance(speed, params.trolley.decel_max_m_s2, 0.0)  # the shaper adds v t_c
    x_stop = lim.position_max_m - lim.margin_m - d  # where the stop must begin
    ahead = 1.5 * dt * speed
    assert xs[latch] + ahead >= x_stop > xs[latch - 1] + ahead
    assert lim.position_max_m - lim.margin_m - 0.05 < x <= lim.position_max_m - lim.margin_m


POSITIVE = (
    "axis_mass_kg",
    "force_max_n",
    "force_rate_max_n_s",
    "speed_max_m_s",
    "decel_max_m_s2",
    "tracking_time_s",
)


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan])
def test_an_axis_limit_that_is_not_positive_is_refused(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=rf"^{name}="):
        AxisParams(**{name: bad})


@pytest.mark.parametrize("name", ["payload_mass_kg", "kp_n_s_m", "ki_n_m"])
def test_an_axis_gain_or_payload_may_be_zero_but_not_negative(name: str) -> None:
    assert getattr(AxisParams(**{name: 0.0}), name) == 0.0
    with pytest.raises(ValueError, match=rf"^{name}="):
        AxisParams(**{name: -1.0})


def test_only_the_force_rate_limit_may_be_infinite() -> None:
    assert AxisParams(force_rate_max_n_s=math.inf).force_rate_max_n_s == math.inf
    for name in set(POSITIVE) - {"force_rate_max_n_s"}:
        with pytest.raises(ValueError, match=rf"^{name}="):
            AxisParams(**{name: math.inf})
