"""Hoist: the rope-rate reference passed on within the winch's rate and acceleration limits.

The command :math:`r_k` [m/s, + lengthens the rope] is the reference clipped to
:math:`\\pm\\dot L_{max}`, then capped so that the rope can still stop before
:math:`L_{max}` (lowering) or :math:`L_{min}` (hoisting), then moved from the previous
command by at most :math:`\\ddot L_{max}\\,\\Delta t`.

Stopping cap. Decelerating from :math:`r` by :math:`a\\Delta t` per step, each rate held for
one step, covers :math:`\\Delta t\\sum_k (r - k a \\Delta t) \\le r^2/(2a) + r\\Delta t/2`;
one more step of transport delay adds :math:`r\\Delta t`. The winch's first-order speed lag
:math:`\\tau` (``lag_s``) trails a ramp by :math:`\\tau` in time (:math:`r\\tau` of rope), and
in the cap's tail, where :math:`r_{cap} \\approx d/t_\\ell`, it closes a loop
:math:`\\tau\\ddot d + \\dot d + d/t_\\ell = 0` that creeps in without overrun only if it is
not underdamped, :math:`t_\\ell \\ge 4\\tau`. With :math:`t_\\ell = \\tfrac32\\Delta t + 4\\tau`
the largest admissible rate toward a limit at distance :math:`d` solves
:math:`r^2/(2a) + r t_\\ell = d`:

.. math:: r_{cap}(d) = a\\left(-t_\\ell + \\sqrt{t_\\ell^2 + 2d/a}\\right).

Following the cap needs a deceleration of at most ``a`` (:math:`dr_{cap}/dt = -a` on the
continuous curve, :math:`dr_{cap}/dt = -a\\,r/(r + a t_\\ell)`), so the acceleration limit
never forces an overrun.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from crane_common.validation import check_range, replace_checked
from crane_drive.speed_loop import rate_limit


@dataclass(frozen=True)
class HoistParams:
    """Winch limits and rope range. Defaults: crane_sim's CraneParams defaults."""

    rate_max_m_s: float = 2.0  #: |rope rate| limit [m/s]
    accel_max_m_s2: float = 1.0  #: |rope acceleration| limit [m/s^2]
    rope_min_m: float = 2.0  #: shortest rope [m]
    rope_max_m: float = 50.0  #: longest rope [m]
    lag_s: float = 0.05  #: winch speed-loop time constant [s] (crane_sim hoist_time_constant)

    def __post_init__(self) -> None:
        check_range("rate_max_m_s", self.rate_max_m_s, 0.0, low_open=True)
        check_range("accel_max_m_s2", self.accel_max_m_s2, 0.0, low_open=True)
        check_range("rope_min_m", self.rope_min_m, 0.0, low_open=True)
        check_range("rope_max_m", self.rope_max_m, self.rope_min_m, low_open=True)
        check_range("lag_s", self.lag_s, 0.0, 10.0)

    def replace_checked(self, **changes: Any) -> HoistParams:
        """Validated copy with ``changes``."""
        return replace_checked(self, **changes)

    @classmethod
    def from_crane(cls, crane: Any) -> HoistParams:
        """From an object with crane_sim ``CraneParams`` attribute names."""
        return cls(
            rate_max_m_s=crane.hoist_max_rate,
            accel_max_m_s2=crane.hoist_max_accel,
            rope_min_m=crane.rope_min,
            rope_max_m=crane.rope_max,
            lag_s=getattr(crane, "hoist_time_constant", 0.0),
        )


def stopping_rate_cap(
    distance_m: float, accel_m_s2: float, dt_s: float, lag_s: float = 0.0
) -> float:
    """Largest rope rate [m/s] that can still stop within ``distance_m`` (module docstring)."""
    if distance_m <= 0.0:
        return 0.0
    lag = 1.5 * dt_s + 4.0 * lag_s
    return accel_m_s2 * (-lag + math.sqrt(lag * lag + 2.0 * distance_m / accel_m_s2))


def hoist_step(
    params: HoistParams,
    previous_rate_m_s: float,
    rate_ref_m_s: float,
    rope_length_m: float,
    dt_s: float,
) -> float:
    """Rope-rate command [m/s] for one step (module docstring)."""
    rate = min(max(rate_ref_m_s, -params.rate_max_m_s), params.rate_max_m_s)
    a, lag = params.accel_max_m_s2, params.lag_s
    up_cap = stopping_rate_cap(params.rope_max_m - rope_length_m, a, dt_s, lag)
    down_cap = stopping_rate_cap(rope_length_m - params.rope_min_m, a, dt_s, lag)
    rate = min(max(rate, -down_cap), up_cap)
    return rate_limit(previous_rate_m_s, rate, params.accel_max_m_s2, dt_s)


class HoistLimiter:
    """Stateful wrapper: remembers the previous command."""

    def __init__(self, params: HoistParams) -> None:
        self.params = params
        self.rate_m_s = 0.0

    def step(self, rate_ref_m_s: float, rope_length_m: float, dt_s: float) -> float:
        """Rope-rate command [m/s]."""
        self.rate_m_s = hoist_step(self.params, self.rate_m_s, rate_ref_m_s, rope_length_m, dt_s)
        return self.rate_m_s
