"""Closed-loop sway and load-position control of one horizontal axis (pure numpy/scipy).

The loop sits between the reference (a velocity ``v_ref`` and acceleration ``a_ref`` of the
suspension point, from the shaper or the planner) and the drive's speed loop. It keeps the
feed-forward and corrects only what the reference did not plan: wind, an initial sway, a
wrong rope length or mass, the drive's own tracking error.

The sway the reference implies
    :math:`\\theta_r` is the pendulum (:mod:`crane_drive.pendulum`) driven by ``a_ref`` with
    the measured rope: the sway the planner planned, or the shaped joystick predicts. It is
    zero at the end of every sway-free reference, so the loop does nothing to an undisturbed
    move. It is driven by the reference's speed change over each step (held), which carries
    the exact impulse of the step whatever the shape of the acceleration within it. ``x_r``
    is the integral of ``v_ref``. Once the reference holds still it implies no sway at all:
    what is left of its pendulum (a mistuned shaper's residual, say) fades away
    (``hold_decay_s``), so the loop takes it out.

The deviation (linear, rope length :math:`L`, :math:`g`, :math:`\\omega^2 = g/L`)
    With :math:`\\hat\\theta, \\hat{\\dot\\theta}, \\hat w` from the
    :class:`~crane_drive.sway_estimator.SwayEstimator`, the sway deviation measured from the
    lean that the disturbance holds (:math:`\\hat w/g`: a steady wind is not sway) is
    :math:`\\varphi = \\hat\\theta - \\theta_r - \\hat w/g`, and the load's position error
    :math:`p = (x - x_r) + L(\\sin\\hat\\theta - \\sin\\theta_r)`. With the correction
    :math:`u` of the suspension point's acceleration,

    .. math::

        \\ddot\\varphi = -\\omega^2\\varphi - u/L,\\qquad \\ddot p = -g\\varphi,
        \\qquad \\delta\\ddot x = u.

Two laws (state feedback, LQR gains computed on a grid of rope lengths and interpolated in
:math:`\\log L`, so the gains follow the hoist):

``damping`` (the operator's mode)
    state :math:`(\\delta x, \\delta\\dot x, \\varphi, \\dot\\varphi)`, :math:`\\delta x = x - x_r`:
    the operator keeps the speed, the sway is damped, and once the reference stops the
    trolley comes back to where the reference stopped.
``positioning`` (a move's mode)
    state :math:`(\\int p, p, \\dot p, \\varphi, \\dot\\varphi)`: the *load* is put where the
    reference puts it. A move is planned sway-free for the model, and bending it toward a
    wrong model (a rope reported 10 % off) did more harm than good (measured: 1.5e-3 against
    2.5e-4 rad at the end), so during a move the law is weighted by ``move_weight`` (0 by
    default) and comes back in over ``hold_blend_time_s`` once the reference holds still.
    In a steady wind the trolley stands :math:`L w/g` upwind, and the integral (while the
    reference holds still) takes out what the disturbance estimate misses.

The correction is limited so that :math:`|a_{ref} + u|` stays within the axis's acceleration
limit and its rate within ``jerk_max_m_s3``, and :math:`|v_{ref} + \\delta v|` within the
speed limit; every limited step is counted. The correction's speed :math:`\\delta v = \\int u`
and ``u`` go to the speed loop with the reference.

Fading. The loop's weight :math:`\\beta \\in [0, 1]` ramps to 1 over ``fade_time_s`` once the
estimator has been healthy for ``recover_time_s``, and back to 0 when it is not (sensor lost,
outliers, stuck): :math:`u = \\beta u_{LQR} - (1 - \\beta)\\,\\delta v / T_b`, so without the
sensor the correction's speed bleeds away smoothly and the open-loop path goes on.

Feed-forward. The horizontal rope pull per unit load mass (:func:`~crane_drive.pendulum.rope_pull`)
of the reference sway, blended with that of the estimated sway by :math:`\\beta`, is what the
drive's speed loop adds to its :math:`M_{axis} a` feed-forward.
"""

from __future__ import annotations

import bisect
import enum
import functools
import math
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import numpy.typing as npt

