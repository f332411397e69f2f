r"""Online, causal shaping filter for one axis: rate limiter, then impulse convolution.

Signal chain, one call of :meth:`ShapingFilter.update` per control period ``dt``::

    demand d_k --> rate limiter --> r(t) --> shaper  y(t) = sum_j A_j r(s_j(t)) --> y_k, a_k

Rate limiter
    During :math:`[t_k, t_{k+1}]` the limiter output moves from :math:`r_k` toward the
    demand :math:`d_k` at no more than ``max_rate`` (demand units per second):
    :math:`r_{k+1} = r_k + \mathrm{clip}(d_k - r_k, \pm R\,dt)`. So :math:`r(t)` is
    piecewise linear between the sample nodes and a step demand becomes a ramp. If the
    demand is a velocity in m/s, ``max_rate`` is the axis's maximum acceleration [m/s^2];
    if it is a fraction of the maximum speed :math:`v_{max}`, ``max_rate`` =
    :math:`a_{max}/v_{max}` [1/s].

Convolution with linear interpolation
    Impulse j of the shaper takes the limiter output at the earlier instant
    :math:`s_j(t) = t - t_j`; when :math:`t_j` is not a multiple of ``dt`` the value
    between two nodes is linearly interpolated. Because :math:`r(t)` *is* piecewise linear
    between the nodes, this interpolation is exact: ``y`` is the continuous-time convolution
    of the shaper with the limiter's ramp, sampled at the nodes, so the shaped command is as
    sway-free as the shaper itself (no rounding of impulse times to the sample grid).

Output and feed-forward
    At step k the filter returns :math:`y_k = y(t_k)` and the feed-forward rate
    :math:`a_k = (y_{k+1} - y_k)/dt` (the acceleration when the demand is a velocity).
    :math:`y_{k+1}` depends only on :math:`r` up to :math:`t_{k+1}`, which the limiter has
    just fixed, so this is causal, and a drive that applies :math:`a_k` for one period
    (zero-order hold) arrives exactly at :math:`y_{k+1}`. The price is one period of delay
    between a demand and its first effect on :math:`y`.

Live retune: impulse timing from the pendulum's phase
    With the rope length changing while the filter holds history (hoisting during travel)
    the frequency :math:`\omega(t)` varies. ``retune="phase"`` (default) keeps the phase
    :math:`\varphi(t) = \int_0^t \omega\,dt'` (rad; :math:`\omega` held per period) and
    places impulse j where the pendulum has turned through the impulse's design phase
    :math:`\theta_j = \omega_n t_j` (e.g. :math:`\pi` for the second ZV impulse):

    .. math:: \varphi(s_j(t)) = \varphi(t) - \theta_j .

    Why: for a slowly varying length the free sway is
    :math:`\theta(t) \approx c(t)\cos(\varphi(t) - \varphi_0)` (WKB), so an input increment
    at :math:`s` excites sway with phase :math:`\varphi(s)`. The shaper's copies of that
    increment then excite the pendulum at phases :math:`\varphi(s) + \theta_j`, exactly the
    spacing the shaper was designed for, and the vector sum cancels (up to the slow drift of
    the gain :math:`c`). At constant frequency :math:`\varphi(t) - \varphi(s) = \omega(t-s)`
    and this is the plain convolution. ``retune="current"`` (for comparison) uses the
    current frequency only, :math:`s_j = t - \theta_j / \omega(t)`; a shaper frozen at the
    start length is the same filter fed a constant frequency. bench/bench_shaper.py measures
    all three. Note: while the frequency rises (hoisting up) the phase-timed output can move
    up to :math:`\omega(t)/\omega(s)` times faster than ``max_rate``.

Live change of the shaper kind (or damping): superposition
    The shaper is linear, so the limiter output is split at the switch node :math:`t_s`
    into the increments before and after it. The old shaper keeps shaping the increments
    before :math:`t_s`, the new one shapes those after:

    .. math:: y(t) = r_0 + \sum_{seg} \Big(\sum_j A^{seg}_j\,
              r\big(\mathrm{clip}(s^{seg}_j(t), a_{seg}, b_{seg})\big) - r(a_{seg})\Big).

    At the switch the new part is zero and the old part unchanged, so the output continues
    without a jump; every increment is shaped by one complete shaper, so the motion stays
    sway-free through the change. Once the old shaper's last impulse has passed
    :math:`t_s` its part is the constant :math:`r(t_s) - r(a)` and it is folded away.
    While both overlap the output's rate is at most (sum of the still-active weights of both)
    x ``max_rate`` <= 2 ``max_rate`` (e.g. 1.25 for ZVD -> ZV); it never steps.

Stop
    A zero demand goes through the limiter and the shaper like any other: a sway-free stop.
"""

