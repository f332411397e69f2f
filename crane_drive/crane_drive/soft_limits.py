"""Soft travel limits: cap the speed near the end of travel so a sway-free stop still fits.

Braking model. A stop from speed :math:`v` is a ramp at the deceleration limit :math:`a`
convolved with the active shaper (:mod:`crane_drive.shaped_ramp`); its distance is

.. math:: d(v) = \\frac{v^2}{2a} + v\\,t_c,

with :math:`t_c = \\sum_i A_i t_i` the shaper's amplitude-weighted mean time
(:math:`T_s/2` for ZV). The allowed speed toward a limit at remaining distance :math:`s`
(less a safety ``margin_m``) is the largest :math:`v` with :math:`d(v) + margin \\le s`:

.. math:: v_{allow}(s) = a\\left(-t_c + \\sqrt{t_c^2 + 2 (s - margin)/a}\\right).

A generic braking model (any callable :math:`d(v)`, increasing in :math:`v`) is inverted
by bisection.

:class:`SoftLimitGuard` applies the cap sway-free: when the reference speed toward a limit
reaches :math:`v_{allow}` it *latches* a shaped stop (a :class:`ShapedRamp` from that speed,
at the current sway frequency) and, while latched, passes the reference toward the limit
only up to that stop profile. The stop covers exactly :math:`d(v)` so the axis halts
``margin_m`` short of the limit with no residual sway (when entered at steady speed). The
latch is released when the reference no longer points toward the limit. The end stop is
never needed; the margin only absorbs one control step of detection delay and tracking
error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from crane_common.validation import check_range, replace_checked
from crane_drive.shaped_ramp import ImpulseShaper, ShapedRamp

#: braking distance model: speed magnitude [m/s] -> distance [m]
BrakingModel = Callable[[float], float]


def braking_distance(speed_m_s: float, decel_m_s2: float, centroid_s: float) -> float:
    """:math:`d(v) = v^2/(2a) + v t_c` for a shaped ramp stop (speed magnitude used)."""
    v = abs(speed_m_s)
    return v * v / (2.0 * decel_m_s2) + v * centroid_s


def max_speed_within(distance_m: float, decel_m_s2: float, centroid_s: float) -> float:
    """Largest speed whose shaped stop fits in ``distance_m`` (inverse of braking_distance)."""
    if distance_m <= 0.0:
        return 0.0
    a, tc = decel_m_s2, centroid_s
    # Written as 2 s / (tc + sqrt(tc^2 + 2 s / a)) to avoid cancellation for small s.
    return 2.0 * distance_m / (tc + math.sqrt(tc * tc + 2.0 * distance_m / a))


def invert_braking_model(
    model: BrakingModel, distance_m: float, speed_hi_m_s: float, tol_m_s: float = 1e-6
) -> float:
    """Largest speed in [0, ``speed_hi_m_s``] with ``model(v) <= distance_m`` (bisection)."""
    if distance_m <= 0.0:
        return 0.0
    if model(speed_hi_m_s) <= distance_m:
        return speed_hi_m_s
    lo, hi = 0.0, speed_hi_m_s
    while hi - lo > tol_m_s:
        mid = 0.5 * (lo + hi)
        if model(mid) <= distance_m:
            lo = mid
        else:
            hi = mid
    return lo


@dataclass(frozen=True)
class SoftLimitParams:
    """Travel range of one axis and the margin kept short of each limit [m]."""

    position_min_m: float = -17.0
    position_max_m: float = 37.0
    margin_m: float = 0.5
    enabled: bool = True

    def __post_init__(self) -> None:
        check_range("position_min_m", self.position_min_m)
        check_range("position_max_m", self.position_max_m, self.position_min_m, low_open=True)
        span = self.position_max_m - self.position_min_m
        check_range("margin_m", self.margin_m, 0.0, span / 2.0, high_open=True)
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled={self.enabled!r} must be a bool")

    def replace_checked(self, **changes: Any) -> SoftLimitParams:
        """Validated copy with ``changes``."""
        return replace_checked(self, **changes)

    def remaining(self, position_m: float, direction: int) -> float:
        """Distance [m] to the limit in ``direction`` (+1 or -1), less the margin."""
        if direction > 0:
            return self.position_max_m - self.margin_m - position_m
        return position_m - (self.position_min_m + self.margin_m)


def speed_caps(
    params: SoftLimitParams,
    position_m: float,
    decel_m_s2: float,
    centroid_s: float,
    braking_model: BrakingModel | None = None,
    speed_hi_m_s: float = 100.0,
) -> tuple[float, float]:
    """Allowed speed magnitudes ``(toward -, toward +)`` at ``position_m`` [m/s]."""
    caps = []
    for direction in (-1, 1):
        s = params.remaining(position_m, direction)
        if braking_model is None:
            caps.append(max_speed_within(s, decel_m_s2, centroid_s))
        else:
            caps.append(invert_braking_model(braking_model, s, speed_hi_m_s))
    return caps[0], caps[1]


class SoftLimitGuard:
    """Latching, sway-free speed cap for one axis (module docstring).

    ``braking_model`` overrides :func:`braking_distance` with the active shaper's t_c (for
    a profile whose stop is not a shaped ramp, e.g. a planner's own); the stop profile the
    guard generates is always a shaped ramp with the shaper passed to :meth:`apply`.
    """

    def __init__(
        self,
        params: SoftLimitParams,
        decel_m_s2: float,
        braking_model: BrakingModel | None = None,
    ) -> None:
        check_range("decel_m_s2", decel_m_s2, 0.0, low_open=True)
        self.params = params
        self.decel_m_s2 = decel_m_s2
        self.braking_model = braking_model
        self.direction = 0  #: +1/-1 while a limit stop is latched, else 0
        self.ramp: ShapedRamp | None = None
        #: the last shaper's centroid (the bridge passes the same shaper while the rope holds)
        self._centroid: tuple[ImpulseShaper, float] | None = None

    @property
    def active(self) -> bool:
        """True while a limit stop is latched."""
        return self.direction != 0

    def allowed_speed(self, position_m: float, direction: int, shaper: ImpulseShaper) -> float:
        """Allowed speed magnitude toward ``direction`` at ``position_m`` [m/s]."""
        s = self.params.remaining(position_m, direction)
        if self.braking_model is None:
            cached = self._centroid
            if cached is None or cached[0] is not shaper:
                cached = self._centroid = (shaper, shaper.centroid_s)
            return max_speed_within(s, self.decel_m_s2, cached[1])
        return invert_braking_model(self.braking_model, s, 100.0)

    def latch_if_needed(
        self,
        t_s: float,
        position_m: float,
        speed_m_s: float,
        shaper: ImpulseShaper,
        lookahead_s: float = 0.0,
    ) -> str | None:
        """Latch a shaped stop from ``speed_m_s`` if it no longer fits; returns the event.

        Used directly for force-mode axes, where ``speed_m_s`` is the measured speed and the
        caller turns :attr:`ramp` into a feed-forward force.
        """
        if not self.params.enabled or self.direction != 0 or speed_m_s == 0.0:
            return None
        direction = 1 if speed_m_s > 0.0 else -1
        predicted = position_m + speed_m_s * lookahead_s
        if abs(speed_m_s) < self.allowed_speed(predicted, direction, shaper):
            return None
        self.direction = direction
        self.ramp = ShapedRamp(t_s, speed_m_s, self.decel_m_s2, shaper)
        return "soft_limit_max" if direction > 0 else "soft_limit_min"

    def apply(
        self,
        t_s: float,
        position_m: float,
        v_ref_m_s: float,
        a_ref_m_s2: float,
        shaper: ImpulseShaper,
        lookahead_s: float = 0.0,
    ) -> tuple[float, float, str | None]:
        """Cap ``(v_ref, a_ref)``; returns ``(v, a, event)``, event "soft_limit_min|max".

        ``lookahead_s`` covers the discrete time: the check uses the position the axis will
        have reached that much later. 1.5 control periods: one step of detection delay plus
        half a step because a zero-order-held decreasing speed covers ``v dt / 2`` more
        than its integral.
        """
        if not self.params.enabled:
            return v_ref_m_s, a_ref_m_s2, None
        if self.direction != 0 and v_ref_m_s * self.direction <= 0.0:
            self.reset()  # the reference no longer points toward the limit
        event = self.latch_if_needed(t_s, position_m, v_ref_m_s, shaper, lookahead_s)
        if self.direction == 0 or self.ramp is None:
            return v_ref_m_s, a_ref_m_s2, event
        v_stop, a_stop = self.ramp.value(t_s), self.ramp.derivative(t_s)
        if v_ref_m_s * self.direction <= v_stop * self.direction:
            return v_ref_m_s, a_ref_m_s2, event  # the reference itself is slower: follow it
        return v_stop, a_stop, event

    def reset(self) -> None:
        """Drop a latched stop."""
        self.direction, self.ramp = 0, None