from crane_drive.pendulum import pendulum_step, rope_pull
from crane_drive.sway_estimator import (
    EstimatorHealth,
    EstimatorParams,
    MeasurementStatus,
    SwayEstimator,
)

__all__ = [
    "AxisCommand",
    "ControlGains",
    "SwayAxisLoop",
    "SwayControlMode",
    "SwayControlParams",
]


class SwayControlMode(enum.StrEnum):
    """``sway_control.mode``."""

    OFF = "off"  #: open loop: only the reference sway's feed-forward
    DAMPING = "damping"  #: damp the sway, bring the trolley back to the reference
    POSITIONING = "positioning"  #: put the load where the reference puts it


@dataclass(frozen=True)
class ControlGains:
    """LQR weights as the largest acceptable deviations (Bryson's rule), SI units.

    The sway deviation is weighted as the load's displacement from under the suspension
    point, :math:`L\\varphi` [m], so one set of weights fits every rope length.
    """

    #: damping: trolley offset from the reference [m], its speed [m/s], the load's
    #: displacement relative to the suspension point [m] and its speed [m/s], the correction
    #: [m/s^2] (tuned on the off-centre pickup: 0.05 rad at 10 m out within 5 s)
    trolley_offset_m: float = 0.5
    trolley_speed_m_s: float = 0.5
    damping_sway_offset_m: float = 0.045
    damping_sway_speed_m_s: float = 0.1
    damping_correction_m_s2: float = 0.4
    #: positioning: the load's displacement relative to the suspension point and its speed
    #: (tuned on the gusty hold at 10-30 m)
    sway_offset_m: float = 0.045
    sway_speed_m_s: float = 0.056
    #: positioning: load position error [m], its speed [m/s], its integral [m s]
    load_offset_m: float = 0.11
    load_speed_m_s: float = 0.15
    load_integral_m_s: float = 0.62
    #: positioning: the correction's acceleration [m/s^2]
    correction_m_s2: float = 0.2


@dataclass(frozen=True)
class SwayControlParams:
    """Everything one axis's loop needs (SI units)."""

    gravity_m_s2: float = 9.81
    accel_max_m_s2: float = 0.3  #: |a_ref + u| limit: the axis's acceleration limit
    speed_max_m_s: float = 2.0  #: |v_ref + dv| limit
    jerk_max_m_s3: float = 3.0  #: |du/dt| limit of the correction
    fade_time_s: float = 1.0  #: beta ramps 0 -> 1 (or back) in this time
    recover_time_s: float = 0.5  #: healthy this long before fading back in
    bleed_time_s: float = 2.0  #: T_b: the correction's speed decays so while faded out
    #: the positioning law's weight while the reference moves: a move is planned sway-free
    #: for the model, and correcting its sway toward a wrong model (a rope length 10 % off)
    #: hurts more than it helps; at rest the law is fully in (blended over hold_blend_time_s)
    move_weight: float = 0.0
    hold_blend_time_s: float = 1.0
    #: at rest the reference's own sway fades with this time constant [s]
    hold_decay_s: float = 1.0
    gains: ControlGains = field(default_factory=ControlGains)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    rope_grid_m: tuple[float, float, int] = (1.0, 100.0, 41)  #: gain schedule: min, max, points

    def __post_init__(self) -> None:
        for name in (
            "gravity_m_s2",
            "accel_max_m_s2",
            "speed_max_m_s",
            "jerk_max_m_s3",
            "fade_time_s",
            "bleed_time_s",
            "hold_blend_time_s",
            "hold_decay_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}={value!r} must be finite and > 0")
        if not (math.isfinite(self.move_weight) and 0.0 <= self.move_weight <= 1.0):
            raise ValueError(f"move_weight={self.move_weight!r} must be in [0, 1]")
        if not (math.isfinite(self.recover_time_s) and self.recover_time_s >= 0.0):
            raise ValueError(f"recover_time_s={self.recover_time_s!r} must be >= 0")
        for name, value in vars(self.gains).items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"gains.{name}={value!r} must be finite and > 0")


