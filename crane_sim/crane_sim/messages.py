"""The plant's output as crane_interfaces messages (no rclpy: plant_node and crane-offline).

Both write the same bytes for the same step, which is what makes a live lockstep bag and an
offline bag equal.
"""

from __future__ import annotations

from crane_interfaces.msg import SwayAngle, TrolleyState
from crane_sim.model import PlantOutput


def output_messages(out: PlantOutput, stamp, frame_id: str) -> tuple[TrolleyState, SwayAngle]:
    """TrolleyState and SwayAngle of one step, both with ``stamp`` (builtin_interfaces/Time)."""
    state = TrolleyState(
        trolley_position=out.trolley_position,
        trolley_velocity=out.trolley_velocity,
        trolley_acceleration=out.trolley_acceleration,
        gantry_position=out.gantry_position,
        gantry_velocity=out.gantry_velocity,
        gantry_acceleration=out.gantry_acceleration,
        rope_length=out.rope_length,
        rope_rate=out.rope_rate,
    )
    sway = SwayAngle(
        trolley_angle=out.trolley_angle,
        trolley_rate=out.trolley_rate,
        gantry_angle=out.gantry_angle,
        gantry_rate=out.gantry_rate,
        status=out.sway_status,
        age=out.sway_age,
    )
    for msg in (state, sway):
        msg.header.stamp = stamp
        msg.header.frame_id = frame_id
    return state, sway


def true_sway_message(out: PlantOutput, stamp, frame_id: str) -> SwayAngle:
    """The exact sway of ``out`` (a ``true_output``) for ``sway_angle_true``."""
    _, sway = output_messages(out, stamp, frame_id)
    return sway
