"""Crane plant parameters: a frozen dataclass validated at the door.

The defaults are Table 1 of Raubar and Vrancic (2012) (paper 000, docs/design.md §1):
trolley M = 25 t, payload m = 30 t, rope l = 10 m, travel -17 m .. 37 m, g = 9.81 m/s^2.
Every optional effect (damping, friction, wind, sensor noise and latency, end stops,
rope-length limits) is off by default.

Besides :class:`CraneParams` this module offers what a ROS node needs to refuse a single
parameter change with a reason, without trial and error:

* :data:`FIELD_SPECS` - name -> :class:`FieldSpec` (kind, unit, allowed range, description),
  enough to build a ``ParameterDescriptor`` for every field;
* :func:`validate_field` - ``(name, value[, params]) -> str | None``: ``None`` when the value
  is acceptable, else the reason (the single-field range, and with ``params`` also the
  cross-field rules such as ``rope_min < rope_max``);
* :meth:`CraneParams.replace_checked` - a validated copy with some fields changed, or a
  ``ValueError`` naming the field, the value and the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

from crane_common.crane import DEFAULT_CRANE
from crane_common.validation import range_reason

__all__ = ["CraneParams", "FieldSpec", "FIELD_SPECS", "validate_field"]

_INF = math.inf


@dataclass(frozen=True)
class FieldSpec:
    """Kind, unit and allowed range of one :class:`CraneParams` field.

    ``low``/``high`` bound the value; ``low_open``/``high_open`` make a bound strict.
    Cross-field rules (e.g. ``rope_min < rope_max``) are not expressed here; they are
    checked by :meth:`CraneParams.__post_init__`.
    """

    kind: Literal["float", "int", "bool", "str"]
    unit: str
    low: float = -_INF
    high: float = _INF
    low_open: bool = False
    high_open: bool = False
    description: str = ""
    choices: tuple[str, ...] = ()  #: the allowed values of a "str" field

    def range_text(self) -> str:
        """Human-readable allowed range, e.g. ``(0, inf) kg``."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "one of " + ", ".join(self.choices)
        lo = "(" if self.low_open or self.low == -_INF else "["
        hi = ")" if self.high_open or self.high == _INF else "]"
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        kind = "integer " if self.kind == "int" else "finite "
        return f"{kind}{lo}{_fmt(self.low)}, {_fmt(self.high)}{hi}{unit}"

    def check(self, name: str, value: Any) -> str | None:
        """Return ``None`` if ``value`` is allowed for this field, else the reason."""
        if self.kind == "bool":
            if not isinstance(value, bool):
                return f"{name}={value!r} must be a bool ({self.range_text()})"
            return None
        if self.kind == "str":
            if value not in self.choices:
                return f"{name}={value!r} is not {self.range_text()}"
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"{name}={value!r} must be a number in {self.range_text()}"
        return range_reason(
            name,
            value,
            self.low,
            self.high,
            low_open=self.low_open,
            high_open=self.high_open,
            integer=self.kind == "int",
            unit="" if self.unit == "1" else self.unit,
        )


def _fmt(x: float) -> str:
    if x == _INF:
        return "inf"
    if x == -_INF:
        return "-inf"
    return f"{x:g}"


def _pos(unit: str, desc: str, high: float = _INF) -> FieldSpec:
    return FieldSpec("float", unit, 0.0, high, low_open=True, description=desc)


def _nonneg(unit: str, desc: str, high: float = _INF) -> FieldSpec:
    return FieldSpec("float", unit, 0.0, high, description=desc)


def _any(unit: str, desc: str) -> FieldSpec:
    return FieldSpec("float", unit, description=desc)


