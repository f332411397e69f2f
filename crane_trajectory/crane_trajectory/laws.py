r"""Sway-angle laws for one speed change (paper 001, Sections III and IV), re-derived.

Notation follows paper 001: :math:`m_1` is the mass that carries the suspension point (the
trolley for the x axis; gantry plus trolley for the y axis), :math:`m_2` the load,
:math:`M = m_1 + m_2`, :math:`L` the rope. :math:`\varphi` ("alpha" in the paper) is the
*lag* angle: positive when the suspension point is ahead (+x) of the load, so a positive
speed change has :math:`\varphi \ge 0`. The contract angle of docs/design.md §4 (+ when the
load is at +x of the suspension point) is :math:`-\varphi`.

Model and force (paper Eqs. (1), (11), corrected)
-------------------------------------------------
Small angles: :math:`s_1 = s_2 + L\varphi` and :math:`F = m_1\ddot s_1 + m_2\ddot s_2`. The
load is pulled by the rope tension :math:`m_2(g - \ddot L)`, so
:math:`\ddot s_2 = (g - \ddot L)\varphi` (Eq. (1) has :math:`g\varphi`, right only for a
still or steadily moving rope), hence

.. math::

    F = M g\varphi + m_1(L\ddot\varphi + 2\dot L\dot\varphi) - m_2\ddot L\varphi .

Eq. (12) lines 1 and 3 miss :math:`m_1 g\varphi` and the factor 2 on :math:`v_L`. With
:math:`L` constant, :math:`F = c(\varphi + \lambda\ddot\varphi)`, :math:`c = Mg`,
:math:`\lambda = m_1 L / (M g)` [s^2] (Eq. (19)). A trolley-acceleration limit has the same
form, :math:`\ddot s_1 = g(\varphi + (L/g)\ddot\varphi)`: the laws below are designed for a
generic *channel* :math:`c(\varphi + \lambda\ddot\varphi)` with peak :math:`P` and rate
:math:`R`; the load's speed changes by :math:`\int (g - \ddot L)\varphi\,dt`. (The planner
then replaces the small-angle relations by the exact nonlinear ones,
:mod:`crane_trajectory.exact`.)

A speed change is rise - hold - fall: :math:`\varphi = \varphi_p\,r(t)` rises from 0 to
the peak :math:`\varphi_p = P/c` in :math:`T_r` (``RiseShape``), holds for :math:`t_h`
(force exactly :math:`P`), and falls by the time-reversed rise. Both rises are
point-symmetric, :math:`r(T_r - \tau) = 1 - r(\tau)`, so
:math:`\Delta v = g\varphi_p (T_r + t_h)` and the displacement is
:math:`T(v_a + v_b)/2`.

Harmonic law (Section III)
--------------------------
:math:`r = (1 - \cos(t/T_G))/2`, :math:`T_r = \pi T_G`. Then
:math:`F/c = \varphi_p[1 + (\lambda/T_G^2 - 1)\cos(t/T_G)]/2`; keeping
:math:`0 \le F \le P` needs :math:`|\lambda/T_G^2 - 1| \le 1`, i.e. Eq. (8)
:math:`T_G \ge \sqrt{\lambda/2} = \sqrt{m_1 L/(2 g M)}` (the sign condition alone gives it).
At :math:`t = \pi T_G` the force is :math:`2a(m_1+m_2) - a m_1 L/(g T_G^2)` (Eq. (13) line 3
corrected, :math:`a = g\varphi_p/2`). Eq. (7) holds only for :math:`t_h = 0`. The law steps
the force (by :math:`c\lambda\ddot\varphi`) at both ends of each rise and cannot honour a
force-rate limit: it is the reference law.

Jerk-limited law (Section IV)
-----------------------------
The *third* derivative (Eq. (16) says second, wrongly) is rectangular. First half of the rise
(:math:`0 \le t \le T_h = 2t_{11} + t_{12}`): :math:`\dddot\varphi = +J, 0, -J` on
:math:`t_{11}, t_{12}, t_{11}`; second half: the point mirror (:math:`-J, 0, +J`).
Integrating (Eq. (17)) gives at :math:`t_{11}+t_{12}` (Eq. (18) middle line, corrected: the
printed one drops :math:`t_{11}^2 t_{12}/2`)

.. math::

    \varphi = J\big(\tfrac{t_{11}^3}{6} + \tfrac{t_{11}^2 t_{12}}{2}
              + \tfrac{t_{11}t_{12}^2}{2}\big),\quad \ddot\varphi = J t_{11},
    \qquad \varphi(T_h) = J h,\ h = t_{11}^3 + \tfrac32 t_{11}^2 t_{12}
              + \tfrac12 t_{11}t_{12}^2 .

Conditions (20): :math:`F(t_{11}+t_{12}) = P`, :math:`\varphi(T_h) = \varphi_p/2`,
:math:`F'(t_{11}) = R`. Equating the first two (divided by :math:`cJt_{11}`) gives, instead
of the printed (22),

.. math::

    11 t_{11}^2 + 15 t_{11} t_{12} + 3 t_{12}^2 = 6\lambda
    \;\Rightarrow\; t_{12} = \big(-15 t_{11} + \sqrt{93 t_{11}^2 + 72\lambda}\big)/6,

valid for :math:`t_{11} \le \sqrt{6\lambda/11}` (beyond it :math:`t_{12} = 0`, and the peak
at :math:`t_{11}` stays below :math:`P` because :math:`t_{11}^2 \ge 6\lambda/11`). Then
:math:`J = \varphi_p/(2h)`, and (25) becomes the rate condition. The force rate on the six
pieces is :math:`cJ(\dot\varphi/J + \lambda\sigma)`, :math:`\sigma \in \{1,0,-1\}`, so its
largest magnitude is :math:`cJ\rho` with

.. math::

    \rho = \max\big(\lambda + \tfrac{t_{11}^2}{2},\ \tfrac{t_{11}^2}{2} + t_{11}t_{12},\
             |t_{11}^2/2 + t_{11}t_{12} - \lambda|,\ |t_{11}^2 + t_{11}t_{12} - \lambda|\big)

(the first term is (20) line 3; the others can win when :math:`t_{11}^2 > 4\lambda`).
:math:`t_{11}` is the smallest value with :math:`\varphi_p\rho/(2h) \le R/c`, a scalar root
(replacing the iteration (24)), but at least :math:`\sqrt{18\lambda/217}`, where
:math:`T_h = 2t_{11} + t_{12}` is shortest (:math:`1.344\sqrt\lambda`; a shorter
:math:`t_{11}` would be steeper *and* slower). On the first half :math:`F` rises
monotonically to :math:`P` at :math:`t_{11}+t_{12}` (on the third piece
:math:`F' = c(\dot\varphi - \lambda J) < 0` since :math:`\lambda > t_{11}^2 + t_{11}t_{12}`
by (22)) and falls to :math:`P/2` at :math:`T_h`; by the point symmetry
:math:`F(2T_h - s) = P - F(s)`, so :math:`0 \le F \le P` everywhere: no overshoot and no sign
change (the printed chain overshoots by about 7 % and changes sign). A short speed change
(no hold) uses the rate-active design with the smaller peak that gives
:math:`g\varphi_p T_r = |\Delta v|`.

Several channels (force and trolley acceleration) are served by one shape: the shape uses the
largest :math:`\lambda` (then :math:`\varphi + \lambda_k\ddot\varphi` of every smaller
:math:`\lambda_k` stays in :math:`[0, \varphi_p]`: on the first half
:math:`\ddot\varphi \ge 0`, on the second it is :math:`\le 0`), the smallest peak, and a
:math:`t_{11}` that satisfies every rate.

Bounds
------
Impulse bound: :math:`T \ge M|\Delta v|/F_{max}`. Time-optimal sway-free bound (defined
here): with :math:`\omega^2 = 1/\lambda` (force-driven pendulum, constant rope), a speed
change is sway-free iff :math:`\int_0^T F e^{i\omega t}dt = 0`. Writing
:math:`F = F_{max} - G` with :math:`G \ge 0` and :math:`\int G = F_{max}T - M|\Delta v|`,
:math:`|\int G e^{i\omega t}| \le \int G` gives the necessary condition

.. math::

    T - T_{imp} \ge \tfrac{2}{\omega}\,|\sin(\omega T / 2)|,

whose smallest root :math:`T^*` bounds every sway-free change with :math:`|F| \le F_{max}`
(of either sign). The same bound with the acceleration channel (:math:`T_{imp} =
|\Delta v|/a_{max}`, :math:`\omega^2 = g/L`) holds too; the larger of the two is reported.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "Channel",
    "acceleration_channel",
    "force_channel",
    "HarmonicShape",
    "JerkLimitedShape",
    "SpeedChangeDesign",
    "design_harmonic",
    "design_jerk_limited",
    "design_speed_change",
    "SpeedChangeDesigner",
    "force_linear",
    "impulse_bound",
    "jerk_rate_factor",
    "jerk_t12",
    "sway_free_bound",
]

LAWS = ("jerk_limited", "harmonic")


# ----------------------------------------------------------------------------- shapes


@dataclass(frozen=True)
class JerkLimitedShape:
    """Normalized jerk-limited rise :math:`r(\\tau)`, 0 -> 1 over ``duration``.

    Six pieces of durations ``(t11, t12, t11, t11, t12, t11)`` [s] with third derivative
    ``J * (+1, 0, -1, -1, 0, +1)``, ``J = 1 / (2 h)``.
    """

    t11: float
    t12: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t11) and self.t11 > 0.0):
            raise ValueError(f"t11={self.t11!r} must be finite and > 0 s")
        if not (math.isfinite(self.t12) and self.t12 >= 0.0):
            raise ValueError(f"t12={self.t12!r} must be finite and >= 0 s")
        # the evaluation tables are built on first use: the planner's root finding creates
        # many shapes that are only ever used through SpeedChangeDesign
        object.__setattr__(self, "_cache", None)

    @property
    def h(self) -> float:
        """:math:`h = t_{11}^3 + 3 t_{11}^2 t_{12}/2 + t_{11} t_{12}^2 / 2` [s^3]."""
        a, b = self.t11, self.t12
        return a**3 + 1.5 * a * a * b + 0.5 * a * b * b

    @property
    def jerk(self) -> float:
        """Third-derivative amplitude of the unit rise, ``1/(2h)`` [1/s^3]."""
        return 0.5 / self.h

    @property
    def half(self) -> float:
        """:math:`T_h = 2 t_{11} + t_{12}` [s]."""
        return 2.0 * self.t11 + self.t12

    @property
    def duration(self) -> float:
        """Rise time :math:`T_r = 2 T_h` [s]."""
        return 2.0 * self.half

    def breaks(self) -> np.ndarray:
        """Piece boundaries in local time, from 0 to ``duration`` (7 values)."""
        a, b = self.t11, self.t12
        return np.cumsum([0.0, a, b, a, a, b, a])

    def design_pieces(self) -> tuple[list[float], tuple[list[float], ...], tuple[list[float], ...]]:
        """Constant-jerk pieces of a rise-hold-fall built on this shape, for
        :class:`SpeedChangeDesign` (cached; plain floats; zero-length pieces left out):
        the local start times of the rise's pieces (the fall's are the same from its own
        start), and the columns ``(jerk, r, r', r'')`` at the start of every piece, rise
        then fall, with and without a hold piece in between.

        In closed form: with :math:`a = t_{11}, b = t_{12}` the rise passes
        :math:`(Ja^3/6, Ja^2/2, Ja)` after :math:`a`, :math:`(J(a^3/6 + a^2b/2 + ab^2/2),
        J(a^2/2 + ab), Ja)` after :math:`a + b` and :math:`(1/2, J(a^2 + ab), 0)` at
        :math:`T_h` (:math:`Jh = 1/2`); its second half is the point mirror
        :math:`(1 - r, r', -r'')`, the fall the time reversal :math:`(1 - r, -r', -r'')`.
        """
        got = self.__dict__.get("_pieces")
        if got is None:
            a, b, j = self.t11, self.t12, self.jerk
            ja = j * a
            r1_a = 0.5 * ja * a
            r0_a = r1_a * a / 3.0
            r1_ab = r1_a + ja * b
            r0_ab = r0_a + (r1_a + 0.5 * ja * b) * b
            r1_h = r1_ab + r1_a
            ab = a + b
            # plain list literals: a design is made for every kappa the sweeps try
            if b == 0.0:  # no constant-acceleration pieces
                starts = [0.0, ab, ab + a, ab + a + a + b]
                rise = ([j, -j, -j, j], [0.0, r0_ab, 0.5, 1.0 - r0_a], [0.0, r1_ab, r1_h, r1_a])
                r2 = [0.0, ja, 0.0, -ja]
            else:
                starts = [0.0, a, ab, ab + a, ab + a + a, ab + a + a + b]
                rise = (
                    [j, 0.0, -j, -j, 0.0, j],
                    [0.0, r0_a, r0_ab, 0.5, 1.0 - r0_ab, 1.0 - r0_a],
                    [0.0, r1_a, r1_ab, r1_h, r1_ab, r1_a],
                )
                r2 = [0.0, ja, ja, 0.0, -ja, -ja]
            jerk, r0, r1 = rise
            fall = ([-x for x in jerk], [1.0 - x for x in r0], [-x for x in r1], [-x for x in r2])
            got = (
                starts,
                (
                    jerk + [0.0] + fall[0],
                    r0 + [1.0] + fall[1],
                    r1 + [0.0] + fall[2],
                    r2 + [0.0] + fall[3],
                ),
                (jerk + fall[0], r0 + fall[1], r1 + fall[2], r2 + fall[3]),
            )
            object.__setattr__(self, "_pieces", got)
        return got

    def _build_tables(self) -> tuple[np.ndarray, ...]:
        starts = self.breaks()[:-1]
        dur = np.diff(self.breaks())
        sig = np.array([1.0, 0.0, -1.0, -1.0, 0.0, 1.0]) * self.jerk
        r0 = np.zeros(6)
        r1 = np.zeros(6)
        r2 = np.zeros(6)
        for k in range(5):
            d, j = dur[k], sig[k]
            r0[k + 1] = r0[k] + r1[k] * d + r2[k] * d * d / 2 + j * d**3 / 6
            r1[k + 1] = r1[k] + r2[k] * d + j * d * d / 2
            r2[k + 1] = r2[k] + j * d
        return starts, sig, r0, r1, r2

    def evaluate(self, tau: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(r, r', r'', r''')`` at local times ``tau`` [s] (0 before, 1 after the rise)."""
        tau = np.asarray(tau, dtype=float)
        if self._cache is None:  # type: ignore[attr-defined]
            object.__setattr__(self, "_cache", self._build_tables())
        starts, sig, r0, r1, r2 = self._cache  # type: ignore[attr-defined]
        k = np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, 5)
        u = tau - starts[k]
        j = sig[k]
        p2 = r2[k] + j * u
        p1 = r1[k] + r2[k] * u + j * u * u / 2
        p0 = r0[k] + r1[k] * u + r2[k] * u * u / 2 + j * u**3 / 6
        before = tau <= 0.0
        after = tau >= self.duration
        z = np.zeros_like(tau)
        r = np.where(before, 0.0, np.where(after, 1.0, p0))
        return (
            r,
            np.where(before | after, z, p1),
            np.where(before | after, z, p2),
            np.where(before | after, z, j),
        )


