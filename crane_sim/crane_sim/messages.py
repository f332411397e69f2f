"""The plant's output as crane_interfaces messages (no rclpy: plant_node and crane-offline).

Both write the same bytes for the same step, which is what makes a live lockstep bag and an
offline bag equal.
"""

from __future__ import annotations

from crane_common.stamps import Stamp
from crane_interfaces.msg import SwayAngle, TrolleyState
from crane_sim.model import PlantOutput


def output_messages(
    out: PlantOutput, stamp: Stamp, frame_id: str
) -> tuple[TrolleyState, SwayAngle]:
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
    state.header.stamp = stamp
    state.header.frame_id = frame_id
    sway = _sway_message(
        (out.trolley_angle, out.trolley_rate, out.gantry_angle, out.gantry_rate),
        out.sway_status,
        out.sway_age,
        stamp,
        frame_id,
    )
    return state, sway


def true_sway_message(
    sway: tuple[float, float, float, float], stamp: Stamp, frame_id: str
) -> SwayAngle:
    """``sway_angle_true``: the exact sway ``CranePlant.true_sway()``, FRESH with age 0."""
    return _sway_message(sway, SwayAngle.STATUS_FRESH, 0.0, stamp, frame_id)


def _sway_message(
    sway: tuple[float, float, float, float], status: int, age: float, stamp: Stamp, frame_id: str
) -> SwayAngle:
    trolley_angle, trolley_rate, gantry_angle, gantry_rate = sway
    msg = SwayAngle(
        trolley_angle=trolley_angle,
        trolley_rate=trolley_rate,
        gantry_angle=gantry_angle,
        gantry_rate=gantry_rate,
        status=status,
        age=age,
    )
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg
