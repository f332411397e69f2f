"""The sway loop's messages at the node edge (no rclpy: drive_node and crane-offline)."""

from __future__ import annotations

from crane_common.stamps import NS_PER_S, Stamp, stamp_ns
from crane_drive.bridge import BridgeCommand, SwayReading
from crane_drive.sway_estimator import MeasurementStatus
from crane_interfaces.msg import SwayAngle


def to_reading(msg: SwayAngle) -> SwayReading:
    try:
        status = MeasurementStatus(msg.status)
    except ValueError:
        status = MeasurementStatus.LOST  # an unknown status is not a measurement
    return SwayReading(
        stamp_s=stamp_ns(msg.header.stamp) / NS_PER_S,
        trolley_angle=msg.trolley_angle,
        gantry_angle=msg.gantry_angle,
        status=status,
        age_s=msg.age,
    )


def estimate_message(cmd: BridgeCommand, stamp: Stamp, frame_id: str) -> SwayAngle | None:
    """The loop's sway estimate of one step as a SwayAngle (None where it did not run)."""
    trolley, gantry = cmd.sway
    if trolley is None or gantry is None:
        return None
    out = SwayAngle(
        trolley_angle=trolley.estimated_angle_rad,
        trolley_rate=trolley.estimated_rate_rad_s,
        gantry_angle=gantry.estimated_angle_rad,
        gantry_rate=gantry.estimated_rate_rad_s,
        status=SwayAngle.STATUS_FRESH,
        age=0.0,
    )
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    return out