from __future__ import annotations

import bisect
import math
import numbers
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from .shapers import get_spec, shaper_phases, validate_damping, validate_frequency

RetuneMode = Literal["phase", "current"]
RETUNE_MODES: tuple[str, ...] = ("phase", "current")


@dataclass(frozen=True)
class FilterParams:
    """Parameters of one axis's :class:`ShapingFilter`.

    Attributes
    ----------
    dt_s : float
        Control period [s], > 0.
    max_rate : float
        Rate limit in demand units per second, > 0 (the axis's maximum acceleration
        expressed in demand units, see the module docstring).
    kind : str
        Shaper kind, a key of :data:`crane_shaper.shapers.SHAPERS`.
    damping_ratio : float
        Sway damping ratio the shaper is designed for, in the kind's valid range.
    retune : {"phase", "current"}
        How the impulse timing follows a changing frequency (module docstring).
    min_frequency_rad_s : float
        Lowest frequency the filter accepts [rad/s]; sizes the history in ``"current"`` mode.
    """

    dt_s: float
    max_rate: float
    kind: str = "zvd"
    damping_ratio: float = 0.0
    retune: RetuneMode = "phase"
    min_frequency_rad_s: float = 0.2

    def __post_init__(self) -> None:
        for name in ("dt_s", "max_rate", "min_frequency_rad_s"):
            value = getattr(self, name)
            if (
                not isinstance(value, numbers.Real)
                or isinstance(value, bool)
                or not math.isfinite(value)
                or value <= 0.0
            ):
                raise ValueError(f"FilterParams.{name} must be finite and > 0, got {value!r}")
        spec = get_spec(self.kind)  # ValueError names the valid kinds
        validate_damping(self.damping_ratio, spec.max_damping_ratio, "FilterParams.damping_ratio")
        if self.retune not in RETUNE_MODES:
            raise ValueError(
                f"FilterParams.retune must be one of {RETUNE_MODES}, got {self.retune!r}"
            )


@dataclass(frozen=True)
class ShapedSample:
    """One output of :meth:`ShapingFilter.update`.

    ``value`` is the shaped demand at this step [demand units], ``rate`` its slope over
    the coming period [demand units / s] (the acceleration feed-forward for a velocity
    demand), ``limited`` the rate-limiter output at this step [demand units].
    """

    value: float
    rate: float
    limited: float


@dataclass
class _Segment:
    """One shaper and the span of limiter history (node phases/times) whose increments it owns.

    Amplitudes and phases are plain floats: the filter evaluates a few impulses per step,
    where numpy's per-call overhead is most of the cost.
    """

    kind: str
    damping_ratio: float
    amplitudes: tuple[float, ...]
    phases_rad: tuple[float, ...]  # theta_j = omega_n t_j
    start_phase: float
    start_time: float
    start_value: float
    end_phase: float = math.inf
    end_time: float = math.inf
    end_value: float = field(default=math.nan)

    @property
    def max_phase(self) -> float:
        return self.phases_rad[-1]


def _segment(kind: str, damping_ratio: float, phase: float, time: float, value: float) -> _Segment:
    """The segment of shaper ``kind`` owning the increments from the node (phase, time, value)."""
    amplitudes, phases = shaper_phases(kind, damping_ratio)
    return _Segment(
        kind,
        damping_ratio,
        tuple(float(a) for a in amplitudes),
        tuple(float(t) for t in phases),
        phase,
        time,
        value,
    )


def _interp(x: float, xs: list[float], ys: list[float], lo: int, hi: int) -> float:
    """``numpy.interp(x, xs[lo:hi], ys[lo:hi])`` for one finite ``x``, the same arithmetic.

    numpy's own steps: the node ``j`` with ``xs[j] <= x < xs[j + 1]`` (ends held), the node
    value on a node, else ``slope * (x - xs[j]) + ys[j]``, retried from the right node if
    that is NaN (kept, so the result is numpy's to the bit).
    """
    j = bisect.bisect_right(xs, x, lo, hi) - 1
    if j < lo:
        return ys[lo]
    if j >= hi - 1:
        return ys[hi - 1]
    x0 = xs[j]
    if x0 == x:
        return ys[j]
    y0, y1 = ys[j], ys[j + 1]
    slope = (y1 - y0) / (xs[j + 1] - x0)
    result = slope * (x - x0) + y0
    if result != result:
        result = slope * (x - xs[j + 1]) + y1
        if result != result and y0 == y1:
            result = y0
    return result


