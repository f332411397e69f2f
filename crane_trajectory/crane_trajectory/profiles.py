r"""Move structure shared by the travel axes and the hoist, and the hoist's own profile.

A move of one axis from speed :math:`v_0` to rest at a distance :math:`D` is at most two
speed changes, :math:`v_0 \to V` and :math:`V \to 0`, around a cruise at :math:`V`. Every
speed change used here (the sway-angle laws, the hoist's jerk-limited ramps, the bounds'
bang-bang) is symmetric under time reversal, so a change of duration :math:`T(|\Delta v|)`
covers :math:`T (v_a + v_b)/2`. With
:math:`f(V) = T(|V - v_0|)(v_0 + V)/2 + T(|V|)V/2` the cruise lasts
:math:`t_c = (D - f(V))/V \ge 0`; :func:`choose_cruise` picks the :math:`V`,
:math:`|V| \le v_{max}`, with the least total time: either a full-speed cruise or a root of
:math:`f(V) = D` (a short move that never cruises). Moves that start away from the target
reverse through zero within the first change.

The hoist follows a jerk-limited ("S-curve") rope-speed profile: each speed change has a
trapezoidal rope acceleration (jerk :math:`\pm j`, acceleration :math:`\le a`), so the
rope acceleration is continuous and the force term :math:`m\ddot\ell\sin\alpha` never steps.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, overload

import numpy as np

__all__ = ["HoistProfile", "choose_cruise", "plan_hoist", "scurve_duration"]

DurationFn = Callable[[np.ndarray], np.ndarray]
ScalarDurationFn = Callable[[float], float]

_GRID = 129


@overload
def _displacement(v0: float, vel: np.ndarray, dur: DurationFn) -> tuple[np.ndarray, np.ndarray]: ...
@overload
def _displacement(v0: float, vel: float, dur: ScalarDurationFn) -> tuple[float, float]: ...
def _displacement(v0: float, vel: Any, dur: Any) -> tuple[Any, Any]:
    """Distance [m] and time [s] of the two speed changes v0 -> vel -> 0, for an array of
    speeds with a :data:`DurationFn` or for one speed with a :data:`ScalarDurationFn` (the
    same arithmetic either way: ``abs`` is numpy's on arrays)."""
    t2 = dur(abs(vel))
    t1 = t2 if v0 == 0.0 else dur(abs(vel - v0))  # from rest both changes are |V|
    return t1 * (v0 + vel) / 2 + t2 * vel / 2, t1 + t2


def _scalar(dur: DurationFn) -> ScalarDurationFn:
    def dur1(dv: float) -> float:
        return float(dur(np.array([dv]))[0])

    return dur1


@functools.lru_cache(maxsize=64)
def _speed_grid(v0: float, vmax: float) -> np.ndarray:
    """Candidate cruise speeds of :func:`choose_cruise` (a pure function of its arguments;
    cached because a re-plan or the other axis often asks for the same grid)."""
    # uniform, plus geometric near zero for very short moves (V ~ D / T_min)
    small = np.geomspace(1e-9 * vmax, vmax / (_GRID // 2), 24)
    grid: np.ndarray = np.linspace(-vmax, vmax, _GRID)
    extra = [v for v in (v0,) if abs(v) <= vmax and v != 0.0]
    grid = np.unique(np.concatenate([grid, small, -small, extra]))
    grid = grid[grid != 0.0]
    grid.flags.writeable = False
    return grid


def choose_cruise(
    v0: float,
    dist: float,
    vmax: float,
    dur: DurationFn,
    tol: float = 1e-12,
    dur1: ScalarDurationFn | None = None,
) -> tuple[float, float, float]:
    """Cruise speed ``V`` [m/s], cruise time [s] and total time [s] of the fastest move.

    Parameters
    ----------
    v0
        Start speed [m/s], ``|v0| <= vmax``.
    dist
        Target minus start position [m].
    vmax
        Speed limit [m/s].
    dur
        Duration [s] of a speed change as a function of ``|dv|`` (vectorized, 0 at 0).
    dur1
        The same for one float (optional, faster for the root finding; it must agree with
        ``dur``).
    """
    if abs(v0) <= tol and abs(dist) <= tol:
        return 0.0, 0.0, 0.0
    if dur1 is None:
        dur1 = _scalar(dur)
    grid = _speed_grid(float(v0), float(vmax))
    f, tt = _displacement(v0, grid, dur)
    rem = dist - f
    tc = rem / grid
    best = (math.inf, 0.0, 0.0)
    ok = tc >= -tol
    if ok.any():
        tot = tt + np.maximum(tc, 0.0)
        k = int(np.where(ok, tot, np.inf).argmin())
        best = (float(tot[k]), float(grid[k]), max(float(tc[k]), 0.0))
    # stopping right away lands on the target
    f0, t0 = _displacement(v0, 0.0, dur1)
    if abs(dist - f0) <= 1e-9 * max(1.0, abs(dist)) and t0 < best[0]:
        best = (t0, 0.0, 0.0)

    def rem_of(vel: float) -> float:
        return dist - _displacement(v0, vel, dur1)[0]

    from scipy.optimize import brentq  # imported when needed: see crane_trajectory.stage

    # no-cruise roots between grid points (skip the jumps of T at dv = 0)
    sgn = np.sign(rem)
    for i in (sgn[:-1] * sgn[1:] < 0).nonzero()[0].tolist():
        a, b = float(grid[i]), float(grid[i + 1])
        if (a < v0 < b) or (a < 0.0 < b):
            continue
        root = brentq(rem_of, a, b, xtol=1e-14, rtol=1e-13)
        if abs(rem_of(root)) > 1e-7 * max(1.0, abs(dist)):
            continue
        total = _displacement(v0, root, dur1)[1]
        if total < best[0]:
            best = (total, root, 0.0)
    if not math.isfinite(best[0]):
        raise ValueError("no feasible cruise speed found")
    return best[1], best[2], best[0]


def stretch_cruise(
    v0: float,
    dist: float,
    vel: float,
    dur: DurationFn,
    total: float,
    dur1: ScalarDurationFn | None = None,
) -> tuple[float, float]:
    """Slower cruise speed ``V'`` (same sign as ``vel``) whose move lasts ``total`` [s].

    Returns ``(V', t_cruise)``; used to synchronize the arrival of several axes. ``dur1``
    as for :func:`choose_cruise`.
    """
    if dur1 is None:
        dur1 = _scalar(dur)

    def excess(scale: float) -> float:
        v = vel * scale
        f, tt = _displacement(v0, v, dur1)
        tc = (dist - f) / v
        return tt + tc - total

    lo, hi = 1e-6, 1.0
    if excess(hi) >= 0.0:
        return vel, max((dist - _displacement(v0, vel, dur1)[0]) / vel, 0.0)
    if excess(lo) < 0.0:
        lo = 1e-9
    from scipy.optimize import brentq  # imported when needed: see crane_trajectory.stage

    scale = brentq(excess, lo, hi, xtol=1e-14, rtol=1e-13)
    v = vel * scale
    f, _ = _displacement(v0, v, dur1)
    return v, max((dist - f) / v, 0.0)


# ----------------------------------------------------------------------------- hoist


def scurve_duration(dv: np.ndarray, accel: float, jerk: float) -> np.ndarray:
    """Duration [s] of a jerk-limited speed change ``|dv|`` from and to zero acceleration."""
    dv = np.abs(np.asarray(dv, dtype=float))
    full = dv >= accel * accel / jerk
    return np.where(full, dv / accel + accel / jerk, 2.0 * np.sqrt(dv / jerk))


@dataclass(frozen=True)
class HoistProfile:
    """Piecewise-cubic rope length :math:`\\ell(t)` with constant jerk on each piece.

    ``starts`` [s] (first 0), and per piece the start length [m], rate [m/s], acceleration
    [m/s^2] and the jerk [m/s^3]; after the last piece the rope rests at ``final_length``.
    """

    starts: np.ndarray
    length: np.ndarray
    rate: np.ndarray
    accel: np.ndarray
    jerk: np.ndarray
    duration: float
    final_length: float

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(l, l_dot, l_ddot, l_dddot)`` at times ``t``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if len(self.starts) == 0:
            z = np.zeros_like(t)
            return z + self.final_length, z, z, z
        i = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.starts) - 1)
        u = np.clip(t, 0.0, self.duration) - self.starts[i]
        j = self.jerk[i]
        a = self.accel[i] + j * u
        v = self.rate[i] + self.accel[i] * u + j * u * u / 2
        x = self.length[i] + self.rate[i] * u + self.accel[i] * u * u / 2 + j * u**3 / 6
        done = t >= self.duration
        before = t < 0.0
        x = np.where(done, self.final_length, np.where(before, self.length[0], x))
        v = np.where(done, 0.0, np.where(before, self.rate[0], v))
        a = np.where(done | before, 0.0, a)
        j = np.where(done | before, 0.0, j)
        return x, v, a, j

    def at(self, t: float) -> tuple[float, float, float]:
        """``(l, l_dot, l_ddot)`` at one time (plain floats)."""
        if len(self.starts) == 0 or t >= self.duration:
            return self.final_length, 0.0, 0.0
        if t < 0.0:
            return float(self.length[0]), float(self.rate[0]), 0.0
        i = max(bisect.bisect_right(self.starts.tolist(), t) - 1, 0)
        u = t - float(self.starts[i])
        j, a, v, x = (
            float(self.jerk[i]),
            float(self.accel[i]),
            float(self.rate[i]),
            float(self.length[i]),
        )
        return (x + v * u + a * u * u / 2 + j * u**3 / 6, v + a * u + j * u * u / 2, a + j * u)

    def breaks(self) -> np.ndarray:
        """Piece boundaries [s], including the end."""
        return np.concatenate([self.starts, [self.duration]])

    def envelope(self) -> tuple[float, float, float, float]:
        """``(l_min, l_max, max |l_dot|, max |l_ddot|)`` over the profile."""
        if len(self.starts) == 0:
            return self.final_length, self.final_length, 0.0, 0.0
        fin = self.final_length
        ls, rs, acs = self.length.tolist(), self.rate.tolist(), self.accel.tolist()
        if all(a * b >= 0.0 for a, b in zip(rs, rs[1:] + [0.0], strict=True)) and all(
            a * b >= 0.0 for a, b in zip(acs, acs[1:] + [0.0], strict=True)
        ):
            # No piece reverses the acceleration (linear on a piece) or the rate (then
            # monotone): every sample is monotone on its piece, so the extremes are piece
            # boundaries, the start values and the rest after the end (the profiles of
            # plan_hoist; the samples below agree to rounding).
            return (
                min(min(ls), fin),
                max(max(ls), fin),
                max(abs(v) for v in rs),
                max(abs(a) for a in acs),
            )
        # Sampled at np.linspace(start, end, 9) of every piece, as :meth:`evaluate` gives
        # them: the first sample of a piece is its start values (u = 0), the last one the
        # next piece's start values or, after the last piece, the rest; the 7 interior ones
        # lie on the piece itself (the same arithmetic as evaluate, without the lookups).
        s0 = self.starts[:, None]
        step = (self.breaks()[1:] - self.starts) / 8
        u = (_INTERIOR * step[:, None] + s0) - s0
        x0, v0, a0, j = (c[:, None] for c in (self.length, self.rate, self.accel, self.jerk))
        x = x0 + v0 * u + a0 * u * u / 2 + j * u**3 / 6
        v = v0 + a0 * u + j * u * u / 2
        a = a0 + j * u
        # The samples can miss a turn between them (on a reversing rope the highest point
        # by about a centimetre): the length's and the rate's extremes inside a piece are
        # added where the rate, or the acceleration, is zero.
        turn_x, turn_v = self._turns()
        return (
            min(float(x.min()), float(self.length.min()), fin, *turn_x),
            max(float(x.max()), float(self.length.max()), fin, *turn_x),
            max(float(np.abs(v).max()), float(np.abs(self.rate).max()), *map(abs, turn_v)),
            max(float(np.abs(a).max()), float(np.abs(self.accel).max())),
        )

    def _turns(self) -> tuple[list[float], list[float]]:
        """The length where the rate is zero, and the rate where the acceleration is zero,
        strictly inside a piece (the piece's cubic, quadratic and linear laws)."""
        lengths: list[float] = []
        rates: list[float] = []
        ends = self.breaks()[1:].tolist()
        for x0, v0, a0, j, s0, end in zip(
            self.length.tolist(),
            self.rate.tolist(),
            self.accel.tolist(),
            self.jerk.tolist(),
            self.starts.tolist(),
            ends,
            strict=True,
        ):
            span = end - s0
            if j != 0.0:
                disc = a0 * a0 - 2.0 * j * v0  # v0 + a0 u + j u^2 / 2 = 0
                roots = (
                    []
                    if disc < 0.0
                    else [(-a0 + r) / j for r in (-math.sqrt(disc), math.sqrt(disc))]
                )
                u_peak = -a0 / j
                if 0.0 < u_peak < span:
                    rates.append(v0 + a0 * u_peak + j * u_peak * u_peak / 2)
            else:
                roots = [-v0 / a0] if a0 != 0.0 else []
            for u in roots:
                if 0.0 < u < span:
                    lengths.append(x0 + v0 * u + a0 * u * u / 2 + j * u**3 / 6)
        return lengths, rates


_INTERIOR = np.arange(1.0, 8.0)  # interior samples of np.linspace(s, e, 9), in steps


def _scurve_pieces(v_a: float, v_b: float, accel: float, jerk: float) -> list[tuple[float, float]]:
    """(duration, jerk) pieces of one speed change."""
    dv = v_b - v_a
    if dv == 0.0:
        return []
    sgn = 1.0 if dv > 0 else -1.0
    mag = abs(dv)
    if mag >= accel * accel / jerk:
        tj = accel / jerk
        return [(tj, sgn * jerk), (mag / accel - tj, 0.0), (tj, -sgn * jerk)]
    tj = math.sqrt(mag / jerk)
    return [(tj, sgn * jerk), (tj, -sgn * jerk)]


def plan_hoist(
    l0: float,
    rate0: float,
    target: float | None,
    max_rate: float,
    max_accel: float,
    max_jerk: float,
) -> HoistProfile:
    """Time-optimal jerk-limited rope profile from ``(l0, rate0)`` (zero acceleration) to rest.

    ``target=None`` stops the rope as soon as possible wherever it ends.
    """

    def dur(dv: np.ndarray) -> np.ndarray:
        return scurve_duration(dv, max_accel, max_jerk)

    def dur1(dv: float) -> float:  # scurve_duration at one value
        dv = abs(dv)
        if dv >= max_accel * max_accel / max_jerk:
            return dv / max_accel + max_accel / max_jerk
        return 2.0 * math.sqrt(dv / max_jerk)

    if target is None:
        vel, tc = 0.0, 0.0
        pieces = _scurve_pieces(rate0, 0.0, max_accel, max_jerk)
    else:
        vel, tc, _ = choose_cruise(rate0, target - l0, max_rate, dur, dur1=dur1)
        pieces = _scurve_pieces(rate0, vel, max_accel, max_jerk)
        if tc > 0.0:
            pieces.append((tc, 0.0))
        pieces += _scurve_pieces(vel, 0.0, max_accel, max_jerk)
    pieces = [p for p in pieces if p[0] > 1e-12]
    starts, ls, vs, acs, js = [], [], [], [], []
    t, x, v, a = 0.0, l0, rate0, 0.0
    for d, j in pieces:
        starts.append(t)
        ls.append(x)
        vs.append(v)
        acs.append(a)
        js.append(j)
        x += v * d + a * d * d / 2 + j * d**3 / 6
        v += a * d + j * d * d / 2
        a += j * d
        t += d
    final = x if target is None else float(target)
    return HoistProfile(
        np.array(starts), np.array(ls), np.array(vs), np.array(acs), np.array(js), t, final
    )
