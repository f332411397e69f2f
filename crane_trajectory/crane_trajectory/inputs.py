"""Planner inputs: the crane, its limits and a move's start and targets (Ruckig's
``InputParameter``). Validated when built: a malformed input raises ``ValueError``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from crane_common.crane import DEFAULT_CRANE
from crane_common.validation import check_range
from crane_trajectory.laws import LAWS

# the default crane: one description for every stage
_CRANE = DEFAULT_CRANE

ROBUST = ("none", "zv", "zvd")
_INF = math.inf


# ----------------------------------------------------------------------------- inputs


def _finite(owner: str, name: str, value: Any) -> None:
    check_range(f"{owner}.{name}", value)


def _positive(owner: str, name: str, value: Any, allow_inf: bool = False) -> None:
    check_range(f"{owner}.{name}", value, 0.0, low_open=True, allow_inf=allow_inf)


@dataclass(frozen=True)
class CraneMasses:
    """Masses [kg] and gravity [m/s^2]; the defaults are the shared crane description's
    (:class:`crane_common.crane.CraneDescription`, paper 000 Table 1).

    The trolley axis moves :math:`m_1 = ` ``trolley_mass``; the gantry axis moves
    :math:`m_1 = ` ``trolley_mass + gantry_mass``; the load is :math:`m_2 = ` ``payload_mass``.
    """

    trolley_mass: float = _CRANE.trolley_mass
    gantry_mass: float = _CRANE.gantry_mass
    payload_mass: float = _CRANE.payload_mass
    gravity: float = _CRANE.gravity

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _positive("CraneMasses", f.name, getattr(self, f.name))

    def axis_mass(self, axis: str) -> float:
        """:math:`m_1` [kg] of ``"trolley"`` or ``"gantry"``."""
        return self.trolley_mass if axis == "trolley" else self.trolley_mass + self.gantry_mass


@dataclass(frozen=True)
class AxisLimits:
    """Limits of one travel axis (SI).

    ``max_force`` is :math:`F_{max}` [N], ``max_force_rate`` :math:`F'_{max}` [N/s];
    ``max_acceleration`` [m/s^2] and ``max_jerk`` [m/s^3] bound the suspension point (``inf``:
    none); positions [m] bound the suspension point along the path. The defaults are the
    shared crane description's trolley drive.
    """

    max_velocity: float = _CRANE.trolley_max_speed
    max_force: float = _CRANE.trolley_max_force
    max_force_rate: float = _CRANE.max_force_rate
    max_acceleration: float = _INF
    max_jerk: float = _INF
    min_position: float = -_INF
    max_position: float = _INF

    def __post_init__(self) -> None:
        _positive("AxisLimits", "max_velocity", self.max_velocity)
        _positive("AxisLimits", "max_force", self.max_force)
        _positive("AxisLimits", "max_force_rate", self.max_force_rate)
        _positive("AxisLimits", "max_acceleration", self.max_acceleration, allow_inf=True)
        _positive("AxisLimits", "max_jerk", self.max_jerk, allow_inf=True)
        for name in ("min_position", "max_position"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or math.isnan(v):
                raise ValueError(f"AxisLimits.{name}={v!r} must be a number (inf allowed)")
        if not self.min_position < self.max_position:
            raise ValueError(
                f"AxisLimits.min_position={self.min_position!r} must be < "
                f"max_position={self.max_position!r}"
            )


@dataclass(frozen=True)
class HoistLimits:
    """Hoist limits: rope speed [m/s], acceleration [m/s^2], jerk [m/s^3], length [m].

    The defaults are the shared crane description's hoist (it has no jerk limit: 2 m/s^3).
    """

    max_rate: float = _CRANE.hoist_max_rate
    max_accel: float = _CRANE.hoist_max_accel
    max_jerk: float = 2.0
    min_length: float = _CRANE.rope_min
    max_length: float = _CRANE.rope_max

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _positive("HoistLimits", f.name, getattr(self, f.name))
        if not self.min_length < self.max_length:
            raise ValueError(
                f"HoistLimits.min_length={self.min_length!r} must be < "
                f"max_length={self.max_length!r}"
            )


@dataclass(frozen=True)
class AxisState:
    """Start of one travel axis: position [m] and velocity [m/s], sway-free (no sway)."""

    position: float = 0.0
    velocity: float = 0.0

    def __post_init__(self) -> None:
        _finite("AxisState", "position", self.position)
        _finite("AxisState", "velocity", self.velocity)


def _norm_target(owner: str, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{owner}={value!r} must be a number, NaN or None")
    if math.isnan(value):
        return None
    if not math.isfinite(value):
        raise ValueError(f"{owner}={value!r} must be finite (NaN or None keeps the axis)")
    return float(value)


@dataclass(frozen=True)
class MoveInput:
    """Validated input of one planning call (Ruckig's ``InputParameter``).

    A target of ``None`` or NaN keeps the axis: at rest it stays, moving it comes to a
    sway-free stop as soon as possible. Starts are sway-free (no sway angle, constant
    speed); the rope may start moving (rope acceleration zero).

    Raises
    ------
    ValueError
        For a malformed value (non-finite, non-positive limit, unknown law); which field,
        the value and the allowed range are named. Feasibility (targets inside the limits,
        speeds within limits) is not an exception: :meth:`Planner.calculate` reports it.
    """

    trolley: AxisState = field(default_factory=AxisState)
    gantry: AxisState = field(default_factory=AxisState)
    rope_length: float = 10.0
    rope_rate: float = 0.0
    trolley_target: float | None = None
    gantry_target: float | None = None
    rope_target: float | None = None
    crane: CraneMasses = field(default_factory=CraneMasses)
    trolley_limits: AxisLimits = field(default_factory=AxisLimits)
    gantry_limits: AxisLimits = field(
        default_factory=lambda: AxisLimits(
            max_velocity=_CRANE.gantry_max_speed, max_force=_CRANE.gantry_max_force
        )
    )
    hoist_limits: HoistLimits = field(default_factory=HoistLimits)
    law: str = "jerk_limited"
    synchronize: bool = True
    robust: str = "none"

    def __post_init__(self) -> None:
        for name, kind in (
            ("trolley", AxisState),
            ("gantry", AxisState),
            ("crane", CraneMasses),
            ("trolley_limits", AxisLimits),
            ("gantry_limits", AxisLimits),
            ("hoist_limits", HoistLimits),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"MoveInput.{name} must be a {kind.__name__}")
        _positive("MoveInput", "rope_length", self.rope_length)
        _finite("MoveInput", "rope_rate", self.rope_rate)
        for name in ("trolley_target", "gantry_target", "rope_target"):
            object.__setattr__(self, name, _norm_target(f"MoveInput.{name}", getattr(self, name)))
        if self.law not in LAWS:
            raise ValueError(f"MoveInput.law={self.law!r} must be one of {LAWS}")
        if self.robust not in ROBUST:
            raise ValueError(f"MoveInput.robust={self.robust!r} must be one of {ROBUST}")
        if not isinstance(self.synchronize, bool):
            raise ValueError(f"MoveInput.synchronize={self.synchronize!r} must be a bool")

    def replace(self, **changes: Any) -> MoveInput:
        """A validated copy with ``changes``."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_description(cls, desc: Any, **kwargs: Any) -> MoveInput:
        """Build limits and masses from a ``crane_common.crane.CraneDescription``-like object.

        ``kwargs`` give the start state and targets (and may override any field).
        """
        crane = CraneMasses(desc.trolley_mass, desc.gantry_mass, desc.payload_mass, desc.gravity)
        trolley = AxisLimits(
            desc.trolley_max_speed,
            desc.trolley_max_force,
            desc.max_force_rate,
            desc.trolley_max_accel,
            _INF,
            desc.trolley_min,
            desc.trolley_max,
        )
        gantry = AxisLimits(
            desc.gantry_max_speed,
            desc.gantry_max_force,
            desc.max_force_rate,
            desc.gantry_max_accel,
            _INF,
            desc.gantry_min,
            desc.gantry_max,
        )
        hoist = HoistLimits(
            desc.hoist_max_rate,
            desc.hoist_max_accel,
            max(2.0 * desc.hoist_max_accel, 0.1),
            desc.rope_min,
            desc.rope_max,
        )
        base: dict[str, Any] = {
            "crane": crane,
            "trolley_limits": trolley,
            "gantry_limits": gantry,
            "hoist_limits": hoist,
        }
        base.update(kwargs)
        return cls(**base)
