"""The sway loop's messages at the node edge (no unit test reached them before the mutation
run, tools/mutation.py)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from builtin_interfaces.msg import Time

from crane_drive.messages import estimate_message, to_reading
from crane_drive.sway_estimator import MeasurementStatus
from crane_interfaces.msg import SwayAngle


def sway_msg(status: int) -> SwayAngle:
    msg = SwayAngle(trolley_angle=0.02, gantry_angle=-0.01, status=status, age=0.04)
    msg.header.stamp = Time(sec=12, nanosec=500_000_000)
    return msg


def test_a_sway_reading_keeps_its_stamp_angles_status_and_age():
    reading = to_reading(sway_msg(SwayAngle.STATUS_HELD))
    assert reading.stamp_s == pytest.approx(12.5)
    assert (reading.trolley_angle, reading.gantry_angle) == pytest.approx((0.02, -0.01))
    assert reading.status is MeasurementStatus.HELD
    assert reading.age_s == pytest.approx(0.04)


def test_an_unknown_status_is_read_as_lost_not_as_a_measurement():
    assert to_reading(sway_msg(7)).status is MeasurementStatus.LOST


def test_the_estimate_message_carries_both_axes_estimates():
    axis = SimpleNamespace
    cmd = SimpleNamespace(
        sway=(
            axis(estimated_angle_rad=0.03, estimated_rate_rad_s=-0.1),
            axis(estimated_angle_rad=-0.02, estimated_rate_rad_s=0.05),
        )
    )
    stamp = Time(sec=3, nanosec=10)
    msg = estimate_message(cmd, stamp, "crane")
    assert (msg.trolley_angle, msg.trolley_rate) == pytest.approx((0.03, -0.1))
    assert (msg.gantry_angle, msg.gantry_rate) == pytest.approx((-0.02, 0.05))
    assert msg.status == SwayAngle.STATUS_FRESH and msg.age == 0.0
    assert msg.header.stamp == stamp and msg.header.frame_id == "crane"


def test_no_estimate_message_where_the_loop_did_not_run():
    one = SimpleNamespace(estimated_angle_rad=0.0, estimated_rate_rad_s=0.0)
    assert estimate_message(SimpleNamespace(sway=(one, None)), Time(), "crane") is None
    assert estimate_message(SimpleNamespace(sway=(None, one)), Time(), "crane") is None
