"""A planned move (Ruckig's ``Trajectory``): its speed changes, ``at_time`` samples and
the report against the lower bounds.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_common.shapers import shaper_phases, sway_frequency
from crane_trajectory import exact
from crane_trajectory.bounds import sway_free_bound
from crane_trajectory.inputs import AxisLimits, AxisState, MoveInput
from crane_trajectory.profiles import HoistProfile, choose_cruise
from crane_trajectory.speed_change import SpeedChangeDesign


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
        out: float = self._duration  # type: ignore[attr-defined]
        return out

    @property
    def end(self) -> float:
        out: float = self._end  # type: ignore[attr-defined]
        return out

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
    """``(amplitude, time [s])`` of the robust option's impulses: the shared table's undamped
    ``kind`` (:func:`crane_common.shapers.shaper_phases`) at the speed-controlled pendulum's
    frequency :math:`\\sqrt{g/L}` (a ZV's second impulse at the half period)."""
    if kind == "none":
        return ((1.0, 0.0),)
    scale = math.sqrt(rope / gravity)  # 1 / omega [s]
    return tuple((a, p * scale) for a, p in _unit_taps(kind))


@functools.cache
def _unit_taps(kind: str) -> tuple[tuple[float, float], ...]:
    """``(amplitude, phase [rad])`` of the undamped ``kind``: the table's numpy design costs
    25 us, and a plan asks for its taps at every rope of its hoist profile."""
    amplitudes, phases = shaper_phases(kind)
    return tuple((float(a), float(p)) for a, p in zip(amplitudes, phases, strict=True))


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
        :func:`~crane_trajectory.bounds.sway_free_bound`, at the rope length at the change's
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
                        "sway_free_bound": _sway_free_time(
                            dv, ax.m1, cr.payload_mass, rope, g, lim
                        ),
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
                    m1: float = ax.m1,
                    rope: float = rope,
                    lim: AxisLimits = lim,
                ) -> np.ndarray:
                    payload = cr.payload_mass
                    return np.array(
                        [_sway_free_time(float(v), m1, payload, rope, g, lim) for v in dv]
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
    dv: float, m1: float, payload: float, rope: float, g: float, lim: AxisLimits
) -> float:
    if dv == 0.0:
        return 0.0
    big_m = m1 + payload
    omega_force = sway_frequency(rope, g, axis_mass_kg=m1, payload_mass_kg=payload)
    t = sway_free_bound(big_m * dv / lim.max_force, omega_force)
    if math.isfinite(lim.max_acceleration):
        t = max(t, sway_free_bound(dv / lim.max_acceleration, sway_frequency(rope, g)))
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
