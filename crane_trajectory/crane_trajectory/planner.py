r"""Whole sway-free moves: the Ruckig-style API over the paper 001 laws.

Usage::

    inp = MoveInput(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    result, traj = Planner().calculate(inp)
    if result is Result.Finished:            # a plan exists (Ruckig: "calculation done")
        s = traj.at_time(3.2)                 # s.trolley.velocity, s.trolley.angle, ...

Infeasible inputs give an error :class:`Result` with ``calculate(inp).reason``; the planner
never raises from inside (a malformed :class:`MoveInput` raises ``ValueError`` when it is
built). :class:`OnlineTrajectory` runs the same plan cycle by cycle (``update()`` each control
period) and re-plans on a new target or a stop.

What a sample holds (:class:`Sample`, contract signs of docs/design.md §4): per axis the
suspension point's position, velocity, acceleration and jerk, the predicted sway angle and
rate, and the drive force of the nominal plant (the force the drive will see; friction and
wind are not in it); the rope length, rate and acceleration. A speed-controlled drive takes
velocity with acceleration as feed-forward; a winch with a first-order lag ``tau`` follows
the planned rope exactly when commanded ``rope_rate + tau * rope_accel`` (keep the
:class:`HoistLimits` a little inside the winch's own so that command is never clipped).

How a move is planned
---------------------
1. Hoist: a jerk-limited, time-optimal rope profile :math:`\ell(t)` to the target length
   (:func:`~crane_trajectory.profiles.plan_hoist`), starting at t = 0.
2. Each travel axis (trolley x with :math:`m_1 = M`; gantry y with
   :math:`m_1 = M + M_g`) is at most two speed changes around a cruise
   (:mod:`crane_trajectory.profiles`). The laws are designed for the *longest rope* of the
   move and, for the hold, for the largest rope acceleration (:math:`-m_2\ddot\ell\varphi`
   in the force), so one design covers the whole hoist. Short moves never cruise.
3. Two axes are either each at their own limits or *synchronized*: the faster one's
   cruise speed is lowered until both arrive together.
4. Exactness: the suspension-point accelerations are the nonlinear inverse of the planned
   angles (:mod:`crane_trajectory.exact`, including the hoist and the coupling of the two
   sway planes), integrated exactly. A few fixed-point sweeps adjust the designed speed
   changes (hold or peak) so every change ends exactly at its speed, and the cruise time
   (or, with no cruise, the peak speed) so the axis stops exactly on the target.
5. The drive forces of the plan are checked against :math:`F_{max}` (sign constant in each
   change), :math:`F'_{max}`, :math:`a_{max}` and :math:`j_{max}`; a violation by the
   nonlinear or hoist terms tightens the design (inflates the shape :math:`\lambda` for the
   transitions, lowers the hold angle, lowers the rate) and re-plans. The first design
   already carries margins of a few :math:`\varphi^2` (and a bound of the hoist terms), so a
   second round is rare.

Lower bounds in :meth:`Trajectory.report`: per change the impulse bound and the sway-free
bound of :mod:`crane_trajectory.laws`; per move the rigid-load time-optimal move under the
same speed, force and acceleration limits, and the same accelerate-cruise-brake move built
from sway-free-bound changes (a reference, not a proof: the true time-optimal sway-free
move may be structured differently).

Robust option (``robust="zv"`` / ``"zvd"``): every designed angle law is convolved with a
ZV (ZVD) impulse pair (triple) tuned to the half period :math:`\pi\sqrt{L/g}` of the pendulum
under a speed-controlled suspension point, at the rope length at the start of the change.
The angle still returns exactly to zero for the design rope, the force stays a convex
combination (limits and sign kept), the speed change is unchanged, and the residual for a
wrong rope length gains a factor :math:`|\cos(\pi\omega/(2\omega_d))|` (ZV). Each change
lasts one half period :math:`\tau` longer (ZVD: :math:`2\tau`) but also covers
:math:`\tau(v_a+v_b)/2` more, so a move with a cruise costs :math:`\tau` in all (ZVD
:math:`2\tau`).
"""

from __future__ import annotations

import bisect
import dataclasses
import enum
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from crane_trajectory import exact
from crane_trajectory.laws import (
    LAWS,
    Channel,
    SpeedChangeDesign,
    SpeedChangeDesigner,
    acceleration_channel,
    force_channel,
    short_curves,
    sway_free_bound,
)
from crane_trajectory.profiles import HoistProfile, choose_cruise, plan_hoist, stretch_cruise

__all__ = [
    "AxisLimits",
    "AxisSample",
    "AxisState",
    "Calculation",
    "CraneMasses",
    "HoistLimits",
    "MoveInput",
    "OnlineTrajectory",
    "Planner",
    "Result",
    "Sample",
    "SpeedChange",
    "Trajectory",
]

ROBUST = ("none", "zv", "zvd")
# sample points of _Axis.hoist_guess, as fractions of a change
_GUESS_SAMPLES = np.linspace(0.0, 1.0, 33)
_INF = math.inf


# ----------------------------------------------------------------------------- inputs