class ShapingFilter:
    """Causal rate limiter + input shaper for one axis, retuned live (module docstring).

    Parameters
    ----------
    params : FilterParams
        Period, rate limit, shaper kind, damping and retune mode.
    natural_frequency_rad_s : float
        Initial sway frequency [rad/s] (e.g. :func:`crane_shaper.design.design_frequency`).
    initial_value : float
        Initial demand (history before t = 0 holds this value).
    """

    def __init__(
        self, params: FilterParams, natural_frequency_rad_s: float, initial_value: float = 0.0
    ) -> None:
        self._params = params
        self._floor_params: FilterParams | None = None  # the params _floor was taken from
        self._floor = 0.0
        self._omega = self._check_frequency(natural_frequency_rad_s)
        self.reset(initial_value)

    # ------------------------------------------------------------------ state / setup
    def reset(self, value: float = 0.0) -> None:
        """Forget the history; hold ``value`` (output, limiter and history) from now on."""
        v = self._check_demand(value, "value")
        # The history: node phases, times and limiter values, as plain lists (one node per
        # step, read by bisection); nodes before _start are dead and dropped now and then.
        self._phase = [0.0]
        self._time = [0.0]
        self._value = [v]
        self._start = 0
        self._steps = 0
        self._base = v
        self._output = v
        self._segments = [
            _segment(get_spec(self._params.kind).name, self._params.damping_ratio, 0.0, 0.0, v)
        ]

    @property
    def params(self) -> FilterParams:
        return self._params

    @property
    def kind(self) -> str:
        """Kind of the shaper applied to new input."""
        return self._segments[-1].kind

    @property
    def damping_ratio(self) -> float:
        return self._segments[-1].damping_ratio

    @property
    def natural_frequency_rad_s(self) -> float:
        """Frequency used for the period in progress [rad/s]."""
        return self._omega

    @property
    def value(self) -> float:
        """Shaped output at the current step (what the next update returns as ``value``)."""
        return self._output

    @property
    def limited(self) -> float:
        """Rate-limiter output at the latest node."""
        return self._value[-1]

    @property
    def active_shapers(self) -> int:
        """Number of shapers still contributing (2 right after a kind change)."""
        return len(self._segments)

    @property
    def history_length(self) -> int:
        """Number of history nodes held."""
        return len(self._value) - self._start

    def set_shaper(self, kind: str, damping_ratio: float | None = None) -> None:
        """Change the shaper for input from now on, without a jump (module docstring)."""
        spec = get_spec(kind)
        zeta = self.damping_ratio if damping_ratio is None else damping_ratio
        zeta = validate_damping(zeta, spec.max_damping_ratio)
        if self._omega < spec.min_frequency_rad_s:
            raise ValueError(
                f"shaper {spec.name!r} needs a frequency >= "
                f"{spec.min_frequency_rad_s:g} rad/s, the filter is at "
                f"{self._omega:g} rad/s"
            )
        current = self._segments[-1]
        if spec.name == current.kind and zeta == current.damping_ratio:
            return
        phase, time, value = self._phase[-1], self._time[-1], self._value[-1]
        current.end_phase, current.end_time, current.end_value = phase, time, value
        self._segments.append(_segment(spec.name, zeta, phase, time, value))
        self._params = FilterParams(
            self._params.dt_s,
            self._params.max_rate,
            spec.name,
            zeta,
            self._params.retune,
            self._params.min_frequency_rad_s,
        )

    # ------------------------------------------------------------------ the step
    def update(self, demand: float, natural_frequency_rad_s: float | None = None) -> ShapedSample:
        """Take the demand of this control period; return the shaped sample.

        Parameters
        ----------
        demand : float
            Demand for this period [demand units], finite.
        natural_frequency_rad_s : float, optional
            Current sway frequency [rad/s] (retune); ``None`` keeps the last one.
        """
        d = self._check_demand(demand, "demand")
        if natural_frequency_rad_s is not None:
            self._omega = self._check_frequency(natural_frequency_rad_s)
        dt = self._params.dt_s
        step = self._params.max_rate * dt
        r = self._value[-1]
        r_next = r + min(max(d - r, -step), step)
        self._steps += 1
        phase_next = self._phase[-1] + self._omega * dt
        time_next = self._steps * dt
        self._append(phase_next, time_next, r_next)
        y_next = self._evaluate(phase_next, time_next)
        sample = ShapedSample(self._output, (y_next - self._output) / dt, r)
        self._output = y_next
        self._prune(phase_next, time_next)
        return sample

    # ------------------------------------------------------------------ internals
    def _evaluate(self, phase: float, time: float) -> float:
        """y at the latest node: base + sum of each segment's share (module docstring).

        Plain floats in numpy's order of operations: each target clipped to the segment's
        span, interpolated as numpy.interp does (:func:`_interp`), and the weighted sum
        accumulated from 0.0 in impulse order, as numpy.dot sums a few elements.
        """
        values = self._value
        lo, hi = self._start, len(values)
        total = self._base
        phase_mode = self._params.retune == "phase"
        axis = self._phase if phase_mode else self._time
        for seg in self._segments:
            acc = 0.0
            if phase_mode:
                first, last = seg.start_phase, seg.end_phase
                for a, theta in zip(seg.amplitudes, seg.phases_rad, strict=True):
                    x = min(max(phase - theta, first), last)
                    acc += a * _interp(x, axis, values, lo, hi)
            else:
                first, last = seg.start_time, seg.end_time
                omega = self._omega
                for a, theta in zip(seg.amplitudes, seg.phases_rad, strict=True):
                    x = min(max(time - theta / omega, first), last)
                    acc += a * _interp(x, axis, values, lo, hi)
            total += acc
            total -= seg.start_value
        return total

    def _prune(self, phase: float, time: float) -> None:
        """Fold finished shapers into the base and drop history no impulse can reach."""
        phase_mode = self._params.retune == "phase"
        # In "current" mode a later, lower frequency stretches the delays: keep enough.
        reach_omega = self._params.min_frequency_rad_s
        while len(self._segments) > 1:
            seg = self._segments[0]
            done = (
                phase - seg.max_phase >= seg.end_phase
                if phase_mode
                else time - seg.max_phase / reach_omega >= seg.end_time
            )
            if not done:
                break
            self._base += seg.end_value - seg.start_value
            self._segments.pop(0)
        # Every clipped target lies at or after the horizon (the latest node minus the
        # longest delay); keep the last node before it for the interpolation.
        segments = self._segments
        if len(segments) == 1:  # the usual case, without a generator a step
            longest = segments[0].phases_rad[-1]
        else:
            longest = max(s.max_phase for s in segments)
        if phase_mode:
            horizon = phase - longest
            axis = self._phase
        else:
            horizon = time - longest / reach_omega
            axis = self._time
        idx = bisect.bisect_right(axis, horizon, self._start, len(axis)) - 1 - self._start
        if idx > 0:
            self._start += idx

    def _append(self, phase: float, time: float, value: float) -> None:
        start = self._start
        if start >= 1024 and 2 * start >= len(self._value):
            # drop the dead nodes once they are most of the lists (amortized O(1) a step)
            del self._phase[:start], self._time[:start], self._value[:start]
            self._start = 0
        self._phase.append(phase)
        self._time.append(time)
        self._value.append(value)

    def _check_frequency(self, omega: float) -> float:
        params = self._params
        if params is not self._floor_params:  # the floor of the kind, looked up once
            spec = get_spec(params.kind)
            self._floor = max(params.min_frequency_rad_s, spec.min_frequency_rad_s)
            self._floor_params = params
        return validate_frequency(omega, "natural_frequency_rad_s", minimum=self._floor)

    @staticmethod
    def _check_demand(value: float, name: str) -> float:
        try:
            v = float(value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a number, got {value!r}") from exc
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
        return v


# ---------------------------------------------------------------------- offline reference
def rate_limit(
    demand: npt.ArrayLike, dt_s: float, max_rate: float, initial_value: float = 0.0
) -> npt.NDArray[np.float64]:
    """Limiter nodes ``r_0..r_N`` for demands ``d_0..d_{N-1}`` (``r_{k+1}`` from ``d_k``)."""
    d = np.asarray(demand, dtype=float)
    r = np.empty(d.size + 1)
    r[0] = initial_value
    step = max_rate * dt_s
    for k, dk in enumerate(d):
        r[k + 1] = r[k] + min(max(dk - r[k], -step), step)
    return r


def shape_offline(
    demand: npt.ArrayLike,
    dt_s: float,
    max_rate: float,
    amplitudes: npt.ArrayLike,
    times_s: npt.ArrayLike,
    initial_value: float = 0.0,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Offline (whole-signal) equivalent of :class:`ShapingFilter` at a fixed frequency.

    Returns ``(values, rates)`` sample by sample as ``update`` would: ``values[k] = y(t_k)``
    with :math:`y(t) = \\sum_j A_j r(t - t_j)`, ``r`` linearly interpolated between nodes
    and held at ``initial_value`` before t = 0; ``rates[k] = (y_{k+1} - y_k)/dt``.
    """
    r = rate_limit(demand, dt_s, max_rate, initial_value)
    t_nodes = np.arange(r.size) * dt_s
    a = np.asarray(amplitudes, dtype=float)
    tau = np.asarray(times_s, dtype=float)
    y = np.zeros(r.size)
    for aj, tj in zip(a, tau, strict=True):
        y += aj * np.interp(t_nodes - tj, t_nodes, r)
    return y[:-1], np.diff(y) / dt_s