@dataclass(frozen=True)
class HarmonicShape:
    """Normalized harmonic rise :math:`r = (1 - \\cos(\\tau/T_G))/2`, ``duration = pi T_G``."""

    time_constant: float  # T_G [s]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_constant) and self.time_constant > 0.0):
            raise ValueError(f"time_constant={self.time_constant!r} must be finite and > 0 s")

    @property
    def duration(self) -> float:
        """Rise time :math:`\\pi T_G` [s]."""
        return math.pi * self.time_constant

    def breaks(self) -> np.ndarray:
        """Piece boundaries in local time (the rise is one analytic piece)."""
        return np.array([0.0, self.duration])

    def evaluate(self, tau: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(r, r', r'', r''')`` at local times ``tau`` [s] (0 before, 1 after the rise)."""
        tau = np.asarray(tau, dtype=float)
        w = 1.0 / self.time_constant
        ph = np.clip(tau, 0.0, self.duration) * w
        inside = (tau > 0.0) & (tau < self.duration)
        c, s = np.cos(ph), np.sin(ph)
        r = np.where(tau <= 0.0, 0.0, np.where(tau >= self.duration, 1.0, 0.5 * (1.0 - c)))
        return (
            r,
            np.where(inside, 0.5 * w * s, 0.0),
            np.where(inside, 0.5 * w * w * c, 0.0),
            np.where(inside, -0.5 * w**3 * s, 0.0),
        )


RiseShape = JerkLimitedShape | HarmonicShape


# ----------------------------------------------------------------------------- channels


@dataclass(frozen=True)
class Channel:
    """One constrained quantity :math:`q = c(\\varphi + \\lambda\\ddot\\varphi)`.

    Attributes
    ----------
    gain
        :math:`c` [unit/rad]: ``M g`` for the force [N/rad], ``g`` for the acceleration.
    lam
        :math:`\\lambda` [s^2]: ``m1 L / (M g)`` for the force, ``L / g`` for acceleration.
    peak
        Limit on :math:`|q|` (``F_max`` [N] or ``a_max`` [m/s^2]); ``inf`` for none.
    rate
        Limit on :math:`|\\dot q|` (``F'_max`` [N/s] or jerk [m/s^3]); ``inf`` for none.
    """

    gain: float
    lam: float
    peak: float
    rate: float = math.inf

    def __post_init__(self) -> None:
        for name in ("gain", "lam", "peak", "rate"):
            v = getattr(self, name)
            if math.isnan(v) or v <= 0.0:
                raise ValueError(f"Channel.{name}={v!r} must be > 0 (inf allowed for limits)")
        if not math.isfinite(self.gain) or not math.isfinite(self.lam):
            raise ValueError(f"Channel gain={self.gain!r} and lam={self.lam!r} must be finite")


def force_channel(
    m1: float, m2: float, rope: float, gravity: float, f_max: float, f_rate: float
) -> Channel:
    """Force channel of paper 001: ``c = (m1+m2) g``, ``lambda = m1 L / ((m1+m2) g)``."""
    big_m = m1 + m2
    return Channel(big_m * gravity, m1 * rope / (big_m * gravity), f_max, f_rate)


def acceleration_channel(
    rope: float, gravity: float, a_max: float, j_max: float = math.inf
) -> Channel:
    """Suspension-point acceleration channel: ``c = g``, ``lambda = L / g``."""
    return Channel(gravity, rope / gravity, a_max, j_max)


# ----------------------------------------------------------------------------- jerk law


def jerk_t12(t11: float, lam: float) -> float:
    """Corrected Eq. (26): :math:`t_{12} = (-15t_{11} + \\sqrt{93t_{11}^2 + 72\\lambda})/6`.

    Clipped at 0 for :math:`t_{11} > \\sqrt{6\\lambda/11}`.
    """
    return max(0.0, (-15.0 * t11 + math.sqrt(93.0 * t11 * t11 + 72.0 * lam)) / 6.0)


def jerk_rate_factor(t11: float, t12: float, lam: float) -> float:
    """:math:`\\rho` [s^2]: the largest :math:`|\\dot\\varphi/J + \\lambda\\sigma|` on the rise."""
    a2 = 0.5 * t11 * t11
    p = t11 * t12
    return max(lam + a2, a2 + p, abs(a2 + p - lam), abs(2 * a2 + p - lam))


def _shape_for(t11: float, lam_shape: float) -> JerkLimitedShape:
    return JerkLimitedShape(t11, jerk_t12(t11, lam_shape))


def _rate_terms(channels: tuple[Channel, ...]) -> tuple[tuple[float, float, float], ...]:
    """``(c/R, lambda)`` of every channel with a finite rate limit (hot-loop form)."""
    return tuple((ch.gain / ch.rate, ch.lam, 0.0) for ch in channels if math.isfinite(ch.rate))


def _unit_rate(
    t11: float, lam_shape: float, terms: tuple[tuple[float, float, float], ...]
) -> tuple[float, float, float, float]:
    """``(w, dw/dt11, T_r, dT_r/dt11)`` of a unit-peak rise; ``w = max_k c_k J rho_k / R_k``.

    Plain floats for speed. The slopes (of the active branch of every ``max``/``abs``) let
    the root finders below take Newton steps.
    """
    q = math.sqrt(93.0 * t11 * t11 + 72.0 * lam_shape)
    t12 = (-15.0 * t11 + q) / 6.0
    if t12 < 0.0:
        t12, d12 = 0.0, 0.0
    else:
        d12 = (-15.0 + 93.0 * t11 / q) / 6.0
    h = t11**3 + 1.5 * t11 * t11 * t12 + 0.5 * t11 * t12 * t12
    dh = (
        3.0 * t11 * t11
        + 3.0 * t11 * t12
        + 1.5 * t11 * t11 * d12
        + 0.5 * t12 * t12
        + t11 * t12 * d12
    )
    jerk = 0.5 / h
    djerk = -jerk * dh / h
    a2 = 0.5 * t11 * t11
    p = t11 * t12
    dp = t12 + t11 * d12
    worst, dworst = 0.0, 0.0
    for cr, lam, _ in terms:
        # rho = max of four candidates (the first of equal ones), with its slope (a2' = t11)
        rho, drho = lam + a2, t11
        if a2 + p > rho:
            rho, drho = a2 + p, t11 + dp
        m3 = a2 + p - lam
        if abs(m3) > rho:
            rho, drho = abs(m3), math.copysign(t11 + dp, m3)
        m4 = 2.0 * a2 + p - lam
        if abs(m4) > rho:
            rho, drho = abs(m4), math.copysign(2.0 * t11 + dp, m4)
        val = cr * jerk * rho
        if val > worst:
            worst, dworst = val, cr * (djerk * rho + jerk * drho)
    return worst, dworst, 2.0 * (2.0 * t11 + t12), 2.0 * (2.0 + d12)


# T_h = 2 t11 + t12(t11) is smallest at t11 = sqrt(18 lambda / 217) (d T_h / d t11 = 0 with
# the corrected t12): a shorter t11 would be slower as well as steeper, so it is the floor.
_T11_OPT_FRACTION = math.sqrt(18.0 / 217.0)

_Slope = Callable[[float], tuple[float, float]]


def _increasing_root(fun: _Slope, lo: float, hi: float, x: float) -> float:
    """Root of an increasing ``fun`` with ``fun(lo) < 0 <= fun(hi)``, from ``x`` (``hi`` may
    be ``inf``: then the bracket grows until its upper end is found).

    ``fun(x)`` returns ``(value, slope)``. Newton steps kept inside the shrinking bracket (a
    bisection step whenever a step would leave it), to full double precision: as safe as
    brentq, with a few evaluations instead of brentq's ten or more (these roots are taken
    in the planner's inner loop).
    """

    def inside(lo: float, hi: float) -> float:  # bisection, or growth with no upper end
        if hi == math.inf:
            if lo > 1e6:
                raise ValueError("no jerk-limited rise meets the limits (t11 > 1e6 s)")
            return 2.0 * lo
        return 0.5 * (lo + hi)

    if not lo < x < hi:
        x = inside(lo, hi)
    for _ in range(200):
        f, df = fun(x)
        if f == 0.0:
            return x
        if f < 0.0:
            lo = x
        else:
            hi = x
        nx = x - f / df if df > 0.0 else math.nan
        if abs(nx - x) <= 4e-16 * abs(x):  # converged to rounding (False for NaN)
            return nx
        if not lo < nx < hi:  # also catches a NaN step
            nx = inside(lo, hi)
            if hi - lo <= 4e-16 * abs(hi):
                return nx
        x = nx
    return x


def _bracket_root(
    fun: _Slope, lo: float, hi: float, f_lo: float, guess: float | None = None
) -> float:
    """Grow ``hi`` until ``fun(hi) >= 0`` (``fun`` increasing, ``fun(lo) = f_lo < 0``), then
    the root from ``guess`` (default: the secant point). A guess with ``fun(guess) >= 0``
    is itself the upper end."""
    if guess is not None and lo < guess:
        # start from the Newton step off the guess; the guess bounds the root on one side
        f_g, df_g = fun(guess)
        if f_g == 0.0:
            return guess
        if f_g > 0.0:
            hi = guess
        else:
            lo, hi = guess, math.inf
        return _increasing_root(fun, lo, hi, guess - f_g / df_g if df_g > 0.0 else guess)
    f_hi = fun(hi)[0]
    while f_hi < 0.0:
        lo, f_lo = hi, f_hi
        hi *= 2.0
        if hi > 1e6:
            raise ValueError("no jerk-limited rise meets the limits (t11 > 1e6 s)")
        f_hi = fun(hi)[0]
    if f_hi == 0.0:
        return hi
    if guess is None or not lo < guess < hi:
        guess = lo - f_lo * (hi - lo) / (f_hi - f_lo)
    return _increasing_root(fun, lo, hi, guess)


def design_jerk_limited(
    peak: float, lam_shape: float, channels: tuple[Channel, ...]
) -> JerkLimitedShape:
    """Fastest jerk-limited rise to ``peak`` [rad] meeting every channel's rate limit.

    Parameters
    ----------
    peak
        :math:`\\varphi_p` [rad], > 0.
    lam_shape
        :math:`\\lambda` of the shape [s^2] (the largest channel lambda, possibly inflated).
    channels
        The channels whose rate limits apply (their own :math:`\\lambda` is used for
        :math:`\\rho`).
    """
    terms = _rate_terms(channels)
    lo = _T11_OPT_FRACTION * math.sqrt(lam_shape)
    w_lo = _unit_rate(lo, lam_shape, terms)[0]
    if peak * w_lo <= 1.0:
        return _shape_for(lo, lam_shape)

    # the required rate peak * rho / (2h) falls monotonically with t11
    def fun(t: float) -> tuple[float, float]:
        w, dw, _, _ = _unit_rate(t, lam_shape, terms)
        return 1.0 - peak * w, -peak * dw

    t11 = _bracket_root(
        fun, lo, math.sqrt(lam_shape), 1.0 - peak * w_lo, _full_guess(peak, lam_shape, terms)
    )
    return _shape_for(t11, lam_shape)


def _full_guess(
    peak: float, lam_shape: float, terms: tuple[tuple[float, float, float], ...]
) -> float:
    """Start for the root of :func:`design_jerk_limited`: per rate term, the t11 where
    ``peak c J (lambda + t11^2 / 2) / R = 1`` (the usual binding part of rho, with the term's
    lambda taken equal to the shape's), from the universal curve of ``_GUESS_TAU``."""
    root = math.sqrt(lam_shape)
    best = 0.0
    for cr, _, _ in terms:
        # in tau = t11 / sqrt(lambda): (1 + tau^2 / 2) / h(tau) = 2 sqrt(lambda) / (peak c)
        best = max(best, _interp(2.0 * root / (peak * cr), _GUESS_G, _GUESS_TAU))
    return best * root


def _guess_curve() -> tuple[list[float], list[float]]:
    tau = np.geomspace(_T11_OPT_FRACTION, 64.0, 256)
    t12 = np.maximum(0.0, (-15.0 * tau + np.sqrt(93.0 * tau * tau + 72.0)) / 6.0)
    h = tau**3 + 1.5 * tau * tau * t12 + 0.5 * tau * t12 * t12
    g = np.minimum.accumulate((1.0 + 0.5 * tau * tau) / h)  # decreasing in tau
    return g[::-1].tolist(), tau[::-1].tolist()  # increasing g, for the interpolation


_GUESS_G, _GUESS_TAU = _guess_curve()


def _short_gap(
    dv: float,
    lam_shape: float,
    gravity: float,
    peak_max: float,
    terms: tuple[tuple[float, float, float], ...],
) -> _Slope:
    """``t11 -> (g peak(t11) T_r(t11) - dv, slope)``: the speed change of the fastest rise
    with that ``t11`` (rate-active peak, at most ``peak_max``) minus the one wanted."""

    def gap(t11: float) -> tuple[float, float]:
        worst, dworst, t_r, dt_r = _unit_rate(t11, lam_shape, terms)
        if worst == 0.0 or 1.0 / worst > peak_max:
            return gravity * peak_max * t_r - dv, gravity * peak_max * dt_r
        peak = 1.0 / worst
        return gravity * peak * t_r - dv, gravity * (peak * dt_r - dworst * peak * peak * t_r)

    return gap


def _short_jerk(
    dv: float,
    lam_shape: float,
    gravity: float,
    peak_max: float,
    channels: tuple[Channel, ...],
    t11_guess: float | None = None,
) -> tuple[JerkLimitedShape, float]:
    """Rate-active rise for a speed change ``|dv|`` below the full-peak one (no hold).

    ``t11_guess`` only speeds up the root; the result does not depend on it.
    """
    gap = _short_gap(dv, lam_shape, gravity, peak_max, _rate_terms(channels))
    lo = _T11_OPT_FRACTION * math.sqrt(lam_shape)
    g_lo = gap(lo)[0]
    if g_lo >= 0.0:  # even the fastest shape needs less than peak_max: amplitude-scale it
        sh = _shape_for(lo, lam_shape)
        return sh, dv / (gravity * sh.duration)
    t11 = _bracket_root(gap, lo, math.sqrt(lam_shape), g_lo, t11_guess)
    sh = _shape_for(t11, lam_shape)
    return sh, dv / (gravity * sh.duration)


# ----------------------------------------------------------------------------- harmonic


def design_harmonic(lam_shape: float) -> HarmonicShape:
    """Eq. (8): :math:`T_G = \\sqrt{\\lambda/2}` (the fastest with :math:`0 \\le F \\le P`)."""
    return HarmonicShape(math.sqrt(0.5 * lam_shape))


# ----------------------------------------------------------------------------- speed change


@dataclass(frozen=True)
class SpeedChangeDesign:
    """A designed speed change: rise shape, peak lag angle and hold.

    ``peak`` [rad] >= 0 is the magnitude; the direction is the sign of the speed change.
    ``duration = 2 * shape.duration + hold`` [s]; linear speed change
    ``g * peak * (shape.duration + hold)`` [m/s]. :meth:`unit` evaluates the unit
    rise-hold-fall :math:`u(\\tau)` (peak 1) and its derivatives.
    """

    shape: RiseShape
    peak: float
    hold: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hold) and self.hold >= -1e-12):
            raise ValueError(f"hold={self.hold!r} s must be finite and >= 0")
        if self.hold < 0.0:
            object.__setattr__(self, "hold", 0.0)
        # Plain-float tables: the planner designs a few changes per exact sweep, so the
        # construction is kept free of small numpy calls (arrays are made on first unit()).
        table = None
        shape_duration = self.shape.duration
        if isinstance(self.shape, JerkLimitedShape):
            # 13 constant-jerk pieces: rise, hold, fall (the fall is the time-reversed rise);
            # the hold (or the peak) is exactly (1, 0, 0): no round-off drift there
            local, with_hold, without = self.shape.design_pieces()
            if self.hold > 0.0:
                off = shape_duration + self.hold
                starts = [*local, shape_duration, *(off + x for x in local)]
                table = (starts, *with_hold)
            else:
                table = ([*local, *(shape_duration + x for x in local)], *without)
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_arrays", None)
        object.__setattr__(self, "_duration", 2.0 * shape_duration + self.hold)
        object.__setattr__(self, "_breaks", None)

    @property
    def duration(self) -> float:
        return self._duration  # type: ignore[attr-defined]

    @property
    def cubic_pieces(
        self,
    ) -> tuple[list[float], list[float], list[float], list[float], list[float]] | None:
        """The unit profile as constant-jerk pieces ``(starts, jerk, r, r', r'')`` (local
        start times and the values there; plain lists), or ``None`` for the harmonic law."""
        return self._table  # type: ignore[attr-defined]

    def breaks(self) -> np.ndarray:
        """Piece boundaries of the unit profile in local time, 0 .. duration."""
        return np.array(self.break_list())

    def break_list(self) -> list[float]:
        """:meth:`breaks` as a plain list (cached)."""
        out = self._breaks  # type: ignore[attr-defined]
        if out is None:
            if isinstance(self.shape, JerkLimitedShape):
                local = [0.0]
                for d in (self.shape.t11, self.shape.t12, self.shape.t11) * 2:
                    local.append(local[-1] + d)
            else:
                local = [0.0, self.shape.duration]
            off = self.shape.duration + self.hold
            out = local + [off + x for x in local]
            object.__setattr__(self, "_breaks", out)
        return out

    def unit_at(self, tau: float) -> tuple[float, float, float, float]:
        """:meth:`unit` at one local time (plain floats)."""
        total = self.duration
        if not 0.0 < tau < total:
            return 0.0, 0.0, 0.0, 0.0
        table = self._table  # type: ignore[attr-defined]
        if table is not None:
            starts, sig, r0, r1, r2 = table
            k = min(max(bisect.bisect_right(starts, tau) - 1, 0), len(starts) - 1)
            u = tau - starts[k]
            j = sig[k]
            return (
                r0[k] + (r1[k] + (0.5 * r2[k] + j * u / 6.0) * u) * u,
                r1[k] + (r2[k] + 0.5 * j * u) * u,
                r2[k] + j * u,
                j,
            )
        tr = self.shape.duration
        w = math.pi / tr
        fall = tau > tr + self.hold
        ph = min(max(total - tau if fall else tau, 0.0), tr) * w
        c, s = math.cos(ph), math.sin(ph)
        if not (tau < tr or fall):
            return 1.0, 0.0, 0.0, 0.0
        sgn = -1.0 if fall else 1.0
        return 0.5 * (1.0 - c), 0.5 * w * s * sgn, 0.5 * w * w * c, -0.5 * w**3 * s * sgn

    def unit(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Unit rise-hold-fall and its first three derivatives at local times ``tau`` [s]."""
        tau = np.asarray(tau, dtype=float)
        total = self.duration
        inside = (tau > 0.0) & (tau < total)
        table = self._table  # type: ignore[attr-defined]
        if table is not None:
            if self._arrays is None:  # type: ignore[attr-defined]
                object.__setattr__(self, "_arrays", tuple(np.array(v) for v in table))
            starts, sig, r0, r1, r2 = self._arrays  # type: ignore[attr-defined]
            k = np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, len(starts) - 1)
            u = np.clip(tau, 0.0, total) - starts[k]
            j = sig[k]
            p2 = r2[k] + j * u
            p1 = r1[k] + (r2[k] + 0.5 * j * u) * u
            p0 = r0[k] + (r1[k] + (0.5 * r2[k] + j * u / 6.0) * u) * u
            return (
                np.where(inside, p0, 0.0),
                np.where(inside, p1, 0.0),
                np.where(inside, p2, 0.0),
                np.where(inside, j, 0.0),
            )
        tr = self.shape.duration
        w = math.pi / tr
        fall = tau > tr + self.hold
        ph = np.clip(np.where(fall, total - tau, tau), 0.0, tr) * w
        c, s = np.cos(ph), np.sin(ph)
        sgn = np.where(fall, -1.0, 1.0)
        ramp = inside & ((tau < tr) | fall)
        return (
            np.where(inside, 0.5 * (1.0 - c), 0.0),
            np.where(ramp, 0.5 * w * s * sgn, 0.0),
            np.where(ramp, 0.5 * w * w * c, 0.0),
            np.where(ramp, -0.5 * w**3 * s * sgn, 0.0),
        )


def channels_peak(channels: tuple[Channel, ...]) -> float:
    """Largest admissible hold angle :math:`\\min_k P_k / c_k` [rad]."""
    return min(ch.peak / ch.gain for ch in channels)


def design_speed_change(
    dv: float,
    channels: tuple[Channel, ...],
    gravity: float,
    law: str = "jerk_limited",
    lam_shape: float | None = None,
    peak_max: float | None = None,
) -> SpeedChangeDesign:
    """Design the sway-angle law for a speed change of magnitude ``|dv|`` [m/s].

    Parameters
    ----------
    dv
        Speed change [m/s]; only its magnitude is used.
    channels
        Constrained channels (force, acceleration).
    gravity
        g [m/s^2].
    law
        ``"jerk_limited"`` (Section IV, corrected) or ``"harmonic"`` (Section III).
    lam_shape
        Shape lambda [s^2]; default the largest channel lambda.
    peak_max
        Hold angle limit [rad]; default :func:`channels_peak`.
    """
    dv = abs(dv)
    if lam_shape is None:
        lam_shape = max(ch.lam for ch in channels)
    if peak_max is None:
        peak_max = channels_peak(channels)
    if not (peak_max > 0.0 and math.isfinite(peak_max)):
        raise ValueError(f"peak angle {peak_max!r} rad must be finite and > 0")
    if law == "harmonic":
        shape: RiseShape = design_harmonic(lam_shape)
        full = gravity * peak_max * shape.duration
        if dv >= full:
            return SpeedChangeDesign(shape, peak_max, dv / (gravity * peak_max) - shape.duration)
        return SpeedChangeDesign(shape, dv / (gravity * shape.duration), 0.0)
    if law != "jerk_limited":
        raise ValueError(f"law={law!r} must be one of {LAWS}")
    if dv == 0.0:
        return SpeedChangeDesign(_shape_for(math.sqrt(lam_shape), lam_shape), 0.0, 0.0)
    shape = design_jerk_limited(peak_max, lam_shape, channels)
    full = gravity * peak_max * shape.duration
    if dv >= full:
        return SpeedChangeDesign(shape, peak_max, dv / (gravity * peak_max) - shape.duration)
    shape, peak = _short_jerk(dv, lam_shape, gravity, peak_max, channels)
    return SpeedChangeDesign(shape, peak, 0.0)


class SpeedChangeDesigner:
    """Designs speed changes for fixed channels; caches the full-peak shape.

    Parameters
    ----------
    channels, gravity, law, lam_shape, peak_max
        As for :func:`design_speed_change`.
    """

    def __init__(
        self,
        channels: tuple[Channel, ...],
        gravity: float,
        law: str,
        lam_shape: float,
        peak_max: float,
    ) -> None:
        if law not in LAWS:
            raise ValueError(f"law={law!r} must be one of {LAWS}")
        self.channels = channels
        self.gravity = gravity
        self.law = law
        self.lam_shape = lam_shape
        self.peak_max = peak_max
        self.full: RiseShape = (
            design_jerk_limited(peak_max, lam_shape, channels)
            if law == "jerk_limited"
            else design_harmonic(lam_shape)
        )
        self.dv_full = gravity * peak_max * self.full.duration
        self._terms = _rate_terms(channels)
        self._curve: tuple[np.ndarray, np.ndarray] | None = None
        # the same curve as plain lists (dv, duration, t11) for the scalar paths
        self._curve_lists: tuple[list[float], list[float], list[float]] | None = None

    def design(self, dv: float) -> SpeedChangeDesign:
        """Design for ``|dv|`` [m/s] (the full-peak shape is reused for long changes)."""
        dv = abs(dv)
        g, pk = self.gravity, self.peak_max
        if dv >= self.dv_full:
            return SpeedChangeDesign(self.full, pk, dv / (g * pk) - self.full.duration)
        if self.law == "harmonic":
            return SpeedChangeDesign(self.full, dv / (g * self.full.duration), 0.0)
        if self._terms:
            # The sampled curve (dv at t11 = lo first, dv_full last) gives a close start for
            # the (exact) root and, away from its ends, the bracket [lo, full t11]: the same
            # root as _short_jerk, without evaluating the bracket ends.
            dvs, _, t11s = self._lists()
            if dvs[1] * (1.0 + 1e-9) < dv < self.dv_full * (1.0 - 1e-9):
                lam = self.lam_shape
                gap = _short_gap(dv, lam, g, pk, self._terms)
                t11 = _increasing_root(gap, t11s[1], self.full.t11, _interp(dv, dvs, t11s))
                shape = _shape_for(t11, lam)
                return SpeedChangeDesign(shape, dv / (g * shape.duration), 0.0)
        shape, peak = _short_jerk(dv, self.lam_shape, g, pk, self.channels)
        return SpeedChangeDesign(shape, peak, 0.0)

    def duration_at(self, dv: float) -> float:
        """:meth:`duration` at one ``|dv|`` (plain floats; the same value as the array form,
        for the root finders of the cruise choice)."""
        dv = abs(dv)
        if dv == 0.0:
            return 0.0
        if dv >= self.dv_full:
            return dv / (self.gravity * self.peak_max) + self.full.duration
        if self.law == "harmonic" or not self._terms:
            return 2.0 * self.full.duration
        dvs, ts, _ = self._lists()
        return _interp(dv, dvs, ts)

    def _lists(self) -> tuple[list[float], list[float], list[float]]:
        if self._curve_lists is None:
            short_curves([self])
        assert self._curve_lists is not None
        return self._curve_lists

    @property
    def needs_curve(self) -> bool:
        """Whether the short-change curve (see :func:`short_curves`) is still to be made."""
        return self._curve is None and self.law == "jerk_limited" and bool(self._terms)

    def duration(self, dv: np.ndarray) -> np.ndarray:
        """Speed-change duration [s] for ``|dv|`` (vectorized; 0 for ``dv == 0``).

        Short jerk-limited changes come from the rate-active curve sampled in t11
        (monotone), so this is an interpolation there (used to choose the cruise speed; the
        final designs are exact).
        """
        dv = np.abs(np.asarray(dv, dtype=float))
        long_t = dv / (self.gravity * self.peak_max) + self.full.duration
        if self.law == "harmonic" or not self._terms:
            short_t = np.full_like(dv, 2.0 * self.full.duration)
        else:
            if self._curve is None:
                short_curves([self])
            assert self._curve is not None
            short_t = np.interp(dv, *self._curve)
        out = np.where(dv >= self.dv_full, long_t, short_t)
        return np.where(dv == 0.0, 0.0, out)


def short_curves(designers: list[SpeedChangeDesigner]) -> None:
    """Make the short-change curves of jerk-limited designers with rate limits: the speed
    change and duration of the rate-active rise sampled in t11 (96 samples from the fastest
    shape to the full-peak one), which :meth:`SpeedChangeDesigner.duration` interpolates.

    Several designers with the same number of rate terms share one pass over ``(designers,
    samples)`` arrays (the same arithmetic per element as one at a time); the planner makes
    both axes' curves at once.
    """
    groups: dict[int, list[SpeedChangeDesigner]] = {}
    for d in designers:
        groups.setdefault(len(d._terms), []).append(d)
    for group in groups.values():
        _curves(group)


def _curves(designers: list[SpeedChangeDesigner]) -> None:
    lo_f = [_T11_OPT_FRACTION * math.sqrt(d.lam_shape) for d in designers]
    t_full_f = [d.full.t11 for d in designers]
    col = np.array(
        [
            lo_f,
            [max(tf, lo * 1.0001) for tf, lo in zip(t_full_f, lo_f, strict=True)],
            [d.lam_shape for d in designers],
            [d.peak_max for d in designers],
            [d.gravity for d in designers],
        ]
    )[:, :, None]  # per designer (rows), broadcast over the samples
    lo, top, lam, peak_max, gravity = col
    t11 = lo + (top - lo) * _CURVE_SPACING
    t12 = np.maximum(0.0, (-15.0 * t11 + np.sqrt(93.0 * t11 * t11 + 72.0 * lam)) / 6.0)
    h = t11**3 + 1.5 * t11 * t11 * t12 + 0.5 * t11 * t12 * t12
    jerk = 0.5 / h
    a2 = 0.5 * t11 * t11
    p = t11 * t12
    a2p = a2 + p
    worst = None
    terms = np.array([d._terms for d in designers])[:, :, :, None]  # (designers, terms, 3, 1)
    for k in range(terms.shape[1]):  # as _unit_rate, on the whole curve
        cr, lam_k = terms[:, k, 0], terms[:, k, 1]
        rho = np.maximum(
            np.maximum(lam_k + a2, a2p),
            np.maximum(np.abs(a2p - lam_k), np.abs(2.0 * a2 + p - lam_k)),
        )
        w = cr * jerk * rho
        worst = w if worst is None else np.maximum(worst, w)
    assert worst is not None  # the curve is only made with a rate limit
    peak = np.minimum(1.0 / worst, peak_max)  # worst > 0: c, J, rho > 0
    t_r = 2.0 * (2.0 * t11 + t12)
    dv = gravity * peak * t_r
    for i, d in enumerate(designers):
        # rows dv, duration, t11; from dv = 0 (the fastest shape) to the full-peak change
        curve = np.empty((3, t11.shape[1] + 2))
        curve[:, 0] = 0.0, 2.0 * t_r[i, 0], lo_f[i]
        curve[:, -1] = d.dv_full, 2.0 * d.full.duration, t_full_f[i]
        curve[0, 1:-1] = dv[i]
        curve[1, 1:-1] = 2.0 * t_r[i]
        curve[2, 1:-1] = t11[i]
        keep = np.empty(curve.shape[1], dtype=bool)
        keep[0] = True
        np.greater(curve[0, 1:], curve[0, :-1], out=keep[1:])
        curve = curve[:, keep]
        d._curve_lists = tuple(curve.tolist())  # type: ignore[assignment]
        d._curve = (curve[0], curve[1])


# sample spacing of the short-change curve in t11 (denser near the fastest shape)
_CURVE_SPACING = np.linspace(0.0, 1.0, 96) ** 1.5


def _interp(x: float, xp: list[float], fp: list[float]) -> float:
    """``np.interp(x, xp, fp)`` for one ``x`` (the same arithmetic, so the same value)."""
    if x < xp[0]:
        return fp[0]
    if x > xp[-1]:
        return fp[-1]
    j = bisect.bisect_right(xp, x) - 1
    if j == len(xp) - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


# ----------------------------------------------------------------------------- force


def force_linear(
    phi: np.ndarray,
    phi_dd: np.ndarray,
    m1: float,
    m2: float,
    rope: float,
    gravity: float,
    phi_d: np.ndarray | float = 0.0,
    rope_rate: float = 0.0,
    rope_accel: float = 0.0,
) -> np.ndarray:
    """Corrected Eq. (11): :math:`F = (m_1+m_2)g\\varphi + m_1(L\\ddot\\varphi
    + 2\\dot L\\dot\\varphi) - m_2\\ddot L\\varphi` [N] (small angles)."""
    return (
        (m1 + m2) * gravity * phi
        + m1 * (rope * phi_dd + 2.0 * rope_rate * phi_d)
        - m2 * rope_accel * phi
    )


# ----------------------------------------------------------------------------- bounds


def impulse_bound(dv: float, total_mass: float, f_max: float) -> float:
    """Impulse bound :math:`(m_1+m_2)|\\Delta v| / F_{max}` [s]."""
    return total_mass * abs(dv) / f_max


def sway_free_bound(t_imp: float, omega: float) -> float:
    """Smallest :math:`T \\ge T_{imp}` with
    :math:`T - T_{imp} \\ge (2/\\omega)|\\sin(\\omega T/2)|`.

    Parameters
    ----------
    t_imp
        Impulse time [s] (``M |dv| / F_max`` or ``|dv| / a_max``).
    omega
        Sway frequency of the matching drive mode [rad/s].
    """
    if t_imp <= 0.0:
        return 0.0

    def g(t: float) -> float:
        return t - t_imp - (2.0 / omega) * abs(math.sin(0.5 * omega * t))

    if g(t_imp) >= 0.0:
        return t_imp
    # g is continuous; g(t_imp + 2/omega) >= 0. Scan for the first sign change.
    hi_end = t_imp + 2.0 / omega
    n = 64
    prev = t_imp
    for k in range(1, n + 1):
        t = t_imp + (hi_end - t_imp) * k / n
        if g(t) >= 0.0:
            return brentq(g, prev, t, xtol=1e-12)
        prev = t
    return hi_end
