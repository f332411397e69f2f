"""Sample messages with every field set to a distinct value, shared by the interface tests
and the helper processes they start."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from std_msgs.msg import Header

from crane_interfaces.action import MoveTo
from crane_interfaces.msg import (
    DriveForce,
    JoystickCommand,
    SwayAngle,
    TrolleyState,
    VelocityReference,
)

MESSAGE_TYPES = {
    "JoystickCommand": JoystickCommand,
    "TrolleyState": TrolleyState,
    "SwayAngle": SwayAngle,
    "DriveForce": DriveForce,
    "VelocityReference": VelocityReference,
}


def filled(msg_type: type, seed: int = 1) -> Any:
    """Return an instance of ``msg_type`` with every field set, each float distinct."""
    msg = msg_type()
    for i, (name, kind) in enumerate(msg_type.get_fields_and_field_types().items()):
        if kind == "std_msgs/Header":
            value = Header(
                stamp=Time(sec=1000 + seed, nanosec=123_456_789), frame_id=f"crane{seed}"
            )
        elif kind == "double":
            value = seed * 1000.0 + i + 0.125 * (i + 1)
        elif kind == "uint8":
            value = (seed + i) % 3
        elif kind == "boolean":
            value = True
        elif kind == "string":
            value = f"{name}-{seed}"
        else:  # a new field kind must get a sample here, not be skipped silently
            raise TypeError(f"no sample for field {msg_type.__name__}.{name} of type {kind}")
        setattr(msg, name, value)
    return msg


def as_dict(msg: Any) -> dict[str, Any]:
    """Plain nested dict of a message, for comparing and for readable assertion diffs."""
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        out[name] = as_dict(value) if hasattr(value, "get_fields_and_field_types") else value
    return out


def move_to_goal() -> MoveTo.Goal:
    return filled(MoveTo.Goal, seed=3)


def move_to_feedback() -> MoveTo.Feedback:
    return filled(MoveTo.Feedback, seed=4)


def move_to_result() -> MoveTo.Result:
    return filled(MoveTo.Result, seed=5)