FIELD_SPECS: dict[str, FieldSpec] = {
    "trolley_mass": _pos("kg", "trolley mass M (moves in x on the gantry)"),
    "payload_mass": _pos("kg", "payload mass m (load at the rope end)"),
    "gantry_mass": _pos("kg", "gantry portal mass (moves in y carrying the trolley)"),
    "gravity": _pos("m/s^2", "gravitational acceleration g", high=100.0),
    "rope_length": _pos("m", "initial rope length, suspension point to load centre"),
    "trolley_min": _any("m", "lower trolley travel limit"),
    "trolley_max": _any("m", "upper trolley travel limit"),
    "gantry_min": _any("m", "lower gantry travel limit"),
    "gantry_max": _any("m", "upper gantry travel limit"),
    "rope_min": _pos("m", "shortest rope the hoist allows"),
    "rope_max": _pos("m", "longest rope the hoist allows"),
    "hoist_max_rate": _pos("m/s", "hoist rope-speed limit"),
    "hoist_max_accel": _pos("m/s^2", "hoist rope-acceleration limit"),
    "hoist_time_constant": _pos("s", "first-order lag of the speed-controlled winch", 10.0),
    "sway_damping_ratio": FieldSpec(
        "float", "1", 0.0, 1.0, high_open=True, description="viscous sway damping ratio"
    ),
    "trolley_friction": _nonneg("N s/m", "viscous trolley rail friction"),
    "gantry_friction": _nonneg("N s/m", "viscous gantry rail friction"),
    "wind_force": _any("N", "steady wind force on the load along +x"),
    "wind_force_y": _any("N", "steady wind force on the load along +y"),
    "wind_gust_std": _nonneg("N", "standard deviation of the gust force, per axis"),
    "wind_gust_time_constant": _pos("s", "correlation time of the gusts", 1000.0),
    "wind_seed": FieldSpec("int", "1", 0, 2**63 - 1, description="seed of the gust generator"),
    "sensor_angle_noise": _nonneg("rad", "std of white noise on the measured sway angles", 1.0),
    "sensor_rate_noise": _nonneg("rad/s", "std of white noise on the measured sway rates", 10.0),
    "sensor_latency": _nonneg("s", "delay of the measured sway", 10.0),
    "sensor_seed": FieldSpec("int", "1", 0, 2**63 - 1, description="seed of the sensor noise"),
    "sensor_rate": _nonneg(
        "Hz", "frame rate of the sway sensor (sample and hold); 0: every step", 1000.0
    ),
    "sensor_dropout_start": _nonneg("s", "time the sway sensor's fault starts"),
    "sensor_dropout_duration": _nonneg("s", "how long the sway sensor's fault lasts (0: none)"),
    "sensor_fault": FieldSpec(
        "str",
        "",
        description="the sway sensor's fault: lost (target lost, NaN, status LOST), nan (NaN "
        "reported as fresh) or stuck (the last sample repeated as fresh)",
        choices=("lost", "nan", "stuck"),
    ),
    "rope_length_bias": FieldSpec(
        "float",
        "1",
        -0.5,
        0.5,
        description="error of the reported rope length and rate: true value times 1 + bias",
    ),
    "end_stops": FieldSpec("bool", "", description="hard end stops at the travel limits"),
    "rope_limits": FieldSpec("bool", "", description="hoist stops at rope_min / rope_max"),
    "dt": _pos("s", "internal integration step", high=0.05),
}


