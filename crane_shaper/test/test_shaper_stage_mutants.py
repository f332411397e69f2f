"""The shaper stage as the node and the offline runner drive it (stage.py's docstring).

Before the mutation run (tools/mutation.py) no unit test reached ShaperStage: only the node
tests and the cross-package runs did. These pin its rules on the default crane (Koper,
v_max 2 m/s, a_max 0.3 m/s^2 for the trolley; the hoist 2 m/s at 1 m/s^2).
"""

from __future__ import annotations

import math

import pytest

from crane_shaper.stage import Demand, ShaperConfig, ShaperStage, demand_rejection

DT = 0.01
ROPE = 20.0


def run(stage: ShaperStage, t0: float, seconds: float, demand: Demand | None = None) -> list:
    """Step for ``seconds``; with ``demand``, re-sent every step (as the joystick does)."""
    refs = []
    for k in range(1, round(seconds / DT) + 1):
        if demand is not None:
            stage.command(demand, t0 + k * DT)
        refs.append(stage.step(t0 + k * DT, ROPE))
    return refs


def driven(demand: Demand, t0: float = 100.0, seconds: float = 20.0, **config) -> list:
    """Hold ``demand`` for ``seconds`` (re-sent every step, as the joystick does)."""
    stage = ShaperStage(ShaperConfig(control_period_s=DT, **config), ROPE)
    refs = []
    for k in range(1, round(seconds / DT) + 1):
        now = t0 + k * DT
        assert stage.command(demand, now) is None
        refs.append(stage.step(now, ROPE))
    return refs


def test_a_held_full_demand_reaches_each_axis_maximum_speed_rate_limited():
    refs = driven(Demand(trolley=1.0, gantry=-1.0, hoist=0.5, enable=True))
    cfg = ShaperConfig()
    last = refs[-1]
    assert last.trolley_velocity == pytest.approx(cfg.trolley_max_speed)
    assert last.gantry_velocity == pytest.approx(-cfg.gantry_max_speed)
    assert last.rope_rate == pytest.approx(0.5 * cfg.hoist_max_rate)
    assert last.active
    # The rate limit a_max / v_max per axis: no faster than a_max, full speed not before
    # v_max / a_max seconds (6.7 s trolley, 3.75 s gantry; the hoist 1 s to half speed).
    ramp_s = cfg.trolley_max_speed / cfg.trolley_max_accel
    assert refs[round(0.9 * ramp_s / DT)].trolley_velocity < 0.95 * cfg.trolley_max_speed
    for prev, ref in zip(refs, refs[1:], strict=False):
        assert (
            abs(ref.trolley_velocity - prev.trolley_velocity) <= cfg.trolley_max_accel * DT + 1e-9
        )
        assert abs(ref.gantry_velocity - prev.gantry_velocity) <= cfg.gantry_max_accel * DT + 1e-9
        assert abs(ref.rope_rate - prev.rope_rate) <= cfg.hoist_max_accel * DT + 1e-9
    hoist_s = 0.5 * cfg.hoist_max_rate / cfg.hoist_max_accel
    assert refs[round(0.8 * hoist_s / DT)].rope_rate < 0.45 * cfg.hoist_max_rate


def test_the_acceleration_feed_forward_is_the_slope_of_the_velocity():
    refs = driven(Demand(trolley=1.0, gantry=1.0, enable=True), seconds=8.0)
    for axis in ("trolley", "gantry"):
        v = [getattr(r, f"{axis}_velocity") for r in refs]
        a = [getattr(r, f"{axis}_acceleration") for r in refs]
        assert max(a) > 0.5 * getattr(ShaperConfig(), f"{axis}_max_accel")
        for k in range(1, len(v) - 1):
            assert a[k] == pytest.approx((v[k + 1] - v[k - 1]) / (2 * DT), abs=0.05)


def test_without_the_dead_man_or_a_fresh_demand_the_reference_is_zero():
    assert all(r.trolley_velocity == 0.0 for r in driven(Demand(trolley=1.0), seconds=2.0))
    stage = ShaperStage(ShaperConfig(control_period_s=DT), ROPE)
    assert not any(r.active for r in run(stage, 0.0, 1.0))  # never commanded
    assert stage.counters.timeouts == 0  # no demand ever came: nothing timed out


def test_a_demand_that_stops_coming_stops_the_crane_through_the_shaper_once():
    cfg = ShaperConfig(control_period_s=DT, joystick_timeout_s=0.5)
    stage = ShaperStage(cfg, ROPE)
    stage.command(Demand(trolley=1.0, enable=True), 50.0)
    refs = run(stage, 50.0, 0.4)  # within the timeout: the demand is held
    assert refs[-1].trolley_velocity > 0.0 and refs[-1].active
    refs = run(stage, 50.4, 30.0)  # the joystick went silent
    assert stage.counters.timeouts == 1  # one transition, however long it stays silent
    assert refs[-1].trolley_velocity == pytest.approx(0.0, abs=1e-9) and not refs[-1].active
    peak = max(r.trolley_velocity for r in refs)
    assert peak < cfg.trolley_max_speed  # it stopped before reaching full speed


