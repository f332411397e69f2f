"""The plant's output as messages (no unit test reached crane_sim.messages before the
mutation run, tools/mutation.py)."""

from __future__ import annotations

import pytest
from builtin_interfaces.msg import Time

from crane_interfaces.msg import SwayAngle
from crane_sim.messages import output_messages, true_sway_message
from crane_sim.model import PlantOutput

STAMP = Time(sec=4, nanosec=20_000_000)


def test_every_output_quantity_lands_in_its_field_with_the_stamp():
    out = PlantOutput(
        time=4.02,
        trolley_position=1.0,
        trolley_velocity=2.0,
        trolley_acceleration=3.0,
        gantry_position=4.0,
        gantry_velocity=5.0,
        gantry_acceleration=6.0,
        rope_length=7.0,
        rope_rate=8.0,
        trolley_angle=0.1,
        trolley_rate=0.2,
        gantry_angle=0.3,
        gantry_rate=0.4,
        sway_status=SwayAngle.STATUS_HELD,
        sway_age=0.05,
    )
    state, sway = output_messages(out, STAMP, "crane")
    got = (
        state.trolley_position,
        state.trolley_velocity,
        state.trolley_acceleration,
        state.gantry_position,
        state.gantry_velocity,
        state.gantry_acceleration,
        state.rope_length,
        state.rope_rate,
    )
    assert got == pytest.approx((1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0))
    angles = (sway.trolley_angle, sway.trolley_rate, sway.gantry_angle, sway.gantry_rate)
    assert angles == pytest.approx((0.1, 0.2, 0.3, 0.4))
    assert sway.status == SwayAngle.STATUS_HELD and sway.age == pytest.approx(0.05)
    for msg in (state, sway):
        assert msg.header.stamp == STAMP and msg.header.frame_id == "crane"


def test_the_true_sway_is_fresh_with_age_zero():
    msg = true_sway_message((0.1, -0.2, 0.3, -0.4), STAMP, "world")
    assert (msg.trolley_angle, msg.trolley_rate) == pytest.approx((0.1, -0.2))
    assert (msg.gantry_angle, msg.gantry_rate) == pytest.approx((0.3, -0.4))
    assert msg.status == SwayAngle.STATUS_FRESH and msg.age == 0.0
    assert msg.header.stamp == STAMP and msg.header.frame_id == "world"