@dataclass(frozen=True)
class CraneParams:
    """Physical and numerical parameters of the crane plant (SI units).

    The crane's defaults are the one crane description's, ``crane_common.crane.DEFAULT_CRANE``
    (Table 1 of paper 000: Panamax ship-to-shore crane, Port of Koper).
    All optional effects are off by default. See :data:`FIELD_SPECS` for every field's
    unit and allowed range.

    Notes
    -----
    * ``sway_damping_ratio`` zeta is the damping ratio of the pendulum about a *held*
      suspension point: the internal damper between rope and suspension point has the
      coefficient ``c = 2 zeta m sqrt(g/L)`` [N s/m] at the current rope length L, acting on
      the load's velocity relative to the suspension point (perpendicular to the rope), and
      its reaction acts on the trolley. With a force-driven free trolley the sway mode's
      damping ratio is then ``zeta sqrt((M+m)/M)`` (see ``crane_sim.model.damping_ratio``).
    * The hoist is a speed-controlled winch: the commanded rope speed is clipped to
      ``hoist_max_rate`` and followed through a first-order lag of ``hoist_time_constant``
      whose acceleration is clipped to ``hoist_max_accel``.
    * ``rope_limits``: the winch brakes onto ``rope_min`` / ``rope_max`` within its
      acceleration limit and stops there. Off, nothing stops it but a hard floor of 0.1 m
      (``crane_sim.dynamics.ROPE_FLOOR``) that keeps the pendulum model defined.
    * ``end_stops``: travel is clamped at the limits; hitting a stop is a plastic impact of
      the suspension point (its velocity along that axis becomes zero, the load only feels
      it through the rope); each new contact is counted by the plant.
    * Gusts are an Ornstein-Uhlenbeck (first-order Gauss-Markov) force per horizontal axis,
      standard deviation ``wind_gust_std``, correlation time ``wind_gust_time_constant``,
      deterministic given ``wind_seed``.
    """

    trolley_mass: float = DEFAULT_CRANE.trolley_mass  # M [kg] (paper 000 Table 1)
    payload_mass: float = DEFAULT_CRANE.payload_mass  # m [kg]
    gantry_mass: float = DEFAULT_CRANE.gantry_mass  # gantry portal [kg]; carries the trolley in y
    gravity: float = DEFAULT_CRANE.gravity  # [m/s^2]
    rope_length: float = 10.0  # initial rope length [m]
    trolley_min: float = DEFAULT_CRANE.trolley_min  # travel limits [m] (paper 000)
    trolley_max: float = DEFAULT_CRANE.trolley_max
    gantry_min: float = DEFAULT_CRANE.gantry_min
    gantry_max: float = DEFAULT_CRANE.gantry_max
    rope_min: float = DEFAULT_CRANE.rope_min  # [m]
    rope_max: float = DEFAULT_CRANE.rope_max  # [m]
    hoist_max_rate: float = DEFAULT_CRANE.hoist_max_rate  # [m/s]
    hoist_max_accel: float = DEFAULT_CRANE.hoist_max_accel  # [m/s^2]
    hoist_time_constant: float = 0.05  # winch speed-loop lag [s]
    sway_damping_ratio: float = 0.0  # viscous sway damping as a damping ratio [1]
    trolley_friction: float = 0.0  # viscous rail friction [N s/m]
    gantry_friction: float = 0.0  # [N s/m]
    wind_force: float = 0.0  # steady wind on the load along x [N]
    wind_force_y: float = 0.0  # steady wind on the load along y [N]
    wind_gust_std: float = 0.0  # gust force std per axis [N]
    wind_gust_time_constant: float = 2.0  # gust correlation time [s]
    wind_seed: int = 0
    sensor_angle_noise: float = 0.0  # std of the noise on the measured angles [rad]
    sensor_rate_noise: float = 0.0  # std of the noise on the measured rates [rad/s]
    sensor_latency: float = 0.0  # delay of the measured sway [s]
    sensor_seed: int = 0
    sensor_rate: float = 0.0  # sway sensor frame rate [Hz]; 0: every internal step
    sensor_dropout_start: float = 0.0  # [s]
    sensor_dropout_duration: float = 0.0  # [s]; 0: no fault
    sensor_fault: str = "lost"  # lost | nan | stuck
    rope_length_bias: float = 0.0  # reported rope = true rope * (1 + bias) [1]
    end_stops: bool = False  # hard end stops at the travel limits
    rope_limits: bool = False  # the hoist stops at rope_min / rope_max
    dt: float = 1e-3  # internal integration step [s]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            reason = FIELD_SPECS[f.name].check(f.name, getattr(self, f.name))
            if reason is not None:
                raise ValueError(reason)
        reason = _cross_check(self)
        if reason is not None:
            raise ValueError(reason)

    def replace_checked(self, **changes: Any) -> CraneParams:
        """Return a validated copy with ``changes`` applied.

        Raises
        ------
        ValueError
            If a name is not a field, or the new value (or the resulting combination)
            is not allowed; the message names the field, the value and the allowed range.
        """
        for name in changes:
            if name not in FIELD_SPECS:
                raise ValueError(f"{name!r} is not a CraneParams field")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """All fields as a plain dict (for parameter files and reports)."""
        return dataclasses.asdict(self)


def _cross_check(p: CraneParams) -> str | None:
    """Rules that relate several fields; ``None`` if all hold."""
    if not p.trolley_min < p.trolley_max:
        return f"trolley_min={p.trolley_min!r} must be < trolley_max={p.trolley_max!r}"
    if not p.gantry_min < p.gantry_max:
        return f"gantry_min={p.gantry_min!r} must be < gantry_max={p.gantry_max!r}"
    if not p.rope_min < p.rope_max:
        return f"rope_min={p.rope_min!r} must be < rope_max={p.rope_max!r}"
    if not p.rope_min <= p.rope_length <= p.rope_max:
        return (
            f"rope_length={p.rope_length!r} is outside the allowed range "
            f"[rope_min, rope_max] = [{p.rope_min!r}, {p.rope_max!r}] m"
        )
    if p.dt > p.hoist_time_constant:
        # The winch lag must be resolved by the fixed step (RK4 stability of the lag).
        return (
            f"dt={p.dt!r} must be <= hoist_time_constant={p.hoist_time_constant!r} s "
            "so the winch lag is resolved"
        )
    return None


def validate_field(name: str, value: Any, params: CraneParams | None = None) -> str | None:
    """Check one parameter change without raising.

    Parameters
    ----------
    name
        Field name of :class:`CraneParams`.
    value
        Proposed value.
    params
        Current parameters. When given, the cross-field rules (``rope_min < rope_max``,
        ``rope_length`` within the rope limits, ...) are checked for the combination too.

    Returns
    -------
    str or None
        ``None`` if the change is acceptable, else the reason (field, value, allowed range).
    """
    spec = FIELD_SPECS.get(name)
    if spec is None:
        return f"{name!r} is not a crane parameter"
    reason = spec.check(name, value)
    if reason is not None or params is None:
        return reason
    try:
        params.replace_checked(**{name: value})
    except ValueError as exc:
        return str(exc)
    return None