@pytest.mark.parametrize(
    "demand, reason",
    [
        (Demand(trolley=math.nan, enable=True), "non_finite_trolley"),
        (Demand(gantry=1.5, enable=True), "out_of_range_gantry"),
        (Demand(hoist=True, enable=True), "malformed_hoist"),
        (Demand(hoist="1", enable=True), "malformed_hoist"),
        (Demand(trolley=-1.0, gantry=1.0, hoist=-1.0, enable=True), None),
    ],
)
def test_a_demand_is_refused_with_the_axis_and_the_reason(demand, reason):
    assert demand_rejection(demand) == reason


def test_a_refused_demand_is_counted_and_becomes_a_stop():
    stage = ShaperStage(ShaperConfig(control_period_s=DT), ROPE)
    stage.command(Demand(trolley=1.0, enable=True), 0.0)
    run(stage, 0.0, 0.3)
    assert stage.command(Demand(trolley=math.inf, enable=True), 0.3) == "non_finite_trolley"
    stage.command(Demand(trolley=math.inf, enable=True), 0.31)
    assert stage.counters.rejected == {"non_finite_trolley": 2} and stage.counters.accepted == 1
    refs = run(stage, 0.31, 20.0)
    assert refs[-1].trolley_velocity == pytest.approx(0.0, abs=1e-9)


def test_the_hoist_demand_alone_drives_the_rope():
    refs = driven(Demand(hoist=-1.0, enable=True), seconds=4.0)
    assert refs[-1].rope_rate == pytest.approx(-ShaperConfig().hoist_max_rate)
    assert refs[-1].active and refs[-1].trolley_velocity == 0.0


def test_in_force_mode_the_rate_is_the_force_rate_over_the_force_limit():
    cfg = ShaperConfig(drive_mode="force")
    assert cfg.axis_rate("trolley") == pytest.approx(cfg.max_force_rate / cfg.trolley_max_force)
    assert cfg.axis_rate("gantry") == pytest.approx(cfg.max_force_rate / cfg.gantry_max_force)
    speed = ShaperConfig()
    assert speed.axis_rate("gantry") == pytest.approx(
        speed.gantry_max_accel / speed.gantry_max_speed
    )


def test_the_shaper_is_tuned_to_the_rope_length_and_in_force_mode_to_the_carried_mass():
    speed = ShaperConfig()
    assert speed.frequency("trolley", ROPE) == pytest.approx(math.sqrt(speed.gravity / ROPE))
    force = ShaperConfig(drive_mode="force")
    # sqrt((M + m) g / (M L)) with M the mass the axis's drive moves with the payload
    for axis, carried in (
        ("trolley", force.trolley_mass),
        ("gantry", force.trolley_mass + force.gantry_mass),
    ):
        expected = math.sqrt((carried + force.payload_mass) * force.gravity / (carried * ROPE))
        assert force.frequency(axis, ROPE) == pytest.approx(expected)


def test_structural_changes_wait_for_rest_but_the_shaper_kind_changes_live():
    stage = ShaperStage(ShaperConfig(control_period_s=DT), ROPE)
    first = run(stage, 0.0, 1.0, Demand(trolley=1.0, enable=True))
    faster = ShaperConfig(control_period_s=DT, trolley_max_accel=0.6)
    with pytest.raises(ValueError, match="only while the crane is at rest"):
        stage.reconfigure(faster, ROPE)
    assert stage.config.trolley_max_accel == ShaperConfig().trolley_max_accel
    zv = ShaperConfig(control_period_s=DT, kind="zv", damping_ratio=0.05)
    stage.reconfigure(zv, ROPE)  # live: no jump in the reference
    assert stage.config == zv
    before = stage.step(1.0, ROPE).trolley_velocity
    after = stage.step(1.0 + DT, ROPE).trolley_velocity
    assert abs(after - before) <= ShaperConfig().trolley_max_accel * DT + 1e-9
    stage.command(Demand(), 1.02)
    run(stage, 1.02, 30.0)
    stage.reconfigure(faster, ROPE)  # at rest: allowed
    assert stage.config == faster
    refs = run(stage, 32.0, 1.0, Demand(trolley=1.0, enable=True))
    # The same shaper's first impulse, at twice the acceleration limit: twice the slope.
    peak = max(r.trolley_acceleration for r in refs)
    assert peak == pytest.approx(2.0 * max(r.trolley_acceleration for r in first))


def test_a_live_damping_change_shapes_as_a_stage_built_with_that_damping():
    damped = ShaperConfig(control_period_s=DT, damping_ratio=0.2)
    retuned = ShaperStage(ShaperConfig(control_period_s=DT), ROPE)
    retuned.reconfigure(damped, ROPE)  # same kind, at rest: the filters take the damping
    built = ShaperStage(damped, ROPE)
    demand = Demand(trolley=1.0, enable=True)
    a = [r.trolley_velocity for r in run(retuned, 0.0, 12.0, demand)]
    b = [r.trolley_velocity for r in run(built, 0.0, 12.0, demand)]
    assert a == pytest.approx(b, abs=1e-12)
    undamped = ShaperStage(ShaperConfig(control_period_s=DT), ROPE)
    c = [r.trolley_velocity for r in run(undamped, 0.0, 12.0, demand)]
    assert max(abs(x - y) for x, y in zip(a, c, strict=True)) > 1e-3