def _lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """Continuous LQR gain :math:`K = R^{-1} B^T P` of :math:`\\dot z = Az + Bu`."""
    # Imported here: scipy.linalg takes 0.5 s to import and bringup loads this module only
    # for the drive's parameter specs. GainSchedule designs every gain when it is made
    # (with the bridge), so a running drive never waits for this import.
    from scipy.linalg import solve_continuous_are

    p: npt.NDArray[np.float64] = solve_continuous_are(a, b, q, np.array([[r]]))
    return (b.T @ p / r).ravel()


def damping_gains(rope_m: float, g: float, w: ControlGains) -> np.ndarray:
    """LQR gain of the damping law.

    State :math:`(\\delta x, \\delta\\dot x, \\varphi, \\dot\\varphi)`, input :math:`u`.

    Examples
    --------
    The closed loop is stable (every eigenvalue in the left half plane):

    >>> k = damping_gains(10.0, 9.81, ControlGains())
    >>> a = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, -0.981, 0]])
    >>> b = np.array([0, 1, 0, -0.1])
    >>> bool(np.all(np.linalg.eigvals(a - np.outer(b, k)).real < 0))
    True
    """
    el = rope_m
    a = np.array(
        [[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -g / el, 0.0]]
    )
    b = np.array([[0.0], [1.0], [0.0], [-1.0 / el]])
    q = np.diag(
        [
            1.0 / w.trolley_offset_m**2,
            1.0 / w.trolley_speed_m_s**2,
            (el / w.damping_sway_offset_m) ** 2,
            (el / w.damping_sway_speed_m_s) ** 2,
        ]
    )
    return _lqr(a, b, q, 1.0 / w.damping_correction_m_s2**2)


def positioning_gains(rope_m: float, g: float, w: ControlGains) -> np.ndarray:
    """LQR gain of the positioning law.

    State :math:`(\\int p, p, \\dot p, \\varphi, \\dot\\varphi)`, input :math:`u`.
    """
    el = rope_m
    a = np.zeros((5, 5))
    a[0, 1] = 1.0  # d/dt int p = p
    a[1, 2] = 1.0  # d/dt p = p'
    a[2, 3] = -g  # p'' = -g phi
    a[3, 4] = 1.0
    a[4, 3] = -g / el  # phi'' = -omega^2 phi - u / L
    b = np.array([[0.0], [0.0], [0.0], [0.0], [-1.0 / el]])
    q = np.diag(
        [
            1.0 / w.load_integral_m_s**2,
            1.0 / w.load_offset_m**2,
            1.0 / w.load_speed_m_s**2,
            (el / w.sway_offset_m) ** 2,
            (el / w.sway_speed_m_s) ** 2,
        ]
    )
    return _lqr(a, b, q, 1.0 / w.correction_m_s2**2)


_Table = tuple[tuple[float, ...], ...]


@functools.lru_cache(maxsize=16)
def _gain_tables(
    rope_grid_m: tuple[float, float, int], g: float, w: ControlGains
) -> tuple[tuple[float, ...], Mapping[SwayControlMode, _Table]]:
    """The log rope grid and both laws' gains on it, designed once per grid, g and weights.

    Each table is 41 LQR solves (about 0.15 s for both laws); every loop of a process with
    the same design shares them (both axes of a bridge, every bridge a campaign or a test
    makes). Tuples in a mapping proxy: the shared tables are read only.
    """
    lo, hi, n = rope_grid_m
    log_ropes = np.log(np.geomspace(lo, hi, int(n)))
    ropes = np.exp(log_ropes)
    # plain floats: one interpolation per step is cheaper without numpy's call overhead
    tables = {
        SwayControlMode.DAMPING: tuple(tuple(damping_gains(el, g, w).tolist()) for el in ropes),
        SwayControlMode.POSITIONING: tuple(
            tuple(positioning_gains(el, g, w).tolist()) for el in ropes
        ),
    }
    return tuple(float(v) for v in log_ropes), types.MappingProxyType(tables)


