"""The sway sensor model: frame rate (sample and hold), latency, status, target loss."""

from __future__ import annotations

import math

import pytest

from crane_sim.model import CraneParams, CranePlant
from crane_sim.sensor import FRESH, HELD, LOST

DT = 0.01  # control period [s]


def _readings(steps: int = 200, **sim):
    plant = CranePlant(CraneParams(**sim), trolley_angle=0.05)
    out = []
    for _ in range(steps):
        out.append((plant.output(), plant.true_output()))
        plant.advance(0.0, 0.0, 0.0, DT)
    return out


def test_frame_rate_holds_each_sample_and_says_so():
    rows = _readings(sensor_rate=20.0)
    statuses = [o.sway_status for o, _ in rows]
    assert statuses[:10] == [FRESH, HELD, HELD, HELD, HELD, FRESH, HELD, HELD, HELD, HELD]
    for k, (o, _truth) in enumerate(rows):
        base = rows[k - k % 5][1]  # the sample of the last frame
        assert o.trolley_angle == pytest.approx(base.trolley_angle, abs=1e-12)
        assert o.sway_age == pytest.approx((k % 5) * DT)


def test_latency_and_frame_rate_together():
    rows = _readings(sensor_rate=20.0, sensor_latency=0.05)
    for k in range(10, len(rows)):
        o = rows[k][0]
        sample_step = (k - 5) // 5 * 5
        assert o.trolley_angle == pytest.approx(rows[sample_step][1].trolley_angle, abs=1e-12)
        assert o.sway_age == pytest.approx((k - sample_step) * DT)
        assert o.sway_status == (FRESH if (k - 5) % 5 == 0 else HELD)


def test_every_step_sensor_is_always_fresh():
    assert {o.sway_status for o, _ in _readings(50)} == {FRESH}


@pytest.mark.parametrize("fault", ["lost", "nan", "stuck"])
def test_target_loss(fault):
    rows = _readings(
        sensor_rate=20.0, sensor_dropout_start=0.5, sensor_dropout_duration=0.5, sensor_fault=fault
    )
    window = [o for k, (o, _) in enumerate(rows) if 0.5 <= k * DT < 1.0 - 1e-9]
    after = [o for k, (o, _) in enumerate(rows) if k * DT >= 1.0]
    if fault == "lost":
        assert all(o.sway_status == LOST and math.isnan(o.trolley_angle) for o in window)
    elif fault == "nan":
        assert all(o.sway_status != LOST and math.isnan(o.trolley_angle) for o in window)
        assert any(o.sway_status == FRESH for o in window)
    else:
        assert len({o.trolley_angle for o in window}) == 1  # frozen
        assert any(o.sway_status == FRESH for o in window)  # and claims to be fresh
    assert all(math.isfinite(o.trolley_angle) for o in after)
    # the truth is never affected
    assert all(math.isfinite(t.trolley_angle) for _, t in rows)


def test_rope_length_bias_is_on_the_reported_rope_only():
    o, truth = _readings(5, rope_length_bias=0.1)[-1]
    assert o.rope_length == pytest.approx(1.1 * truth.rope_length)
    assert truth.rope_length == pytest.approx(10.0)


def test_bad_sensor_parameters_are_refused():
    with pytest.raises(ValueError, match="sensor_fault"):
        CraneParams(sensor_fault="broken")
    with pytest.raises(ValueError, match="sensor_rate"):
        CraneParams(sensor_rate=-1.0)
