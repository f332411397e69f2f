"""The shaper stage: operator demand in, shaped velocity reference out (pure, no rclpy).

What ``shaper_node`` and the offline runner both run. Per control step:

1. The latest operator demand (JoystickCommand or a mapped sensor_msgs/Joy) is taken if it
   is valid; a NaN, infinite or out-of-range demand is rejected, counted, and replaced by
   **zero** (a sway-free stop, never a held full-speed demand from a faulty device).
2. ``enable`` false, or no demand for ``joystick_timeout_s``, also sets the demand to zero:
   the stop goes through the shaper, it is sway-free, never a hard stop.
3. Each axis's demand (a fraction of that axis's maximum, in [-1, 1]) passes the axis's
   :class:`~crane_shaper.filter.ShapingFilter`, retuned every step to the sway frequency at
   the current rope length (:func:`~crane_shaper.design.design_frequency` for the drive
   mode). The hoist is only rate limited: hoisting does not excite sway directly.
4. Velocity reference = shaped demand x the axis's maximum speed; acceleration
   feed-forward = the shaped demand's rate x the maximum speed.

In ``force`` drive mode (paper 000's drive) the demand is a fraction of F_max; the stage
shapes it the same way (rate limit F'_max / F_max [1/s]) and reports it scaled by the
maximum speed, which the drive bridge turns back into a force (demand x F_max).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import cast

from crane_common.crane import DEFAULT_CRANE
from crane_common.reference import Reference as Reference  # the one type, re-exported
from crane_common.validation import check_range
from crane_shaper.design import DRIVE_MODES, DriveMode, design_frequency
from crane_shaper.filter import FilterParams, ShapingFilter
from crane_shaper.shapers import get_spec, validate_damping

AXES = ("trolley", "gantry")
# Below this a shaped demand is at rest [fraction of the maximum].
REST = 1e-9


@dataclass(frozen=True)
class ShaperConfig:
    """Everything the stage needs, SI units; validated on construction."""

    control_period_s: float = 0.01
    drive_mode: DriveMode = "speed"
    kind: str = "zvd"
    damping_ratio: float = 0.0
    frequency_override_rad_s: float = 0.0  # > 0: a measured sway frequency replaces the model
    joystick_timeout_s: float = 0.5
    trolley_max_speed: float = DEFAULT_CRANE.trolley_max_speed
    trolley_max_accel: float = DEFAULT_CRANE.trolley_max_accel
    gantry_max_speed: float = DEFAULT_CRANE.gantry_max_speed
    gantry_max_accel: float = DEFAULT_CRANE.gantry_max_accel
    hoist_max_rate: float = DEFAULT_CRANE.hoist_max_rate
    hoist_max_accel: float = DEFAULT_CRANE.hoist_max_accel
    trolley_max_force: float = DEFAULT_CRANE.trolley_max_force
    gantry_max_force: float = DEFAULT_CRANE.gantry_max_force
    max_force_rate: float = DEFAULT_CRANE.max_force_rate
    trolley_mass: float = DEFAULT_CRANE.trolley_mass
    gantry_mass: float = DEFAULT_CRANE.gantry_mass
    payload_mass: float = DEFAULT_CRANE.payload_mass
    gravity: float = DEFAULT_CRANE.gravity

    def __post_init__(self) -> None:
        if self.drive_mode not in DRIVE_MODES:
            raise ValueError(
                f"drive_mode must be one of {', '.join(DRIVE_MODES)}, got {self.drive_mode!r}"
            )
        spec = get_spec(self.kind)
        validate_damping(self.damping_ratio, spec.max_damping_ratio, "damping_ratio")
        for name, value in vars(self).items():
            if isinstance(value, float):
                check_range(name, value)  # finite; the crane's own ranges are checked upstream
        # 0 means: no measured frequency, use the model's
        check_range("frequency_override_rad_s", self.frequency_override_rad_s, 0.0, unit="rad/s")
        check_range("control_period_s", self.control_period_s, 0.0, low_open=True, unit="s")
        check_range("joystick_timeout_s", self.joystick_timeout_s, 0.0, low_open=True, unit="s")

    def axis_rate(self, axis: str) -> float:
        """Rate limit of a demand fraction [1/s]: a_max / v_max, or F'_max / F_max."""
        if self.drive_mode == "force":
            return self.max_force_rate / cast(float, getattr(self, f"{axis}_max_force"))
        return cast(float, getattr(self, f"{axis}_max_accel")) / cast(
            float, getattr(self, f"{axis}_max_speed")
        )

    def frequency(self, axis: str, rope_length_m: float) -> float:
        """Sway frequency the axis's shaper is tuned to [rad/s]."""
        carried = self.trolley_mass if axis == "trolley" else self.gantry_mass + self.trolley_mass
        return design_frequency(
            self.drive_mode,
            rope_length_m,
            trolley_mass_kg=carried,
            payload_mass_kg=self.payload_mass,
            gravity_m_s2=self.gravity,
            measured_frequency_rad_s=self.frequency_override_rad_s or None,
        )


@dataclass(frozen=True)
class Demand:
    """Operator demand: fractions of each axis's maximum in [-1, 1]; ``enable`` the dead-man."""

    trolley: float = 0.0
    gantry: float = 0.0
    hoist: float = 0.0
    enable: bool = False