class GainSchedule:
    """Both laws' gains on a log-spaced grid of rope lengths, interpolated in log L."""

    def __init__(self, params: SwayControlParams) -> None:
        grid = params.rope_grid_m
        self._log_ropes, self._tables = _gain_tables(
            (float(grid[0]), float(grid[1]), int(grid[2])), params.gravity_m_s2, params.gains
        )

    def gains(self, mode: SwayControlMode, rope_m: float) -> list[float]:
        """Gains of ``mode``'s law at ``rope_m`` (clamped to the grid)."""
        table = self._tables[
            SwayControlMode.POSITIONING
            if mode is SwayControlMode.POSITIONING
            else SwayControlMode.DAMPING
        ]
        xs = self._log_ropes
        x = math.log(max(rope_m, 1e-3))
        if x <= xs[0]:
            return list(table[0])
        if x >= xs[-1]:
            return list(table[-1])
        i = bisect.bisect_right(xs, x) - 1
        f = (x - xs[i]) / (xs[i + 1] - xs[i])
        return [k0 + f * (k1 - k0) for k0, k1 in zip(table[i], table[i + 1], strict=True)]


@dataclass(frozen=True)
class AxisCommand:
    """What one axis's loop hands the speed loop, and what it reports."""

    velocity_m_s: float  #: v_ref + dv
    acceleration_m_s2: float  #: a_ref + u (the speed loop's feed-forward acceleration)
    rope_pull_m_s2: float  #: horizontal rope pull per unit load mass for the feed-forward
    correction_m_s2: float  #: u
    weight: float  #: beta
    saturated: bool  #: a limit cut the correction this step
    reference_angle_rad: float
    estimated_angle_rad: float
    estimated_rate_rad_s: float
    disturbance_m_s2: float
    load_error_m: float  #: p: the load's position error against the reference's


@dataclass
class LoopCounters:
    saturated_steps: int = 0
    fade_outs: int = 0
    fade_ins: int = 0

    def as_dict(self) -> dict[str, int]:
        return {f"sway_{k}": v for k, v in vars(self).items()}


