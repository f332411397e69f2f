"""The velocity reference a source sends the drive, one type for every stage (no rclpy).

:class:`Reference` carries the fields of ``crane_interfaces/VelocityReference``
(docs/design.md §4) with its stamp in seconds. The shaper and the trajectory stages return
it, the drive's arbiter takes it; :meth:`Reference.from_msg` and :meth:`Reference.to_msg`
are the node edge, the only place the message type is touched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from crane_common.stamps import NS_PER_S, stamp_ns


@dataclass(frozen=True)
class Reference:
    """One step's velocity reference of one source, SI units.

    Attributes
    ----------
    stamp_s : float
        The step it answers [s] (the header stamp of the message).
    trolley_velocity, gantry_velocity : float
        Suspension-point velocity reference along x and y [m/s].
    trolley_acceleration, gantry_acceleration : float
        Their feed-forward acceleration [m/s^2].
    rope_rate : float
        Rope speed reference [m/s], + lengthens.
    active : bool or None
        True while the source asks for the drive (the operator drives, a shaped motion runs
        out, a move runs); False when it says it does not. None: the sender does not say,
        and the arbiter judges by the motion alone (references made by hand, in tests).

    Examples
    --------
    >>> ref = Reference(12.5, trolley_velocity=1.0, active=True)
    >>> ref.moving(1e-3, 1e-3), ref.at_rest(1e-3)
    (True, False)
    >>> Reference(0.0).active is None  # the sender does not say
    True
    """

    stamp_s: float
    trolley_velocity: float = 0.0
    trolley_acceleration: float = 0.0
    gantry_velocity: float = 0.0
    gantry_acceleration: float = 0.0
    rope_rate: float = 0.0
    active: bool | None = None

    def values(self) -> tuple[float, ...]:
        """Stamp and numeric fields (for the finiteness check)."""
        return (
            self.stamp_s,
            self.trolley_velocity,
            self.trolley_acceleration,
            self.gantry_velocity,
            self.gantry_acceleration,
            self.rope_rate,
        )

    def is_finite(self) -> bool:
        """True when no field is NaN or infinite."""
        return all(math.isfinite(float(v)) for v in self.values())

    def at_rest(self, velocity_threshold: float) -> bool:
        """All velocities (trolley, gantry, rope rate) at or below the threshold [m/s]."""
        return (
            max(abs(self.trolley_velocity), abs(self.gantry_velocity), abs(self.rope_rate))
            <= velocity_threshold
        )

    def moving(self, velocity_threshold: float, acceleration_threshold: float) -> bool:
        """Any velocity [m/s] or acceleration [m/s^2] above its threshold."""
        return (
            not self.at_rest(velocity_threshold)
            or max(abs(self.trolley_acceleration), abs(self.gantry_acceleration))
            > acceleration_threshold
        )

    @classmethod
    def from_msg(cls, msg: Any) -> Reference:
        """From a ``VelocityReference`` message (or anything with its fields and a header)."""
        return cls(
            stamp_s=stamp_ns(msg.header.stamp) / NS_PER_S,
            trolley_velocity=msg.trolley_velocity,
            trolley_acceleration=msg.trolley_acceleration,
            gantry_velocity=msg.gantry_velocity,
            gantry_acceleration=msg.gantry_acceleration,
            rope_rate=msg.rope_rate,
            active=msg.active,
        )

    def to_msg(self, source: str, stamp: Any = None, frame_id: str = "") -> Any:
        """As a ``VelocityReference`` message from ``source``, header ``stamp`` and ``frame_id``.

        ``stamp`` is a ``builtin_interfaces/Time`` (the step's own, copied from the input it
        answers so the stamps match exactly); None leaves the header's zero stamp.
        """
        # imported here: the cores use this type without loading the message package
        from crane_interfaces.msg import VelocityReference

        msg = VelocityReference(
            trolley_velocity=self.trolley_velocity,
            trolley_acceleration=self.trolley_acceleration,
            gantry_velocity=self.gantry_velocity,
            gantry_acceleration=self.gantry_acceleration,
            rope_rate=self.rope_rate,
            source=source,
            active=bool(self.active),
        )
        if stamp is not None:
            msg.header.stamp = stamp
        msg.header.frame_id = frame_id
        return msg