def _finite(owner: str, name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{owner}.{name}={value!r} must be a finite number")


def _positive(owner: str, name: str, value: Any, allow_inf: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
        raise ValueError(f"{owner}.{name}={value!r} must be a number > 0")
    if value <= 0.0 or (value == _INF and not allow_inf):
        rng = "(0, inf]" if allow_inf else "(0, inf)"
        raise ValueError(f"{owner}.{name}={value!r} is outside the allowed range {rng}")


@dataclass(frozen=True)
class CraneMasses:
    """Masses [kg] and gravity [m/s^2] (paper 000 Table 1 defaults).

    The trolley axis moves :math:`m_1 = ` ``trolley_mass``; the gantry axis moves
    :math:`m_1 = ` ``trolley_mass + gantry_mass``; the load is :math:`m_2 = ` ``payload_mass``.
    """

    trolley_mass: float = 25_000.0
    gantry_mass: float = 150_000.0
    payload_mass: float = 30_000.0
    gravity: float = 9.81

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
    none); positions [m] bound the suspension point along the path.
    """

    max_velocity: float = 2.0
    max_force: float = 60_000.0
    max_force_rate: float = 200_000.0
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
    """Hoist limits: rope speed [m/s], acceleration [m/s^2], jerk [m/s^3], length [m]."""

    max_rate: float = 2.0
    max_accel: float = 1.0
    max_jerk: float = 2.0
    min_length: float = 2.0
    max_length: float = 50.0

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
        default_factory=lambda: AxisLimits(max_velocity=0.75, max_force=200_000.0)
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
        base = {
            "crane": crane,
            "trolley_limits": trolley,
            "gantry_limits": gantry,
            "hoist_limits": hoist,
        }
        base.update(kwargs)
        return cls(**base)


# ----------------------------------------------------------------------------- results


class Result(enum.Enum):
    """Outcome of :meth:`Planner.calculate` / :meth:`OnlineTrajectory.update` (Ruckig-like)."""

    Working = 0  #: online: the move is running
    Finished = 1  #: a plan exists (calculate) / the move has ended (online)
    ErrorInvalidInput = -100  #: start state not admissible (speed over the limit, ...)
    ErrorStartOutsideLimits = -101  #: start position or rope outside the limits
    ErrorTargetOutsideLimits = -102  #: a target outside the travel or rope limits
    ErrorTrajectoryOutsideLimits = -103  #: the move would leave the travel limits
    ErrorLimitsNotMet = -104  #: no design met the force / rate / acceleration limits
    ErrorNumerical = -110  #: an internal failure (reported, never raised)

    @property
    def is_error(self) -> bool:
        return self.value < 0


class Calculation(tuple):
    """``(result, trajectory)`` pair with the ``reason`` of an error attached.

    Unpacks like Ruckig's return: ``result, traj = planner.calculate(inp)``.
    """

    def __new__(
        cls, result: Result, trajectory: Trajectory | None, reason: str = ""
    ) -> Calculation:
        self = super().__new__(cls, (result, trajectory))
        self._reason = reason
        return self

    @property
    def result(self) -> Result:
        return self[0]

    @property
    def trajectory(self) -> Trajectory | None:
        return self[1]

    @property
    def reason(self) -> str:
        """Why the input is infeasible ('' on success)."""
        return self._reason


# ----------------------------------------------------------------------------- plan pieces


@dataclass(frozen=True)
class SpeedChange:
    """One designed speed change of a travel axis, placed in time.

    The lag angle is :math:`\\varphi(t) = \\sigma\\varphi_p\\sum_i w_i u(t - t_0 - d_i)` with
    the unit rise-hold-fall :math:`u` of ``design`` and robustifying taps ``(w_i, d_i)``.
    """

    start: float  # [s]
    sign: float  # +1 speeds up along +axis, -1 along -axis
    design: SpeedChangeDesign
    taps: tuple[tuple[float, float], ...]
    v_before: float  # [m/s]
    v_after: float  # [m/s]

    def __post_init__(self) -> None:
        # derived once: the planner's sweeps ask for them many times
        duration = self.design.duration + self.taps[-1][1]
        object.__setattr__(self, "_duration", duration)
        object.__setattr__(self, "_end", self.start + duration)

    @property
    def duration(self) -> float:
        return self._duration  # type: ignore[attr-defined]

    @property
    def end(self) -> float:
        return self._end  # type: ignore[attr-defined]

    def phi(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Lag angle [rad] and its first three derivatives at times ``t``."""
        amp = self.sign * self.design.peak
        if len(self.taps) == 1:
            u = self.design.unit(t - self.start)
            return amp * u[0], amp * u[1], amp * u[2], amp * u[3]
        out = [np.zeros_like(t) for _ in range(4)]
        for w, d in self.taps:
            u = self.design.unit(t - self.start - d)
            for k in range(4):
                out[k] += (amp * w) * u[k]
        return out[0], out[1], out[2], out[3]

    def break_list(self) -> list[float]:
        """Absolute times where the law changes piece."""
        unit = self.design.break_list()
        if len(self.taps) == 1:
            return [self.start + x for x in unit]
        return [self.start + d + x for _, d in self.taps for x in unit]


def _taps(kind: str, rope: float, gravity: float) -> tuple[tuple[float, float], ...]:
    if kind == "none":
        return ((1.0, 0.0),)
    half = math.pi * math.sqrt(rope / gravity)  # half period, speed-controlled pendulum
    if kind == "zv":
        return ((0.5, 0.0), (0.5, half))
    return ((0.25, 0.0), (0.5, half), (0.25, 2.0 * half))


# ----------------------------------------------------------------------------- samples


@dataclass(frozen=True)
class AxisSample:
    """One axis at one time: suspension point and predicted sway (contract convention)."""

    position: float  # [m]
    velocity: float  # [m/s]
    acceleration: float  # [m/s^2]
    jerk: float  # [m/s^3]
    angle: float  # contract sway angle [rad] (+ load at +axis of the suspension point)
    angle_rate: float  # [rad/s]
    force: float  # drive force of the nominal plant [N]


@dataclass(frozen=True)
class Sample:
    """The whole plan at one time."""

    time: float
    trolley: AxisSample
    gantry: AxisSample
    rope_length: float  # [m]
    rope_rate: float  # [m/s]
    rope_accel: float  # [m/s^2]


# ----------------------------------------------------------------------------- trajectory


@dataclass(frozen=True)
class AxisPlan:
    """The designed, exact plan of one travel axis."""

    name: str
    start: AxisState
    target: float | None
    changes: tuple[SpeedChange, ...]
    end_time: float
    end_position: float
    m1: float
    limits: AxisLimits


class Trajectory:
    """A planned move (Ruckig's ``Trajectory``): ``duration`` and ``at_time(t)``.

    Also :meth:`sample` (vectorized), :meth:`forces` (what the drives see) and
    :meth:`report` (durations next to their lower bounds).
    """

    def __init__(
        self,
        inp: MoveInput,
        axes: dict[str, AxisPlan],
        hoist: HoistProfile,
        motions: dict[str, exact.PiecewiseMotion],
        iterations: int,
        design_notes: dict[str, Any],
    ) -> None:
        self.input = inp
        self.axes = axes
        self.hoist = hoist
        self._motions = motions
        self.iterations = iterations
        self.design_notes = design_notes
        self.duration = max([hoist.duration] + [a.end_time for a in axes.values()])

    # -- evaluation --------------------------------------------------------------------

    def _angles(self, t: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        phis = []
        for name in ("trolley", "gantry"):
            acc = [np.zeros_like(t) for _ in range(4)]
            for ch in self.axes[name].changes:
                for k, v in enumerate(ch.phi(t)):
                    acc[k] += v
            phis.append(acc)
        # Cardan alpha = -phi_x (contract trolley angle); beta = -phi_y
        a = [-v for v in phis[0]]
        b = [-v for v in phis[1]]
        return a, b

    def sample(self, times: Any) -> dict[str, np.ndarray]:
        """Vectorized samples at ``times`` [s]: a dict of arrays (names as in :class:`Sample`).

        Keys: ``time``, ``{trolley,gantry}_{position,velocity,acceleration,jerk,angle,
        angle_rate,force}``, ``rope_length``, ``rope_rate``, ``rope_accel``.
        """
        t = np.atleast_1d(np.asarray(times, dtype=float))
        tc = np.clip(t, 0.0, self.duration)
        a, b = self._angles(tc)
        rope, rope_rate, rope_acc, _ = self.hoist.evaluate(tc)
        out: dict[str, np.ndarray] = {
            "time": t,
            "rope_length": rope,
            "rope_rate": rope_rate,
            "rope_accel": rope_acc,
        }
        acc = {}
        for name in ("trolley", "gantry"):
            ax = self.axes[name]
            x, v, ac, j = self._motions[name].evaluate(tc)
            done = tc >= ax.end_time
            out[f"{name}_position"] = np.where(done, ax.end_position, x)
            out[f"{name}_velocity"] = np.where(done, 0.0, v)
            out[f"{name}_acceleration"] = np.where(done, 0.0, ac)
            out[f"{name}_jerk"] = np.where(done, 0.0, j)
            acc[name] = out[f"{name}_acceleration"]
        theta_x, rate_x, theta_y, rate_y = _contract_angles(a[0], b[0], a[1], b[1])
        out["trolley_angle"], out["trolley_angle_rate"] = theta_x, rate_x
        out["gantry_angle"], out["gantry_angle_rate"] = theta_y, rate_y
        fx, fy = self.forces(tc)
        # after an axis's last change it is at rest (the harmonic law steps its force to 0
        # exactly at the end; the clipped time would otherwise pick the value just before)
        out["trolley_force"] = np.where(tc >= self.axes["trolley"].end_time, 0.0, fx)
        out["gantry_force"] = np.where(tc >= self.axes["gantry"].end_time, 0.0, fy)
        return out

    def forces(self, times: Any) -> tuple[np.ndarray, np.ndarray]:
        """Drive forces ``(F_x, F_y)`` [N] of the nominal plant along the plan.

        Computed from the analytic angles and the exact suspension-point accelerations
        (the nonlinear inverse, not the fitted polynomials): an independent evaluation.
        """
        t = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.duration)
        a, b = self._angles(t)
        rope, rope_rate, rope_acc, _ = self.hoist.evaluate(t)
        g = self.input.crane.gravity
        xa, ya = exact.suspension_accelerations(
            a[0], a[1], a[2], b[0], b[1], b[2], rope, rope_rate, g
        )
        cr = self.input.crane
        return exact.drive_forces(
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            rope,
            rope_rate,
            rope_acc,
            xa,
            ya,
            cr.trolley_mass,
            cr.gantry_mass,
            cr.payload_mass,
        )

    def at_time(self, t: float) -> Sample:
        """The plan at time ``t`` [s] (clipped to ``[0, duration]``); scalar fast path."""
        t = float(t)
        tc = min(max(t, 0.0), self.duration)
        ang = []
        for name in ("trolley", "gantry"):
            p = [0.0, 0.0, 0.0]
            for ch in self.axes[name].changes:
                if ch.start < tc < ch.end:
                    amp = ch.sign * ch.design.peak
                    for w, d in ch.taps:
                        u = ch.design.unit_at(tc - ch.start - d)
                        for k in range(3):
                            p[k] += amp * w * u[k]
            ang.append([-v for v in p])  # Cardan alpha = -phi_x, beta = -phi_y
        (a0, a1, a2), (b0, b1, b2) = ang
        rope, rope_rate, rope_acc = self.hoist.at(tc)
        cr = self.input.crane
        xa, ya = exact.suspension_accelerations(
            a0, a1, a2, b0, b1, b2, rope, rope_rate, cr.gravity, xp=math
        )
        fx, fy = exact.drive_forces(
            a0,
            a1,
            a2,
            b0,
            b1,
            b2,
            rope,
            rope_rate,
            rope_acc,
            xa,
            ya,
            cr.trolley_mass,
            cr.gantry_mass,
            cr.payload_mass,
            xp=math,
        )
        th_x, w_x, th_y, w_y = _contract_angles(a0, b0, a1, b1, xp=math)
        out = {}
        for name, th, w, f in (("trolley", th_x, w_x, fx), ("gantry", th_y, w_y, fy)):
            ax = self.axes[name]
            if tc >= ax.end_time:
                out[name] = AxisSample(ax.end_position, 0.0, 0.0, 0.0, th, w, f)
            else:
                x, v, a, j = self._motions[name].at(tc)
                out[name] = AxisSample(x, v, a, j, th, w, f)
        return Sample(t, out["trolley"], out["gantry"], rope, rope_rate, rope_acc)

    # -- reporting ---------------------------------------------------------------------

    def report(self) -> dict[str, Any]:
        """Durations next to their lower bounds, per axis and per speed change.

        Per speed change: ``duration``, ``impulse_bound`` :math:`(m_1+m_2)|\\Delta v|/F_{max}`
        (and :math:`|\\Delta v|/a_{max}`, the larger), ``sway_free_bound`` (see
        :func:`~crane_trajectory.laws.sway_free_bound`, at the rope length at the change's
        start). Per axis: ``duration``, ``rigid_bound`` (the fastest move of a rigid load
        under the same speed, force and acceleration limits) and ``sway_free_reference``
        (the same accelerate-cruise-brake structure with every change at its sway-free
        bound).
        """
        cr = self.input.crane
        g = cr.gravity
        out: dict[str, Any] = {
            "duration": self.duration,
            "hoist_duration": self.hoist.duration,
            "iterations": self.iterations,
            "axes": {},
        }
        for name, ax in self.axes.items():
            big_m = ax.m1 + cr.payload_mass
            lim = ax.limits
            changes = []
            for ch in ax.changes:
                dv = abs(ch.v_after - ch.v_before)
                rope = float(self.hoist.evaluate(np.array([ch.start]))[0][0])
                changes.append(
                    {
                        "dv": ch.v_after - ch.v_before,
                        "duration": ch.duration,
                        "impulse_bound": _impulse_time(dv, big_m, lim),
                        "sway_free_bound": _sway_free_time(dv, big_m, ax.m1, rope, g, lim),
                        "peak_angle": ch.design.peak,
                        "hold": ch.design.hold,
                    }
                )
            entry: dict[str, Any] = {"duration": ax.end_time, "changes": changes}
            if ax.target is not None and ax.changes:
                rope = float(np.max(self.hoist.evaluate(np.linspace(0, self.duration, 64))[0]))
                dist = ax.target - ax.start.position

                def rigid(
                    dv: np.ndarray, big_m: float = big_m, lim: AxisLimits = lim
                ) -> np.ndarray:
                    return np.array([_impulse_time(float(v), big_m, lim) for v in dv])

                def swayfree(
                    dv: np.ndarray,
                    big_m: float = big_m,
                    m1: float = ax.m1,
                    rope: float = rope,
                    lim: AxisLimits = lim,
                ) -> np.ndarray:
                    return np.array(
                        [_sway_free_time(float(v), big_m, m1, rope, g, lim) for v in dv]
                    )

                entry["rigid_bound"] = choose_cruise(
                    ax.start.velocity, dist, lim.max_velocity, rigid
                )[2]
                entry["sway_free_reference"] = choose_cruise(
                    ax.start.velocity, dist, lim.max_velocity, swayfree
                )[2]
            out["axes"][name] = entry
        return out


def _impulse_time(dv: float, big_m: float, lim: AxisLimits) -> float:
    t = big_m * dv / lim.max_force
    if math.isfinite(lim.max_acceleration):
        t = max(t, dv / lim.max_acceleration)
    return t


def _sway_free_time(
    dv: float, big_m: float, m1: float, rope: float, g: float, lim: AxisLimits
) -> float:
    if dv == 0.0:
        return 0.0
    t = sway_free_bound(big_m * dv / lim.max_force, math.sqrt(big_m * g / (m1 * rope)))
    if math.isfinite(lim.max_acceleration):
        t = max(t, sway_free_bound(dv / lim.max_acceleration, math.sqrt(g / rope)))
    return t


def _contract_angles(
    alpha: Any, beta: Any, alpha_d: Any, beta_d: Any, xp: Any = np
) -> tuple[Any, ...]:
    """Contract ``(trolley_angle, rate, gantry_angle, rate)`` from Cardan angles.

    :math:`\\theta_y = \\mathrm{atan2}(\\sin\\beta, \\cos\\beta\\cos\\alpha)` (as crane_sim).
    """
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    sb, cb = xp.sin(beta), xp.cos(beta)
    theta_y = np.arctan2(sb, cb * ca) if xp is np else math.atan2(sb, cb * ca)
    tb = sb / cb
    p = tb / ca
    p_rate = beta_d / (cb * cb * ca) + tb * sa * alpha_d / (ca * ca)
    return alpha, alpha_d, theta_y, p_rate / (1.0 + p * p)


# ----------------------------------------------------------------------------- planner


@functools.lru_cache(maxsize=128)
def _designer(
    channels: tuple[Channel, ...], gravity: float, law: str, lam: float, peak: float
) -> SpeedChangeDesigner:
    """Designers are pure functions of their inputs: re-planning the same crane and rope
    (an online re-plan, a new target) reuses the full-peak shape and the duration curve."""
    return SpeedChangeDesigner(channels, gravity, law, lam, peak)


class _Infeasible(Exception):
    def __init__(self, result: Result, reason: str) -> None:
        super().__init__(reason)
        self.result = result
        self.reason = reason


@dataclass
class _Margins:
    """Design tightening used by the verification loop (per axis)."""

    force_scale: float = 1.0  # hold force limit multiplier
    rate_scale: float = 1.0
    accel_scale: float = 1.0
    jerk_scale: float = 1.0
    lam_extra: float = 0.0  # [s^2] added to the shape lambda


class _Axis:
    """Working state of one travel axis during planning."""

    def __init__(
        self,
        name: str,
        start: AxisState,
        target: float | None,
        limits: AxisLimits,
        m1: float,
        inp: MoveInput,
        rope_hi: float,
        rope_rate_hi: float,
        rope_acc_hi: float,
        rope_jerk_hi: float,
    ) -> None:
        self.name = name
        self.start = start
        self.target = target
        self.limits = limits
        self.m1 = m1
        self.inp = inp
        self.rope_hi = rope_hi
        self.rope_rate_hi = rope_rate_hi
        self.rope_acc_hi = rope_acc_hi
        self.rope_jerk_hi = rope_jerk_hi
        self._hoist_primed = False
        self.margins = _Margins()
        self._margins_primed = False
        self.designer: SpeedChangeDesigner | None = None
        self.vel = 0.0  # cruise speed V
        self.cruise = 0.0  # cruise time
        self.cruise_mode = False
        self.kappa = [1.0, 1.0]
        self.taps: list[tuple[tuple[float, float], ...]] = [((1.0, 0.0),), ((1.0, 0.0),)]
        self.changes: tuple[SpeedChange, ...] = ()
        self._kidx: list[int] = []
        self._cache: dict[tuple[int, float], SpeedChangeDesign] = {}
        self.moving = not (target is None and start.velocity == 0.0) and not (
            target is not None and abs(target - start.position) < 1e-12 and start.velocity == 0.0
        )

    # -- design ------------------------------------------------------------------------

    def setup(self) -> None:
        cr = self.inp.crane
        g = cr.gravity
        m2 = cr.payload_mass
        lim = self.limits
        mg = self.margins
        fch = force_channel(
            self.m1,
            m2,
            self.rope_hi,
            g,
            lim.max_force * mg.force_scale,
            lim.max_force_rate * mg.rate_scale,
        )
        chans: list[Channel] = [fch]
        # hold: (m1+m2) g tan(phi) - m2 l_ddot sin(phi) <= F  <=  tan(phi)(Mg + m2 a_l) <= F
        peak = math.atan(fch.peak / (fch.gain + m2 * self.rope_acc_hi))
        if math.isfinite(lim.max_acceleration):
            ach = acceleration_channel(
                self.rope_hi, g, lim.max_acceleration * mg.accel_scale, lim.max_jerk * mg.jerk_scale
            )
            chans.append(ach)
            peak = min(peak, math.atan(ach.peak / g))
        lam = max(c.lam for c in chans) + mg.lam_extra
        if not self._margins_primed:
            # The nonlinear terms raise the force rate by up to ~2 phi^2 (phi <= 0.1 rad):
            # start with that margin so the verification rarely needs a second round.
            # The force touches 0 and F_max inside each transition by design; the same terms
            # move those touch points by a few phi^2: inflate the shape lambda by 3 phi^2.
            self._margins_primed = True
            mg.rate_scale = mg.jerk_scale = 1.0 / (1.0 + 3.0 * peak * peak)
            mg.lam_extra = 3.0 * peak * peak * max(c.lam for c in chans)
            return self.setup()
        self.designer = _designer(tuple(chans), g, self.inp.law, lam, peak)
        if not self._hoist_primed and self.rope_rate_hi > 0.0 and self.inp.law == "jerk_limited":
            # Hoisting adds 3 m1 dl phi_dd + (2 m1 - m2) ddl phi_d - m2 dddl phi to the force
            # rate (linearized): bound it on the full-peak shape and start with that margin.
            self._hoist_primed = True
            sh = self.designer.full
            j = peak * sh.jerk
            extra = (
                3.0 * self.m1 * self.rope_rate_hi * j * sh.t11
                + abs(2.0 * self.m1 - m2) * self.rope_acc_hi * j * (sh.t11**2 + sh.t11 * sh.t12)
                + m2 * self.rope_jerk_hi * peak
            )
            mg.rate_scale /= 1.0 + extra / lim.max_force_rate
            return self.setup()
        self._cache = {}
        self._secant: dict[int, tuple[float, float]] = {}  # idx -> (kappa, got / want)
        self.fall_rate: dict[int, float] = {}  # idx -> d(gain)/d(fall delay) [m/s^2]
        if self.kappa == [1.0, 1.0] and peak > 0.0:
            # first guess of the nonlinear gain: the hold accelerates at g tan(phi)
            self.kappa = [peak / math.tan(peak)] * 2

    def duration_fn(self) -> Any:
        """Vectorized speed-change duration [s] of ``|dv|`` (robust taps included)."""
        des = self.designer
        assert des is not None
        extra = self._tap_delay()
        if extra == 0.0:  # designer durations are already 0 at dv == 0
            return des.duration

        def dur(dv: np.ndarray) -> np.ndarray:
            d = des.duration(dv)
            return np.where(np.asarray(dv) == 0.0, 0.0, d + extra)

        return dur

    def duration_at(self, dv: float) -> float:
        """:meth:`duration_fn` at one ``|dv|`` (plain floats, the same value)."""
        if dv == 0.0:
            return 0.0
        assert self.designer is not None
        return self.designer.duration_at(dv) + self._tap_delay()

    def _tap_delay(self) -> float:
        return self._last_tap

    @functools.cached_property
    def _last_tap(self) -> float:
        """Delay of the last robust tap at the longest rope (fixed for the plan)."""
        return _taps(self.inp.robust, self.rope_hi, self.inp.crane.gravity)[-1][1]

    def choose(self) -> float:
        """Pick the cruise speed; returns the planned duration (linear model)."""
        if not self.moving:
            self.vel, self.cruise = 0.0, 0.0
            return 0.0
        v0 = self.start.velocity
        if self.target is None:
            self.vel, self.cruise, self.cruise_mode = 0.0, 0.0, False
            return self.duration_at(abs(v0))
        vel, tc, total = choose_cruise(
            v0,
            self.target - self.start.position,
            self.limits.max_velocity,
            self.duration_fn(),
            dur1=self.duration_at,
        )
        self.vel, self.cruise = vel, tc
        self.cruise_mode = tc > 1e-9
        return total

    def stretch(self, total: float) -> None:
        """Slow the cruise so that the move lasts ``total`` [s] (synchronization)."""
        if self.target is None or not self.moving or self.vel == 0.0:
            return
        vel, tc = stretch_cruise(
            self.start.velocity,
            self.target - self.start.position,
            self.vel,
            self.duration_fn(),
            total,
            dur1=self.duration_at,
        )
        self.vel, self.cruise = vel, tc
        self.cruise_mode = tc > 1e-9

    def targets(self) -> list[float]:
        v0 = self.start.velocity
        return [self.vel - v0, -self.vel]

    def _first_starts(self) -> tuple[float, float]:
        """Start times [s] of the two changes in the linear model (before any sweep)."""
        return 0.0, self.duration_at(abs(self.vel - self.start.velocity)) + self.cruise

    def set_taps(self, hoist: HoistProfile) -> None:
        """Tune the robust taps to the rope at each change's (first-guess) start."""
        if self.inp.robust == "none":
            return
        g = self.inp.crane.gravity
        for k, t0 in enumerate(self._first_starts()):
            rope = float(hoist.evaluate(np.array([t0]))[0][0])
            self.taps[k] = _taps(self.inp.robust, rope, g)

    def hoist_guess(self, rope_nodes: _RopeNodes) -> None:
        r"""Refine the first guess of kappa for a moving rope (before the first sweep).

        By parts (the angle and its rate vanish at both ends of a change), the linear
        model of :mod:`crane_trajectory.exact` gains
        :math:`\int(2\dot\ell\dot\varphi + \ell\ddot\varphi + g\varphi)\,dt
        = \int(g - \ddot\ell)\varphi\,dt` (contract angle): the rope's acceleration
        takes :math:`r = \int\ddot\ell\varphi / (g\int\varphi)` of the gain, and kappa
        becomes :math:`\kappa/(1 - r\kappa)`. ``r`` is summed over 33 samples of the
        first-guess design at the change's planned place (:math:`\ddot\ell` is piecewise
        linear: interpolated exactly); a few percent of ``r`` would do. 35 m -> 20 m during
        travel: ``r = -6.0e-3``; kappa starts 2e-4 off instead of 5.7e-3, and the plan
        takes 3 sweeps instead of 5.
        """
        g = self.inp.crane.gravity
        rope_t, rope_acc = rope_nodes.breaks, rope_nodes.layer[4]
        for k, (dv, t0) in enumerate(zip(self.targets(), self._first_starts(), strict=True)):
            if dv == 0.0 or t0 >= rope_t[-1]:  # no change, or the rope is still by then
                continue
            des = self._design(k, dv)
            taps = self.taps[k]
            tau = _GUESS_SAMPLES * (des.duration + taps[-1][1])
            pieces = des.cubic_pieces
            if pieces is not None:  # the cubic pieces at once: (starts, jerk, r, r', r'')
                tab = np.array(pieces)
            u = np.zeros_like(tau)
            for w, d in taps:
                if pieces is None:  # harmonic law
                    u += w * des.unit(tau - d)[0]
                    continue
                x = np.clip(tau - d, 0.0, des.duration)
                st, jerk, r0, r1, r2 = tab[:, np.searchsorted(tab[0], x, side="right") - 1]
                x -= st
                u += w * (r0 + (r1 + (0.5 * r2 + jerk * x / 6.0) * x) * x)
            r = float(np.interp(t0 + tau, rope_t, rope_acc) @ u) / (g * float(u.sum()))
            self.kappa[k] /= 1.0 - r * self.kappa[k]

    def assemble(self) -> None:
        if not self.moving:
            self.changes, self._kidx = (), []
            return
        v0 = self.start.velocity
        t = 0.0
        out: list[SpeedChange] = []
        self._kidx = []
        vels = [v0, self.vel, 0.0]
        for k, dv in enumerate(self.targets()):
            if not self.moving or dv == 0.0:
                if k == 0:
                    t += self.cruise if self.target is not None else 0.0
                continue
            design = self._design(k, dv)
            ch = SpeedChange(t, 1.0 if dv > 0 else -1.0, design, self.taps[k], vels[k], vels[k + 1])
            out.append(ch)
            self._kidx.append(k)
            t = ch.end
            if k == 0 and self.target is not None:
                t += self.cruise
        self.changes = tuple(out)

    @property
    def end_time(self) -> float:
        return self.changes[-1].end if self.changes else 0.0

    @functools.cached_property
    def rest_motion(self) -> exact.PiecewiseMotion:
        """The motion of this axis when it does not move (made once a plan)."""
        return exact.PiecewiseMotion.constant(self.start.position)

    def angle_layers(self) -> list[tuple[list[float], ...]] | None:
        """The Cardan angle :math:`-\\varphi` of this axis as tables of cubics in absolute
        time, one per robust tap (the layers of successive changes never overlap), for
        :func:`_cubic_taylor`; ``None`` if a change is not piecewise cubic (harmonic law).

        Each layer is the columns ``(start, gain, r, r', r'', jerk)``: from ``start`` on,
        ``gain`` times the unit profile that has the values ``r, r', r''`` there; the
        first entry (from 0) and the one after each change are at rest.
        """
        layers: list[tuple[list[float], ...]] = []
        for ch in self.changes:
            pieces = ch.design.cubic_pieces
            if pieces is None:
                return None
            p_start, p_jerk, p_r0, p_r1, p_r2 = pieces
            amp = -ch.sign * ch.design.peak  # Cardan alpha = -phi
            end = ch.design.duration
            for i, (w, d) in enumerate(ch.taps):
                if i == len(layers):
                    layers.append(([0.0], [0.0], [0.0], [0.0], [0.0], [0.0]))
                st, gain, r0, r1, r2, jerk = layers[i]
                t0 = ch.start + d
                st += [t0 + x for x in p_start]
                st.append(t0 + end)
                gain += [amp * w] * len(p_start)
                gain.append(0.0)
                for col, val in ((r0, p_r0), (r1, p_r1), (r2, p_r2), (jerk, p_jerk)):
                    col += val
                    col.append(0.0)
        return layers

    # -- exact corrections -------------------------------------------------------------

    def correct(self, motion: exact.PiecewiseMotion, tol: float) -> float:
        """Measure the exact plan; unless within ``tol``, update kappa and the cruise.

        Returns the largest speed [m/s] / position [m] error before the update.
        """
        if not self.changes:
            return 0.0
        err = 0.0
        ratios = []
        misses = []
        for ch in self.changes:
            v_a = motion.knot(ch.start)[1]
            v_b = motion.knot(ch.end)[1]
            got = v_b - v_a
            want = ch.v_after - ch.v_before
            ratios.append(want / got if got != 0.0 and want != 0.0 else 1.0)
            misses.append(want - got)
            err = max(err, abs(got - want))
        e = 0.0
        if self.target is not None:
            e = self.target - motion.knot(self.end_time)[0]
            err = max(err, abs(e))
        if err < tol:
            return err
        # New designs. The end point moves by the speed each change missed (carried to the
        # end of the move) and by the change of its duration (linear model).
        shift = 0.0
        t_end = self.end_time
        for idx, ch, r, miss in zip(self._kidx, self.changes, ratios, misses, strict=True):
            self.kappa[idx] += miss / self._kappa_slope(idx, ch, r, miss)
            new = self._design(idx, abs(ch.v_after - ch.v_before))
            shift += (new.duration - ch.design.duration) * (ch.v_before + ch.v_after) / 2
            shift += miss * (t_end - ch.end + 0.5 * ch.duration)
        if self.target is None:
            return err
        e -= shift
        if self.cruise_mode:
            new_c = self.cruise + e / self.vel
            if new_c > 0.0:
                self.cruise = new_c
                return err
            self.cruise, self.cruise_mode = 0.0, False
        # no cruise: move the peak speed; slope of f(V) from the linear model
        dur1 = self.duration_at
        v0, d = self.start.velocity, 1e-6 * max(1.0, abs(self.vel))
        f = []
        for vv in (self.vel - d, self.vel + d):
            f.append(dur1(abs(vv - v0)) * (v0 + vv) / 2 + dur1(abs(vv)) * vv / 2)
        slope = (f[1] - f[0]) / (2 * d)
        if slope != 0.0 and math.isfinite(slope):
            self.vel += e / slope
        vmax = self.limits.max_velocity
        if abs(self.vel) > vmax:
            # the root sits at the speed limit: cruise at the limit instead (the next sweep
            # sets the cruise time; the two regimes meet continuously there)
            self.vel = math.copysign(vmax, self.vel)
            self.cruise, self.cruise_mode = 1e-9, True
        return err

    def _kappa_slope(self, idx: int, ch: SpeedChange, ratio: float, miss: float) -> float:
        """d(speed gained) / d(kappa) of change ``idx`` [m/s] for the next sweep's kappa.

        Without a hold: in proportion to kappa. With one, kappa lengthens the hold (the
        fall starts later): the hold accelerates at exactly g tan(phi_p), so the speed
        gained grows like ``want tan(phi_p) / phi_p`` with kappa, plus, when the rope
        moves, the change of the fall's gain with its delay (:attr:`fall_rate`, measured on
        the sweep's nodes by :meth:`Planner._fall_rates`). The secant through the last two
        sweeps measures what is left; it is used when it agrees with the model within a
        factor 2. On changes without a hold (two coupled axes) the secant cost a sweep, so
        it is not used there.
        """
        want = ch.v_after - ch.v_before
        got = want - miss
        k_now = self.kappa[idx]
        if ch.design.hold <= 0.0:
            return want / ratio / k_now  # = got / kappa
        pk = ch.design.peak
        # kappa lengthens the hold by |dv| / (g phi_p) per unit: the hold gains g tan(phi_p)
        # for the extra time and the later fall meets a different rope (fall_rate)
        g = self.inp.crane.gravity
        slope = want * math.tan(pk) / pk + self.fall_rate.get(idx, 0.0) * abs(want) / (g * pk)
        prev = self._secant.get(idx)
        self._secant[idx] = (k_now, got / want)
        if prev is not None and abs(miss) > 1e-12 * abs(want):
            dk = k_now - prev[0]
            if dk != 0.0:
                measured = (got / want - prev[1]) * want / dk
                if 0.5 < measured / slope < 2.0:
                    slope = measured
        return slope

    def _design(self, idx: int, dv: float) -> SpeedChangeDesign:
        """Design (cached on the requested magnitude) of change ``idx``."""
        assert self.designer is not None
        key = (idx, abs(dv) * self.kappa[idx])
        got = self._cache.get(key)
        if got is None:
            got = self.designer.design(key[1])
            self._cache[key] = got
        return got


class Planner:
    """Plans sway-free moves (Ruckig's ``Ruckig`` class, offline form).

    Parameters
    ----------
    nodes
        Gauss-Legendre nodes per piece for the exact integration.
    max_iterations
        Exact fixed-point sweeps per design.
    tolerance
        Speed [m/s] and position [m] accuracy of the exact plan.
    """

    def __init__(self, nodes: int = 10, max_iterations: int = 20, tolerance: float = 1e-9) -> None:
        self.nodes = nodes
        self.max_iterations = max_iterations
        self.tolerance = tolerance

    def calculate(self, inp: MoveInput) -> Calculation:
        """Plan the move; never raises (errors come back as a :class:`Result`)."""
        try:
            return Calculation(Result.Finished, self._calculate(inp))
        except _Infeasible as exc:
            return Calculation(exc.result, None, exc.reason)
        except Exception as exc:  # noqa: BLE001 - reported, by contract never raised
            return Calculation(Result.ErrorNumerical, None, f"{type(exc).__name__}: {exc}")

    # -- checks ------------------------------------------------------------------------

    @staticmethod
    def _check(inp: MoveInput) -> None:
        hl = inp.hoist_limits
        for name, st, lim, tgt in (
            ("trolley", inp.trolley, inp.trolley_limits, inp.trolley_target),
            ("gantry", inp.gantry, inp.gantry_limits, inp.gantry_target),
        ):
            if abs(st.velocity) > lim.max_velocity * (1 + 1e-9):
                raise _Infeasible(
                    Result.ErrorInvalidInput,
                    f"{name} start velocity {st.velocity!r} m/s exceeds the limit "
                    f"{lim.max_velocity!r} m/s",
                )
            if not lim.min_position <= st.position <= lim.max_position:
                raise _Infeasible(
                    Result.ErrorStartOutsideLimits,
                    f"{name} start position {st.position!r} m is outside "
                    f"[{lim.min_position!r}, {lim.max_position!r}] m",
                )
            if tgt is not None and not lim.min_position <= tgt <= lim.max_position:
                raise _Infeasible(
                    Result.ErrorTargetOutsideLimits,
                    f"{name} target {tgt!r} m is outside "
                    f"[{lim.min_position!r}, {lim.max_position!r}] m",
                )
        if not hl.min_length <= inp.rope_length <= hl.max_length:
            raise _Infeasible(
                Result.ErrorStartOutsideLimits,
                f"rope length {inp.rope_length!r} m is outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )
        if abs(inp.rope_rate) > hl.max_rate * (1 + 1e-9):
            raise _Infeasible(
                Result.ErrorInvalidInput,
                f"rope rate {inp.rope_rate!r} m/s exceeds the limit {hl.max_rate!r} m/s",
            )
        if inp.rope_target is not None and not hl.min_length <= inp.rope_target <= hl.max_length:
            raise _Infeasible(
                Result.ErrorTargetOutsideLimits,
                f"rope target {inp.rope_target!r} m is outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )

    # -- the work ----------------------------------------------------------------------

    def _calculate(self, inp: MoveInput) -> Trajectory:
        self._check(inp)
        hl = inp.hoist_limits
        rope_target = inp.rope_target
        if rope_target is None and inp.rope_rate == 0.0:
            rope_target = inp.rope_length
        hoist = plan_hoist(
            inp.rope_length, inp.rope_rate, rope_target, hl.max_rate, hl.max_accel, hl.max_jerk
        )
        l_lo, l_hi, v_hi, a_hi = hoist.envelope()
        j_hi = float(np.abs(hoist.jerk).max()) if len(hoist.starts) else 0.0
        if l_lo < hl.min_length - 1e-9 or l_hi > hl.max_length + 1e-9:
            raise _Infeasible(
                Result.ErrorTrajectoryOutsideLimits,
                f"the rope would run to [{l_lo:.3f}, {l_hi:.3f}] m, outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )
        cr = inp.crane
        axes = {
            "trolley": _Axis(
                "trolley",
                inp.trolley,
                inp.trolley_target,
                inp.trolley_limits,
                cr.axis_mass("trolley"),
                inp,
                l_hi,
                v_hi,
                a_hi,
                j_hi,
            ),
            "gantry": _Axis(
                "gantry",
                inp.gantry,
                inp.gantry_target,
                inp.gantry_limits,
                cr.axis_mass("gantry"),
                inp,
                l_hi,
                v_hi,
                a_hi,
                j_hi,
            ),
        }
        notes: dict[str, Any] = {"verification_rounds": 0}
        total_iter = 0
        rope_nodes = _RopeNodes(hoist)
        for _round in range(6):
            notes["verification_rounds"] = _round + 1
            for ax in axes.values():
                if ax.moving:
                    ax.setup()
            # the duration curves of both axes in one pass (choose() needs them)
            curves = [ax.designer for ax in axes.values() if ax.moving and ax.designer]
            if len(curves) > 1:
                short_curves([d for d in curves if d.needs_curve])
            totals = {n: ax.choose() for n, ax in axes.items()}
            if inp.synchronize:
                moving = [n for n, ax in axes.items() if ax.moving and ax.target is not None]
                if len(moving) > 1:
                    t_sync = max(totals[n] for n in moving)
                    for n in moving:
                        if totals[n] < t_sync - 1e-9:
                            axes[n].stretch(t_sync)
            for ax in axes.values():
                if ax.moving:
                    ax.set_taps(hoist)
                    if _round == 0 and rope_nodes.moving:
                        ax.hoist_guess(rope_nodes)
            motions, iters = self._exact_loop(axes, rope_nodes, inp)
            total_iter += iters
            ok = self._verify(axes, motions, inp)
            if ok:
                break
        else:
            raise _Infeasible(
                Result.ErrorLimitsNotMet,
                f"no design met the force, rate and acceleration limits after 6 rounds ({notes})",
            )
        plans = {}
        for n, ax in axes.items():
            if ax.target is not None:
                end_pos = ax.target
            elif ax.changes:  # a stop: wherever the motion ends
                end_pos = motions[n].position(ax.end_time)
            else:
                end_pos = ax.start.position
            plans[n] = AxisPlan(
                n, ax.start, ax.target, ax.changes, ax.end_time, end_pos, ax.m1, ax.limits
            )
            lim = ax.limits
            if ax.changes:
                lo, hi = self._span(motions[n], ax.end_time)
                if lo < lim.min_position - 1e-6 or hi > lim.max_position + 1e-6:
                    raise _Infeasible(
                        Result.ErrorTrajectoryOutsideLimits,
                        f"the {n} would travel over [{lo:.3f}, {hi:.3f}] m, "
                        f"outside [{lim.min_position!r}, {lim.max_position!r}] "
                        "m (it cannot stop in time)",
                    )
        notes["margins"] = {n: dict(vars(ax.margins)) for n, ax in axes.items()}
        return Trajectory(inp, plans, hoist, motions, total_iter, notes)

    @staticmethod
    def _span(motion: exact.PiecewiseMotion, t_end: float) -> tuple[float, float]:
        """Extremes of the position: the knots, and where the speed changes sign.

        A speed within 1e-12 m/s of zero at a knot (an axis come to rest, to rounding) is
        no sign change: the position cannot pass the knot by more than ~1e-12 m there.
        """
        lo, hi = float(motion.x_knots.min()), float(motion.x_knots.max())
        vk = motion.v_knots
        flips = (vk[:-1] * vk[1:] < 0.0) & (np.minimum(np.abs(vk[:-1]), np.abs(vk[1:])) > 1e-12)
        for i in np.nonzero(flips)[0].tolist():
            x = motion.piece_positions(i, 33)
            lo, hi = min(lo, float(x.min())), max(hi, float(x.max()))
        return lo, hi

    @staticmethod
    def _breaks(axes: dict[str, _Axis], rope_breaks: list[float]) -> np.ndarray:
        """Sorted piece boundaries of every law and the hoist (closer than 1 ns: merged)."""
        pts = [0.0, *rope_breaks]
        for ax in axes.values():
            for ch in ax.changes:
                pts += ch.break_list()
        pts.sort()
        if len(pts) < 2 or pts[-1] <= 1e-9:
            return np.array([0.0, 1.0])
        b = np.array(pts)
        keep = np.empty(len(b), dtype=bool)
        keep[0] = True
        np.greater(b[1:] - b[:-1], 1e-9, out=keep[1:])
        return b[keep]

    def _evaluate_nodes(
        self,
        axes: dict[str, _Axis],
        rope_nodes: _RopeNodes,
        b: np.ndarray,
        mid: np.ndarray,
        half: np.ndarray,
        inp: MoveInput,
    ) -> dict[str, Any]:
        """Angles, rope and exact accelerations at the nodes of the pieces between the
        breaks ``b`` (``(pieces, nodes)`` arrays).

        An axis at rest has the angles ``(0.0, 0.0, 0.0)`` and acceleration ``0.0`` (plain
        floats); a still rope has a float length and zero rate and acceleration.
        """
        n = self.nodes
        ang: dict[str, Any] = {}
        # every piecewise cubic (rope, angle layers) is evaluated in one pass
        cubic: list[tuple[str, int]] = []  # (name, number of layers)
        layers: list[tuple[list[float], ...]] = []
        if rope_nodes.moving:
            cubic.append(("rope", 1))
            layers.append(rope_nodes.layer)
        for name, ax in axes.items():
            if not ax.changes:
                ang[name] = (0.0, 0.0, 0.0)
                continue
            got = ax.angle_layers()
            if got is None:  # not piecewise cubic (harmonic law)
                ang[name] = self._angle_nodes(ax, b)
            else:
                cubic.append((name, len(got)))
                layers += got
        if layers:
            per_layer = _cubic_taylor(layers, mid)
            taylor = []
            first = 0
            for _, size in cubic:
                part = per_layer[:, first]
                for i in range(first + 1, first + size):  # robust taps: sum the layers
                    part = part + per_layer[:, i]
                taylor.append(part)
                first += size
            for (name, _), (x, v, acc) in zip(
                cubic, exact.cubic_nodes(taylor, half, n), strict=True
            ):
                ang[name] = (x, v, acc)
        rope, rope_rate, rope_acc = ang.pop("rope", (rope_nodes.length, 0.0, 0.0))
        a, bb = ang["trolley"], ang["gantry"]
        g = inp.crane.gravity
        out: dict[str, Any] = {
            "alpha": a,
            "beta": bb,
            "rope": rope,
            "rope_rate": rope_rate,
            "rope_acc": rope_acc,
            "trolley": 0.0,
            "gantry": 0.0,
        }
        moving = [name for name in ("trolley", "gantry") if axes[name].changes]
        if len(moving) == 2:
            trig = (np.sin(a[0]), np.cos(a[0]), np.sin(bb[0]), np.cos(bb[0]))
            out["trolley"], out["gantry"] = exact.suspension_accelerations(
                a[0], a[1], a[2], bb[0], bb[1], bb[2], rope, rope_rate, g, trig=trig
            )
            out["trig"] = trig
        elif moving:  # one sway plane: the planar inverse, cheaper
            p = a if moving[0] == "trolley" else bb
            s, c = np.sin(p[0]), np.cos(p[0])
            if rope_nodes.moving:
                acc = -(g * s + 2.0 * rope_rate * p[1] + rope * p[2]) / c
            else:  # the rope-rate term is exactly zero
                acc = -(g * s + rope * p[2]) / c
            out[moving[0]] = acc
            out["planar"] = (s, c)
        return out

    def _angle_nodes(self, ax: _Axis, b: np.ndarray) -> tuple[np.ndarray, ...]:
        """Cardan angle and derivatives at the nodes, change by change (any law)."""
        tn = exact.node_times(b, self.nodes)
        t = tn.ravel()
        acc = [np.zeros_like(t) for _ in range(3)]
        for ch in ax.changes:
            i0, i1 = np.searchsorted(t, (ch.start, ch.end))
            if i1 <= i0:
                continue
            p = ch.phi(t[i0:i1])
            for k in range(3):
                acc[k][i0:i1] -= p[k]  # Cardan angle = -phi
        return tuple(v.reshape(tn.shape) for v in acc)

    def _exact_loop(
        self, axes: dict[str, _Axis], rope_nodes: _RopeNodes, inp: MoveInput
    ) -> tuple[dict[str, exact.PiecewiseMotion], int]:
        motions: dict[str, exact.PiecewiseMotion] = {}
        it = 0
        for it in range(1, self.max_iterations + 1):
            for ax in axes.values():
                ax.assemble()
            motions = self._build(axes, rope_nodes, inp)
            if rope_nodes.moving:
                self._fall_rates(axes)
            err = max(ax.correct(motions[n], self.tolerance) for n, ax in axes.items())
            if err < self.tolerance:
                return motions, it
        raise _Infeasible(
            Result.ErrorNumerical,
            f"the exact plan did not converge in {self.max_iterations} sweeps",
        )

    def _fall_rates(self, axes: dict[str, _Axis]) -> None:
        r"""For every change with a hold, how its speed gain moves when its fall starts later
        [m/s^2], from the last sweep's nodes (hoisting only: with a still rope it is zero).

        Delaying the fall by :math:`h` shifts the angles but not the rope, so with
        :math:`\ddot x = -(g\sin\alpha + 2\dot\ell\dot\alpha + \ell\ddot\alpha)/\cos\alpha`
        (one sway plane; the other plane's coupling is left out of this slope)

        .. math::

            \frac{d}{dh}\int_{fall}\ddot x\,dt = -\int_{fall}
                \frac{\dot\ell\ddot\alpha + 2\ddot\ell\dot\alpha}{\cos\alpha}\,dt .
        """
        vals = self._last
        mid = vals["mid"].tolist()
        half = vals["half"]
        rate, acc = vals["rope_rate"], vals["rope_acc"]
        weights = exact.basis(self.nodes).knot_weights[:, 0]  # node values -> integral in s
        for name, key in (("trolley", "alpha"), ("gantry", "beta")):
            ax = axes[name]
            holds = [(k, ch) for k, ch in zip(ax._kidx, ax.changes, strict=True) if ch.design.hold]
            if not holds:
                continue
            ang, ang_d, ang_dd = vals[key]
            f = (rate * ang_dd + 2.0 * acc * ang_d) / np.cos(ang)
            for idx, ch in holds:
                fall = ch.start + ch.design.shape.duration + ch.design.hold
                i0, i1 = bisect.bisect_right(mid, fall), bisect.bisect_left(mid, ch.end)
                ax.fall_rate[idx] = -float(((f[i0:i1] @ weights) * half[i0:i1]).sum())

    def _build(
        self, axes: dict[str, _Axis], rope_nodes: _RopeNodes, inp: MoveInput
    ) -> dict[str, exact.PiecewiseMotion]:
        b = self._breaks(axes, rope_nodes.breaks)
        # the pieces' midpoints and half lengths, shared by the node evaluation, the
        # integration and the motions
        mid = 0.5 * (b[1:] + b[:-1])
        half = 0.5 * (b[1:] - b[:-1])
        vals = self._evaluate_nodes(axes, rope_nodes, b, mid, half, inp)
        vals["mid"], vals["half"] = mid, half
        out = {n: ax.rest_motion for n, ax in axes.items() if not ax.changes}
        moving = [n for n, ax in axes.items() if ax.changes]
        if moving:
            got = exact.PiecewiseMotion.from_nodes(
                b,
                [vals[n] for n in moving],
                [(axes[n].start.position, axes[n].start.velocity) for n in moving],
                half,
                mid,
            )
            out.update(zip(moving, got, strict=True))
        self._last = vals
        return {n: out[n] for n in axes}

    def _forces(self, axes: dict[str, _Axis], vals: dict[str, Any], inp: MoveInput) -> dict:
        """Exact drive forces at the nodes of the last sweep, per moving axis."""
        cr = inp.crane
        m = cr.payload_mass
        a, bb = vals["alpha"], vals["beta"]
        rope, rope_rate, rope_acc = vals["rope"], vals["rope_rate"], vals["rope_acc"]
        if not (axes["trolley"].changes or axes["gantry"].changes):
            return {}
        if "planar" not in vals:
            fx, fy = exact.drive_forces(
                a[0],
                a[1],
                a[2],
                bb[0],
                bb[1],
                bb[2],
                rope,
                rope_rate,
                rope_acc,
                vals["trolley"],
                vals["gantry"],
                cr.trolley_mass,
                cr.gantry_mass,
                m,
                trig=vals["trig"],
            )
            return {"trolley": fx, "gantry": fy}
        # one sway plane: exact.drive_forces with the other angle zero, its zero terms
        # dropped (the same arithmetic otherwise)
        s, c = vals["planar"]
        if axes["trolley"].changes:
            ad = a[1]
            load = rope * (c * a[2] - s * ad**2)
            if not isinstance(rope_rate, float):
                load = rope_acc * s + 2.0 * rope_rate * (c * ad) + load
            return {"trolley": (cr.trolley_mass + m) * vals["trolley"] + m * load}
        bd = bb[1]
        load = rope * (c * bb[2] - s * bd**2)
        if not isinstance(rope_rate, float):
            load = rope_acc * s + 2.0 * rope_rate * c * bd + load
        return {"gantry": (cr.trolley_mass + cr.gantry_mass + m) * vals["gantry"] + m * load}

    def _verify(
        self,
        axes: dict[str, _Axis],
        motions: dict[str, exact.PiecewiseMotion],
        inp: MoveInput,
    ) -> bool:
        """Check the exact forces and accelerations; tighten margins on a violation.

        The fitted polynomials are sampled at 17 points per piece; every check is a max or
        min over the pieces of one change (or of its hold, or its transitions), so the
        per-piece extremes are taken once (for both axes together) and each change reduces
        contiguous runs of them.
        """
        vals = self._last
        forces = self._forces(axes, vals, inp)
        if not forces:
            return True
        names = list(forces)
        n = self.nodes
        value, slope = _sample_basis(n)
        half = vals["half"]
        mid = vals["mid"].tolist()
        jerk_law = inp.law == "jerk_limited"
        f_hi, f_lo, f_rate = _piece_extremes(
            [forces[k] for k in names], value, slope, half, True, jerk_law
        )
        # the acceleration (and jerk) limits of the suspension point, where finite
        acc_ext: dict[str, tuple[list[float], list[float]]] = {}
        needs = [
            k
            for k in names
            if math.isfinite(axes[k].limits.max_acceleration)
            or (math.isfinite(axes[k].limits.max_jerk) and jerk_law)
        ]
        if needs:
            a_abs, _, j_abs = _piece_extremes(
                [vals[k] for k in needs], value, slope, half, False, jerk_law
            )
            for i, k in enumerate(needs):
                acc_ext[k] = (a_abs[i], j_abs[i] if j_abs else [])
        ok = True
        for ia, name in enumerate(names):
            ax = axes[name]
            lim = ax.limits
            mg = ax.margins
            check_acc = math.isfinite(lim.max_acceleration)
            check_jerk = math.isfinite(lim.max_jerk) and jerk_law
            for ch in ax.changes:
                # pieces with their midpoint inside the change, and inside its hold
                i0, i1 = bisect.bisect_right(mid, ch.start), bisect.bisect_left(mid, ch.end)
                if i1 <= i0:
                    continue
                lo, hi = self._hold_window(ch)
                h0 = max(bisect.bisect_right(mid, lo), i0)
                h1 = min(bisect.bisect_left(mid, hi), i1)
                hold = h1 > h0
                # sign * force: max and min from the piece extremes (sign is +-1, exact)
                if ch.sign > 0.0:
                    top, bot = f_hi[ia], f_lo[ia]
                    over = max(top[i0:i1])
                    neg = -min(bot[i0:i1])
                    trans = top[i0:h0] + top[h1:i1] if hold else top[i0:i1]
                    trans_over = max(trans) if trans else 0.0
                    hold_over = max(top[h0:h1]) if hold else 0.0
                else:
                    top, bot = f_lo[ia], f_hi[ia]
                    over = -min(top[i0:i1])
                    neg = max(bot[i0:i1])
                    trans = top[i0:h0] + top[h1:i1] if hold else top[i0:i1]
                    trans_over = -min(trans) if trans else 0.0
                    hold_over = -min(top[h0:h1]) if hold else 0.0
                over /= lim.max_force
                neg /= lim.max_force
                trans_over /= lim.max_force
                if neg > 1e-9 or (trans and trans_over > 1 + 1e-9):
                    ok = False
                    worst = max(neg, trans_over - 1.0 if trans else 0.0)
                    # inflating lambda by d moves the touch points by about
                    # F_peak d / lambda: scale by this change's own peak force
                    own = max(over, 1e-6)
                    mg.lam_extra += ax.designer.lam_shape * (3.0 * worst / own + 1e-6)
                if hold and hold_over / lim.max_force > 1 + 1e-9:
                    ok = False
                    mg.force_scale *= (1 - 1e-7) / over
                if jerk_law:
                    rate = max(f_rate[ia][i0:i1]) / lim.max_force_rate
                    if rate > 1 + 1e-7:
                        ok = False
                        # overshoot the correction: part of the rate does not scale with it
                        mg.rate_scale /= 1.0 + 1.5 * (rate - 1.0) + 1e-4
                if check_acc:
                    a_abs = acc_ext[name][0]
                    acc_r = max(a_abs[i0:i1]) / lim.max_acceleration
                    if acc_r > 1 + 1e-9:
                        ok = False
                        if hold and max(a_abs[h0:h1]) / lim.max_acceleration > 1 + 1e-9:
                            mg.accel_scale *= (1 - 1e-7) / acc_r
                        else:
                            mg.lam_extra += ax.designer.lam_shape * (3.0 * (acc_r - 1) + 1e-6)
                if check_jerk:
                    jr = max(acc_ext[name][1][i0:i1]) / lim.max_jerk
                    if jr > 1 + 1e-7:
                        ok = False
                        mg.jerk_scale /= 1.0 + 1.5 * (jr - 1.0) + 1e-4
        return ok

    @staticmethod
    def _hold_window(ch: SpeedChange) -> tuple[float, float]:
        """Open time interval inside the hold of every tap (the angle is constant there)."""
        d = ch.design
        lo = ch.start + ch.taps[-1][1] + d.shape.duration
        hi = ch.start + d.shape.duration + d.hold
        return lo, hi


def _cubic_taylor(layers: list[tuple[list[float], ...]], mid: np.ndarray) -> np.ndarray:
    """Value and first three derivatives at the piece midpoints ``mid`` of every layer of
    :meth:`_Axis.angle_layers` (and the rope's), all at once: a ``(4, layers, pieces)``
    array.

    Every piece of the grid lies inside one entry of each layer (the grid has all their
    starts as breaks), found from its midpoint.
    """
    cols = layers[0] if len(layers) == 1 else [sum((ly[c] for ly in layers), []) for c in range(6)]
    tab = np.array(cols, dtype=float)
    starts = tab[0]
    ks = []
    first = 0
    for layer in layers:
        size = len(layer[0])
        ks.append(np.searchsorted(starts[first + 1 : first + size], mid, side="right") + first)
        first += size
    tab[2:] *= tab[1]  # the gains
    st, _, r0, r1, r2, jerk = tab[:, ks[0] if len(ks) == 1 else np.concatenate(ks)].reshape(
        6, len(layers), len(mid)
    )
    u = mid - st
    ju = jerk * u
    out = np.empty((4, len(layers), len(mid)))
    out[0] = r0 + (r1 + (0.5 * r2 + ju / 6.0) * u) * u
    out[1] = r1 + (r2 + 0.5 * ju) * u
    np.add(r2, ju, out=out[2])
    out[3] = jerk
    return out


def _piece_extremes(
    node_values: list[np.ndarray],
    value: np.ndarray,
    slope: np.ndarray,
    half: np.ndarray,
    signed: bool,
    rate: bool,
) -> tuple[list[list[float]], list[list[float]], list[list[float]]]:
    """Per axis and piece, over the 17 samples of :func:`_sample_basis`: the max and min
    (``signed``; else max |.| and ``[]``), and the max |d/dt| (``rate``; else ``[]``)."""
    v = np.array(node_values)  # (axes, pieces, nodes)
    s = v @ value  # (axes, pieces, 17)
    if signed:
        hi, lo = s.max(axis=2).tolist(), s.min(axis=2).tolist()
    else:
        hi, lo = np.abs(s).max(axis=2).tolist(), []
    # max |x / h| = max |x| / h (h > 0: the division is monotone, the same value)
    d = (np.abs(v @ slope).max(axis=2) / half).tolist() if rate else []
    return hi, lo, d


_SAMPLE_BASES: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _sample_basis(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(n, 17)`` matrices from the node values of a piece to its fitted polynomial (and its
    s-derivative) at 17 points of [-1, 1] (cached)."""
    got = _SAMPLE_BASES.get(n)
    if got is None:
        s_eval = np.linspace(-1.0, 1.0, 17)
        vander = np.vander(s_eval, n, increasing=True)  # (17, n)
        dvander = np.zeros_like(vander)
        dvander[:, 1:] = vander[:, :-1] * np.arange(1, n)[None, :]
        fit = exact.basis(n).inv_vander_t
        got = (fit @ vander.T, fit @ dvander.T)
        _SAMPLE_BASES[n] = got
    return got


class _RopeNodes:
    """The hoist profile prepared for the node evaluation of the sweeps (built once a plan):
    its pieces as a table for :func:`_cubic_taylor` (gain 1), with a last entry at rest from
    the end on."""

    def __init__(self, hoist: HoistProfile) -> None:
        self.moving = len(hoist.starts) > 0
        self.length = hoist.final_length
        self.breaks: list[float] = hoist.breaks().tolist() if self.moving else []
        self.layer: tuple[list[float], ...] = ()
        if self.moving:
            self.layer = (
                self.breaks,
                [1.0] * len(self.breaks),
                hoist.length.tolist() + [hoist.final_length],
                hoist.rate.tolist() + [0.0],
                hoist.accel.tolist() + [0.0],
                hoist.jerk.tolist() + [0.0],
            )


# ----------------------------------------------------------------------------- online


class OnlineTrajectory:
    """Cycle-by-cycle use of the planner (Ruckig's ``update()`` loop).

    Usage::

        result, traj = planner.calculate(inp)      # check the status first
        online = OnlineTrajectory(planner, traj, dt=0.01)
        while (res := online.update())[0] is Result.Working:
            send(res[1].trolley.velocity, res[1].trolley.acceleration, ...)

    ``update()`` advances by ``dt`` and returns ``(Result.Working | Result.Finished,
    Sample)``. :meth:`set_target` re-plans to new targets and :meth:`stop` to a sway-free
    stop; both switch at the next *junction* at or after the current time: a time where every
    travel axis is between speed changes (no sway) and the rope acceleration is zero, so the
    new plan starts from an exact sway-free state. Until then the old plan runs on (at most
    the rest of the current speed change, i.e. up to one change duration, ~10 s at full
    speed). The same :class:`Planner` serves the offline and the online use.

    Parameters
    ----------
    planner
        The planner used for re-plans.
    trajectory
        The first move (from :meth:`Planner.calculate`), started at time 0.
    dt
        Control period [s].
    """

    def __init__(self, planner: Planner, trajectory: Trajectory, dt: float) -> None:
        _positive("OnlineTrajectory", "dt", dt)
        if not isinstance(trajectory, Trajectory):
            raise ValueError("OnlineTrajectory needs the Trajectory of a successful calculate()")
        self.planner = planner
        self.dt = float(dt)
        self.time = 0.0
        self._segments: list[tuple[float, Trajectory]] = [(0.0, trajectory)]
        self.input = trajectory.input

    @property
    def trajectory(self) -> Trajectory:
        """The plan currently being followed (the last segment)."""
        return self._segments[-1][1]

    @property
    def end_time(self) -> float:
        """Absolute time [s] at which the current plan ends."""
        t0, tr = self._segments[-1]
        return t0 + tr.duration

    def sample_at(self, t: float) -> Sample:
        """The chained plan at absolute time ``t`` [s]."""
        for t0, tr in reversed(self._segments):
            if t >= t0:
                s = tr.at_time(t - t0)
                return dataclasses.replace(s, time=t)
        t0, tr = self._segments[0]
        return dataclasses.replace(tr.at_time(0.0), time=t)

    def update(self) -> tuple[Result, Sample]:
        """Advance one period; return the status and the new sample."""
        self.time += self.dt
        s = self.sample_at(self.time)
        return (Result.Finished if self.time >= self.end_time else Result.Working), s

    def junction(self, after: float) -> float:
        """Earliest absolute time >= ``after`` at which the plan is sway-free and rope-still
        in acceleration (a valid start for a new plan)."""
        t0, tr = self._segments[-1]
        local = max(after - t0, 0.0)
        busy: list[tuple[float, float]] = []
        for ax in tr.axes.values():
            busy += [(ch.start, ch.end) for ch in ax.changes]
        hz = tr.hoist
        for k in range(len(hz.starts)):
            end = hz.starts[k + 1] if k + 1 < len(hz.starts) else hz.duration
            if hz.jerk[k] != 0.0 or hz.accel[k] != 0.0:
                busy.append((float(hz.starts[k]), float(end)))
        t = local
        changed = True
        while changed:
            changed = False
            for a, b in busy:
                if a < t < b - 1e-12:
                    t = b
                    changed = True
        return t0 + t

    def set_target(
        self,
        trolley: float | None = None,
        gantry: float | None = None,
        rope: float | None = None,
        **changes: Any,
    ) -> Calculation:
        """Re-plan to new targets from the next junction (``None``/NaN: stop that axis).

        Other :class:`MoveInput` fields (limits, law, ...) may be changed via ``changes``.
        On an infeasible request the current plan continues and the error is returned.
        """
        tj = self.junction(self.time)
        s = self.sample_at(tj)
        inp = self.input.replace(
            trolley=AxisState(s.trolley.position, s.trolley.velocity),
            gantry=AxisState(s.gantry.position, s.gantry.velocity),
            rope_length=s.rope_length,
            rope_rate=s.rope_rate,
            trolley_target=trolley,
            gantry_target=gantry,
            rope_target=rope,
            **changes,
        )
        calc = self.planner.calculate(inp)
        if not calc.result.is_error:
            self._segments.append((tj, calc.trajectory))
            self.input = inp
        return calc

    def stop(self) -> Calculation:
        """Sway-free stop as soon as possible (from the next junction)."""
        return self.set_target(None, None, None)