class SwayAxisLoop:
    """Estimator, reference sway and control law of one horizontal axis (module docstring).

    Call :meth:`step` once per control step, with the newest sway reading (or ``None``).

    Examples
    --------
    A load released at 0.05 rad under a 10 m rope, the trolley an ideal acceleration
    source at rest (reference zero), camera 20 Hz / 50 ms latency: the loop damps the sway.

    >>> from crane_drive.pendulum import pendulum_step
    >>> loop = SwayAxisLoop(SwayControlParams())
    >>> th, om, x, v, dt, el = 0.05, 0.0, 0.0, 0.0, 0.01, 10.0
    >>> u = 0.0
    >>> history = []
    >>> for k in range(1500):
    ...     t = k * dt
    ...     history.append(th)
    ...     reading = None
    ...     if k % 5 == 0 and k >= 5:
    ...         reading = ((k - 5) * dt, history[k - 5], MeasurementStatus.FRESH)
    ...     cmd = loop.step(t, x, v, el, 0.0, 0.0, 0.0, reading, SwayControlMode.DAMPING)
    ...     u = cmd.acceleration_m_s2
    ...     th, om = pendulum_step(th, om, u, u, 0.0, el, 0.0, 9.81, dt)
    ...     x, v = x + v * dt + 0.5 * u * dt * dt, v + u * dt
    >>> abs(th) * el < 0.05 and abs(x) < 0.1
    True
    """

    def __init__(self, params: SwayControlParams | None = None) -> None:
        self.params = params or SwayControlParams()
        self.schedule = GainSchedule(self.params)
        self.estimator = SwayEstimator(self.params.estimator)
        self.counters = LoopCounters()
        self._reset_motion()

    def _reset_motion(self) -> None:
        self._t: float | None = None
        self._v_meas_prev = 0.0
        self._theta_r = 0.0
        self._rate_r = 0.0
        self._v_ref_prev = 0.0
        self._x_r: float | None = None
        self._dv = 0.0  # the correction's speed [m/s]
        self._u = 0.0  # the correction [m/s^2]
        self._integral = 0.0  # int p dt [m s]
        self._beta = 0.0
        self._eta = 1.0  # the positioning law's weight: move_weight while a move runs
        self._healthy_since: float | None = None
        self._mode = SwayControlMode.OFF
        # the last law's gains and the rope they are for: they change only while hoisting
        self._gains_law: SwayControlMode | None = None
        self._gains_rope = math.nan
        self._gains: list[float] = []

    def reset(self) -> None:
        """Forget the motion (after the drive lost its feedback); the estimator starts anew."""
        self.estimator.reset()
        self._reset_motion()

    @property
    def started(self) -> bool:
        """Whether the loop has stepped since it was made or reset."""
        return self._t is not None

    @property
    def weight(self) -> float:
        """The loop's current weight beta [0, 1]."""
        return self._beta

    def health(self) -> EstimatorHealth:
        return self.estimator.health()

    def step(
        self,
        t_s: float,
        position_m: float,
        velocity_m_s: float,
        rope_m: float,
        rope_rate_m_s: float,
        v_ref_m_s: float,
        a_ref_m_s2: float,
        reading: tuple[float, float, MeasurementStatus] | None,
        mode: SwayControlMode,
    ) -> AxisCommand:
        """One control step at ``t_s`` [s].

        Parameters
        ----------
        position_m, velocity_m_s
            Measured suspension point (trolley or gantry) [m, m/s].
        rope_m, rope_rate_m_s
            Measured rope length [m] and rate [m/s, + lengthening].
        v_ref_m_s, a_ref_m_s2
            The reference the drive would follow without the loop.
        reading
            ``(sample_time_s, angle_rad, status)`` of the newest sway reading, or None.
        mode
            Which law (``OFF`` runs only the reference sway for the feed-forward).
        """
        p = self.params
        g = p.gravity_m_s2
        est = self.estimator
        if self._t is None or t_s <= self._t:
            dt = 0.0
            if self._t is None:
                self._x_r = position_m
                self._v_ref_prev = v_ref_m_s
        else:
            dt = t_s - self._t
        if dt > 0.0:
            # the estimator: the suspension point's mean acceleration over the step
            accel = (velocity_m_s - self._v_meas_prev) / dt
            est.predict(t_s, accel, rope_m, rope_rate_m_s)
            # The reference sway: the pendulum under the reference's own speed change over
            # the step (its exact impulse; a sampled acceleration misses short ramps, such as
            # a hand-over offset of a few mm/s, by far)
            rope0 = rope_m - rope_rate_m_s * dt
            a_step = (v_ref_m_s - self._v_ref_prev) / dt
            self._theta_r, self._rate_r = pendulum_step(
                self._theta_r, self._rate_r, a_step, a_step, 0.0, rope0, rope_rate_m_s, g, dt
            )
            self._x_r += 0.5 * (self._v_ref_prev + v_ref_m_s) * dt  # type: ignore[operator]  # set on the first step
        else:
            est.predict(t_s, 0.0, rope_m, rope_rate_m_s)
        if reading is not None:
            est.measure(reading[0], reading[1], reading[2])
        self._t = t_s
        self._v_meas_prev = velocity_m_s
        self._v_ref_prev = v_ref_m_s

        # --- weight: fade in once healthy for recover_time_s, out when not
        healthy = mode is not SwayControlMode.OFF and est.health(t_s) is EstimatorHealth.OK
        if healthy:
            if self._healthy_since is None:
                self._healthy_since = t_s
            target = 1.0 if t_s - self._healthy_since >= p.recover_time_s - 1e-9 else 0.0
        else:
            self._healthy_since = None
            target = 0.0
        beta_before = self._beta
        if dt > 0.0:
            step = dt / p.fade_time_s
            self._beta = min(max(target, self._beta - step), self._beta + step)
        if beta_before > 0.0 and self._beta == 0.0:
            self.counters.fade_outs += 1
        if beta_before < 1.0 and self._beta == 1.0:
            self.counters.fade_ins += 1

        th, om, w = est.angle, est.rate, est.disturbance
        th_r, om_r = self._theta_r, self._rate_r
        phi = th - th_r - w / g
        phi_rate = om - om_r
        dx = position_m - cast(float, self._x_r)  # set on the first step
        p_err = dx + rope_m * (math.sin(th) - math.sin(th_r))
        p_rate = (
            velocity_m_s
            - v_ref_m_s
            + rope_m * (om * math.cos(th) - om_r * math.cos(th_r))
            + rope_rate_m_s * (math.sin(th) - math.sin(th_r))
        )
        if mode is not self._mode:
            self._integral = 0.0
            self._mode = mode
        holding = abs(v_ref_m_s) < 1e-3 and abs(a_ref_m_s2) < 1e-3
        if dt > 0.0:
            # down at once when a move starts, back up smoothly once it holds still
            if holding:
                self._eta = min(1.0, self._eta + dt / p.hold_blend_time_s)
            else:
                self._eta = min(self._eta, p.move_weight)
            if holding:
                # at rest the reference implies no sway: what is left of its pendulum (a
                # mistuned shaper's residual, say) is sway to take out, so it fades away
                decay = math.exp(-dt / p.hold_decay_s)
                self._theta_r *= decay
                self._rate_r *= decay

        # --- the law
        law: SwayControlMode
        z: tuple[float, ...]
        if mode is SwayControlMode.POSITIONING:
            law = mode
            z = (self._integral, p_err, p_rate, phi, phi_rate)
        else:
            law = SwayControlMode.DAMPING
            z = (dx, velocity_m_s - v_ref_m_s, phi, phi_rate)
        if law is not self._gains_law or rope_m != self._gains_rope:
            self._gains = self.schedule.gains(law, rope_m)
            self._gains_law, self._gains_rope = law, rope_m
        k = self._gains
        u_law = -math.fsum(ki * zi for ki, zi in zip(k, z, strict=True))
        weight = self._beta * (self._eta if mode is SwayControlMode.POSITIONING else 1.0)
        # what the law does not command, the correction's speed bleeds away
        u = weight * u_law - (1.0 - weight) * self._dv / p.bleed_time_s
        # --- limits: the total acceleration, the correction's rate, the total speed
        saturated = False
        u_limited = u
        if dt > 0.0:  # the correction's rate, then the total acceleration (that one wins)
            du = p.jerk_max_m_s3 * dt
            u_limited = min(max(u_limited, self._u - du), self._u + du)
        # the correction never takes the total past the limit, and never fights a reference
        # that is past it already (its window always holds 0)
        lo = min(0.0, -p.accel_max_m_s2 - a_ref_m_s2)
        hi = max(0.0, p.accel_max_m_s2 - a_ref_m_s2)
        u_limited = min(max(u_limited, lo), hi)
        if abs(u_limited - u) > 1e-12:
            saturated = self._beta > 0.0
        u = u_limited
        dv = self._dv + u * dt
        v_total = v_ref_m_s + dv
        if abs(v_total) > p.speed_max_m_s and abs(v_total) > abs(v_ref_m_s):
            dv = math.copysign(max(p.speed_max_m_s, abs(v_ref_m_s)), v_total) - v_ref_m_s
            saturated = self._beta > 0.0
        if saturated:
            self.counters.saturated_steps += 1
        elif mode is SwayControlMode.POSITIONING and self._beta > 0.0 and holding:
            # conditional integration, and only while the reference holds still: during a
            # move the errors are transients the integral would carry past the move's end
            self._integral += p_err * dt
        self._u, self._dv = u, dv

        pull_r = rope_pull(th_r, om_r, a_ref_m_s2, 0.0, rope_m, g)
        pull_e = rope_pull(th, om, a_ref_m_s2 + u, w, rope_m, g)
        pull = (1.0 - self._beta) * pull_r + self._beta * pull_e
        return AxisCommand(
            velocity_m_s=v_ref_m_s + dv,
            acceleration_m_s2=a_ref_m_s2 + u,
            rope_pull_m_s2=pull,
            correction_m_s2=u,
            weight=self._beta,
            saturated=saturated,
            reference_angle_rad=th_r,
            estimated_angle_rad=th,
            estimated_rate_rad_s=om,
            disturbance_m_s2=w,
            load_error_m=p_err,
        )