@dataclass
class ShaperCounters:
    accepted: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    timeouts: int = 0  # transitions into "no demand for joystick_timeout_s"


def demand_rejection(demand: Demand) -> str | None:
    """Why a demand is refused (``non_finite_<axis>`` / ``out_of_range_<axis>``), or None."""
    for axis in ("trolley", "gantry", "hoist"):
        value = getattr(demand, axis)
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"malformed_{axis}"
        if not math.isfinite(value):
            return f"non_finite_{axis}"
        if abs(value) > 1.0:
            return f"out_of_range_{axis}"
    return None


class ShaperStage:
    """Rate limiter + shaper per axis, retuned to the rope length (module docstring)."""

    def __init__(self, config: ShaperConfig, rope_length_m: float) -> None:
        self.config = config
        self.counters = ShaperCounters()
        self._demand = Demand()
        self._demand_time: float | None = None
        self._timed_out = False
        self._filters = self._make_filters(config, rope_length_m)

    @staticmethod
    def _make_filters(config: ShaperConfig, rope_length_m: float) -> dict[str, ShapingFilter]:
        filters = {
            axis: ShapingFilter(
                FilterParams(
                    config.control_period_s,
                    config.axis_rate(axis),
                    config.kind,
                    config.damping_ratio,
                ),
                config.frequency(axis, rope_length_m),
            )
            for axis in AXES
        }
        hoist_rate = config.hoist_max_accel / config.hoist_max_rate
        # Any frequency will do for "none": it has a single impulse at t = 0.
        filters["hoist"] = ShapingFilter(
            FilterParams(config.control_period_s, hoist_rate, "none"), 1.0
        )
        return filters

    @property
    def at_rest(self) -> bool:
        return all(abs(f.value) < REST and abs(f.limited) < REST for f in self._filters.values())

    def reconfigure(self, config: ShaperConfig, rope_length_m: float) -> None:
        """Swap in a new configuration without a jump in the reference.

        Kind and damping change live (the filter superposes old and new shapers); anything
        that changes the filters' structure (rates, period, drive mode) only at rest.
        Raises ValueError (and changes nothing) when that is not possible now.
        """
        old = self.config
        structural = (
            config.control_period_s != old.control_period_s
            or config.drive_mode != old.drive_mode
            or any(config.axis_rate(a) != old.axis_rate(a) for a in AXES)
            or config.hoist_max_accel / config.hoist_max_rate
            != old.hoist_max_accel / old.hoist_max_rate
        )
        if structural and not self.at_rest:
            raise ValueError(
                "drive_mode, control period and speed/acceleration/force limits can change "
                "only while the crane is at rest"
            )
        # Validate the new shaper at the current frequency before touching anything.
        for axis in AXES:
            get_spec(config.kind)(config.frequency(axis, rope_length_m), config.damping_ratio)
        if structural:
            self._filters = self._make_filters(config, rope_length_m)
        else:
            for axis in AXES:
                self._filters[axis].set_shaper(config.kind, config.damping_ratio)
        self.config = config

    def command(self, demand: Demand, now_s: float) -> str | None:
        """Take an operator demand; return the rejection reason, or None if accepted.

        A rejected demand is replaced by zero (a sway-free stop) and counted.
        """
        reason = demand_rejection(demand)
        if reason:
            self.reject(reason, now_s)
        else:
            self.counters.accepted += 1
            self._demand, self._demand_time = demand, now_s
        return reason

    def reject(self, reason: str, now_s: float) -> None:
        """Count a demand refused for ``reason``; the demand becomes zero (sway-free stop)."""
        self.counters.rejected[reason] = self.counters.rejected.get(reason, 0) + 1
        self._demand, self._demand_time = Demand(), now_s

    def step(self, now_s: float, rope_length_m: float) -> Reference:
        """Advance one control period; return the reference for this step."""
        demand = self._demand
        stale = self._demand_time is None or now_s - self._demand_time > (
            self.config.joystick_timeout_s
        )
        if stale and not self._timed_out and self._demand_time is not None:
            self.counters.timeouts += 1
        self._timed_out = stale
        if stale or not demand.enable:
            demand = Demand()
        out = {}
        for axis in AXES:
            sample = self._filters[axis].update(
                getattr(demand, axis), self.config.frequency(axis, rope_length_m)
            )
            vmax = getattr(self.config, f"{axis}_max_speed")
            out[axis] = (sample.value * vmax, sample.rate * vmax)
        hoist = self._filters["hoist"].update(demand.hoist)
        moving = not self.at_rest
        operator = demand.enable and any(
            getattr(demand, a) != 0.0 for a in ("trolley", "gantry", "hoist")
        )
        return Reference(
            stamp_s=now_s,
            trolley_velocity=out["trolley"][0],
            trolley_acceleration=out["trolley"][1],
            gantry_velocity=out["gantry"][0],
            gantry_acceleration=out["gantry"][1],
            rope_rate=hoist.value * self.config.hoist_max_rate,
            active=operator or moving,  # the operator drives, or a shaped motion runs out
        )
