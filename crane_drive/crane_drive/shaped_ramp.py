"""Shaped ramps: the sway-free deceleration used for watchdog stops, soft limits and hand-overs.

A ramp of a velocity-like signal from ``initial`` to zero at a constant rate ``rate``,

.. math:: r(\\tau) = \\begin{cases} v_0 & \\tau < 0 \\\\
          \\operatorname{sign}(v_0)\\max(|v_0| - a\\tau, 0) & \\tau \\ge 0, \\end{cases}

is convolved with an impulse shaper :math:`\\{(A_i, t_i)\\}`, :math:`\\sum_i A_i = 1`:

.. math:: v(t) = \\sum_i A_i\\, r(t - t_0 - t_i).

For a pendulum whose suspension point follows :math:`v(t)` (stiff speed loop,
:math:`\\omega = \\sqrt{g/L}`) or whose cart-plus-load centre of mass does (open-loop force,
:math:`\\omega = \\sqrt{(M+m) g / (M L)}`), a ZV shaper at that :math:`\\omega` leaves no
residual sway (linearized model): each ramp edge is an acceleration step that the shaper
splits into two half steps half a period apart, whose sway responses cancel.

The distance covered from :math:`t_0` until the end is

.. math:: d = \\int_0^\\infty v\\,dt = \\sum_i A_i (v_0 t_i + v_0 |v_0| / (2a))
          = v_0 |v_0| / (2a) + v_0 t_c,\\qquad t_c = \\sum_i A_i t_i,

i.e. the shaper delays the stop by its amplitude-weighted mean time :math:`t_c` on average,
adding :math:`|v_0| t_c` to the unshaped braking distance. For ZV, :math:`t_c = T_s/2` with
:math:`T_s = \\pi/\\omega_d` the shaper's duration.

The superposition of shaped ramps is again sway-free, which is how a hand-over between two
references is made bumpless: the jump between the old and the new reference is added as an
offset that decays along a shaped ramp (see :mod:`crane_drive.bridge`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from crane_common import shapers
from crane_common.validation import check_range

#: tolerance on the sum of shaper amplitudes
_AMPLITUDE_SUM_TOL = 1e-9


@dataclass(frozen=True)
class ImpulseShaper:
    """An impulse shaper: amplitudes ``A_i`` [1] at times ``t_i`` [s] (``t_0`` = 0 s).

    Amplitudes must sum to 1 (unity static gain) and times must be non-decreasing and
    non-negative. Negative amplitudes (e.g. negative-impulse shapers) are allowed.
    """

    amplitudes: tuple[float, ...]
    times_s: tuple[float, ...]

    def __post_init__(self) -> None:
        amps = tuple(float(a) for a in self.amplitudes)
        times = tuple(float(t) for t in self.times_s)
        object.__setattr__(self, "amplitudes", amps)
        object.__setattr__(self, "times_s", times)
        if len(amps) == 0 or len(amps) != len(times):
            raise ValueError(
                f"amplitudes (len {len(amps)}) and times_s (len {len(times)}) must be "
                "non-empty and of equal length"
            )
        for i, (a, t) in enumerate(zip(amps, times, strict=True)):
            check_range(f"amplitudes[{i}]", a)
            check_range(f"times_s[{i}]", t, 0.0)
        if any(t1 < t0 for t0, t1 in zip(times, times[1:], strict=False)):
            raise ValueError(f"times_s={times} must be non-decreasing")
        total = math.fsum(amps)
        if abs(total - 1.0) > _AMPLITUDE_SUM_TOL:
            raise ValueError(f"amplitudes={amps} sum to {total!r}; allowed range [1, 1]")

    @property
    def duration_s(self) -> float:
        """Time of the last impulse [s]."""
        return self.times_s[-1]

    @property
    def centroid_s(self) -> float:
        """Amplitude-weighted mean time :math:`t_c = \\sum A_i t_i` [s]."""
        return math.fsum(a * t for a, t in zip(self.amplitudes, self.times_s, strict=True))


#: a shaper design: sway frequency [rad/s] -> shaper (the node can pass the active one's)
ShaperDesign = Callable[[float], ImpulseShaper]


def zv_shaper(omega_rad_s: float, damping_ratio: float = 0.0) -> ImpulseShaper:
    """Zero-vibration shaper for an oscillator of natural frequency ``omega_rad_s``.

    The impulse pair of the shared table, :func:`crane_common.shapers.zv_shaper`:

    .. math:: K = e^{-\\zeta\\pi/\\sqrt{1-\\zeta^2}},\\quad
              A = \\left[\\tfrac{1}{1+K}, \\tfrac{K}{1+K}\\right],\\quad
              t = [0, \\pi / \\omega_d],\\ \\omega_d = \\omega\\sqrt{1-\\zeta^2}.
    """
    check_range("omega_rad_s", omega_rad_s, 0.0, low_open=True)
    check_range("damping_ratio", damping_ratio, 0.0, 1.0, high_open=True)
    amplitudes, times = shapers.zv_shaper(float(omega_rad_s), float(damping_ratio))
    return ImpulseShaper(tuple(amplitudes.tolist()), tuple(times.tolist()))


@dataclass(frozen=True)
class ShapedRamp:
    """A shaped ramp from ``initial`` to 0 at ``rate`` [unit/s], starting at ``start_s`` [s].

    See the module docstring for the math. ``initial`` is a velocity [m/s] for stops and
    hand-over offsets, ``rate`` the axis's deceleration limit [m/s^2].
    """

    start_s: float
    initial: float
    rate: float
    shaper: ImpulseShaper

    def __post_init__(self) -> None:
        check_range("start_s", self.start_s)
        check_range("initial", self.initial)
        check_range("rate", self.rate, 0.0, low_open=True)

    @property
    def ramp_duration_s(self) -> float:
        """Duration of the unshaped ramp, :math:`|v_0|/a` [s]."""
        return abs(self.initial) / self.rate

    @property
    def end_s(self) -> float:
        """Time at which the shaped ramp has reached zero [s]."""
        return self.start_s + self.shaper.duration_s + self.ramp_duration_s

    @property
    def distance(self) -> float:
        """Signed integral from ``start_s`` to the end: :math:`v_0|v_0|/(2a) + v_0 t_c`."""
        v0 = self.initial
        return v0 * abs(v0) / (2.0 * self.rate) + v0 * self.shaper.centroid_s

    def _ramp(self, tau: float) -> float:
        if tau <= 0.0:
            return self.initial
        mag = abs(self.initial) - self.rate * tau
        return math.copysign(mag, self.initial) if mag > 0.0 else 0.0

    def _ramp_integral(self, tau: float) -> float:
        """:math:`\\int_0^{\\tau} r\\,d\\tau'` for tau >= 0 (and v0 * tau for tau < 0)."""
        v0 = self.initial
        if tau <= 0.0:
            return v0 * tau
        t_end = self.ramp_duration_s
        s = min(tau, t_end)
        return math.copysign(abs(v0) * s - 0.5 * self.rate * s * s, v0)

    def value(self, t_s: float) -> float:
        """Shaped ramp value at time ``t_s`` [s]."""
        tau = t_s - self.start_s
        return math.fsum(
            a * self._ramp(tau - ti)
            for a, ti in zip(self.shaper.amplitudes, self.shaper.times_s, strict=True)
        )

    def derivative(self, t_s: float) -> float:
        """Time derivative of :meth:`value` at ``t_s`` (right-continuous) [unit/s]."""
        tau = t_s - self.start_s
        t_end = self.ramp_duration_s
        slope = -math.copysign(self.rate, self.initial)
        return math.fsum(
            a * slope
            for a, ti in zip(self.shaper.amplitudes, self.shaper.times_s, strict=True)
            if 0.0 <= tau - ti < t_end
        )

    def mean_derivative(self, t_s: float, dt_s: float) -> float:
        """Mean derivative over ``[t_s, t_s + dt_s]``: ``(value(t+dt) - value(t)) / dt``.

        A force held (zero-order hold) for ``dt_s`` at ``mass * mean_derivative`` gives the
        mass exactly the ramp's change of velocity over the step, whatever the sampling
        phase of the ramp's edges (used by the open-loop, feed-forward stop).
        """
        check_range("dt_s", dt_s, 0.0, low_open=True)
        return (self.value(t_s + dt_s) - self.value(t_s)) / dt_s

    def integral(self, t0_s: float, t1_s: float) -> float:
        """:math:`\\int_{t_0}^{t_1} v\\,dt` (closed form) [unit * s]."""

        def cum(t: float) -> float:
            tau = t - self.start_s
            return math.fsum(
                a * self._ramp_integral(tau - ti)
                for a, ti in zip(self.shaper.amplitudes, self.shaper.times_s, strict=True)
            )

        return cum(t1_s) - cum(t0_s)

    def done(self, t_s: float) -> bool:
        """True once the ramp has reached zero."""
        return t_s >= self.end_s
