r"""Sway-angle laws for one speed change (paper 001, Sections III and IV), re-derived.

Notation follows paper 001: :math:`m_1` is the mass that carries the suspension point (the
trolley for the x axis; gantry plus trolley for the y axis), :math:`m_2` the load,
:math:`M = m_1 + m_2`, :math:`L` the rope. :math:`\varphi` ("alpha" in the paper) is the
*lag* angle: positive when the suspension point is ahead (+x) of the load, so a positive
speed change has :math:`\varphi \ge 0`. The contract angle of docs/design.md §4 (+ when the
load is at +x of the suspension point) is :math:`-\varphi`.

A speed change is rise - hold - fall: :math:`\varphi = \varphi_p\,r(t)` rises from 0 to
the peak :math:`\varphi_p = P/c` in :math:`T_r` (``RiseShape``), holds for :math:`t_h`
(force exactly :math:`P`), and falls by the time-reversed rise. Both rises are
point-symmetric, :math:`r(T_r - \tau) = 1 - r(\tau)`, so
:math:`\Delta v = g\varphi_p (T_r + t_h)` and the displacement is
:math:`T(v_a + v_b)/2`.

The shapes and their design are here; a whole speed change in
:mod:`crane_trajectory.speed_change`, its duration curve in
:mod:`crane_trajectory.duration_curve`, the lower bounds in :mod:`crane_trajectory.bounds`.
The derivations (and the paper's errata) are in the docstrings of :func:`force_linear`,
:func:`design_harmonic` and :func:`design_jerk_limited`, and in docs/design.md §3.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_trajectory.roots import Slope, bracket_root, interp_one

__all__ = [
    "Channel",
    "HarmonicShape",
    "JerkLimitedShape",
    "acceleration_channel",
    "design_harmonic",
    "design_jerk_limited",
    "force_channel",
    "force_linear",
    "jerk_rate_factor",
    "jerk_h",
    "jerk_q",
    "jerk_t12",
    # the design's building blocks that speed_change and duration_curve share
    "T11_OPT_FRACTION",
    "rate_terms",
    "shape_for",
    "short_gap",
    "short_jerk",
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
        return float(jerk_h(self.t11, self.t12))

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


def jerk_q(t11: Any, lam: Any, sqrt: Callable[[Any], Any] = math.sqrt) -> Any:
    """:math:`q = \\sqrt{93t_{11}^2 + 72\\lambda}` [s], the root in :func:`jerk_t12`.

    ``sqrt`` is ``math.sqrt`` for floats and ``np.sqrt`` for arrays (both correctly rounded:
    the same bits element by element).
    """
    return sqrt(93.0 * t11 * t11 + 72.0 * lam)


def jerk_t12_of_q(t11: Any, q: Any) -> Any:
    """:math:`t_{12} = (-15t_{11} + q)/6` [s] before clipping (negative past
    :math:`\\sqrt{6\\lambda/11}`); for the slopes of :func:`_unit_rate`, which need ``q``."""
    return (-15.0 * t11 + q) / 6.0


def jerk_t12(t11: Any, lam: Any, xp: Any = math) -> Any:
    """Corrected Eq. (26): :math:`t_{12} = (-15t_{11} + \\sqrt{93t_{11}^2 + 72\\lambda})/6`.

    Clipped at 0 for :math:`t_{11} > \\sqrt{6\\lambda/11}`. ``xp`` is ``math`` for floats
    (the result a float) or ``numpy`` for arrays.

    Examples
    --------
    >>> math.isclose(jerk_t12(0.0, 1.0), math.sqrt(2.0))  # t11 = 0: t12 = sqrt(72 lambda) / 6
    True
    >>> jerk_t12(1.0, 11.0 / 6.0)  # t11 = sqrt(6 lambda / 11): t12 reaches 0
    0.0
    """
    t12 = jerk_t12_of_q(t11, jerk_q(t11, lam, xp.sqrt))
    return np.maximum(0.0, t12) if xp is np else max(0.0, t12)


def jerk_h(t11: Any, t12: Any) -> Any:
    """:math:`h = t_{11}^3 + \\tfrac32 t_{11}^2 t_{12} + \\tfrac12 t_{11}t_{12}^2` [s^3]:
    :math:`\\varphi(T_h) = Jh` at the middle of the rise (Eq. (18), corrected)."""
    return t11**3 + 1.5 * t11 * t11 * t12 + 0.5 * t11 * t12 * t12


def jerk_rate_factor(t11: float, t12: float, lam: float) -> float:
    """:math:`\\rho` [s^2]: the largest :math:`|\\dot\\varphi/J + \\lambda\\sigma|` on the rise."""
    a2 = 0.5 * t11 * t11
    p = t11 * t12
    return max(lam + a2, a2 + p, abs(a2 + p - lam), abs(2 * a2 + p - lam))


def shape_for(t11: float, lam_shape: float) -> JerkLimitedShape:
    return JerkLimitedShape(t11, jerk_t12(t11, lam_shape))


def rate_terms(channels: tuple[Channel, ...]) -> tuple[tuple[float, float, float], ...]:
    """``(c/R, lambda)`` of every channel with a finite rate limit (hot-loop form)."""
    return tuple((ch.gain / ch.rate, ch.lam, 0.0) for ch in channels if math.isfinite(ch.rate))


def _unit_rate(
    t11: float, lam_shape: float, terms: tuple[tuple[float, float, float], ...]
) -> tuple[float, float, float, float]:
    """``(w, dw/dt11, T_r, dT_r/dt11)`` of a unit-peak rise; ``w = max_k c_k J rho_k / R_k``.

    Plain floats for speed. The slopes (of the active branch of every ``max``/``abs``) let
    the root finders below take Newton steps.
    """
    q = jerk_q(t11, lam_shape)
    t12 = jerk_t12_of_q(t11, q)
    if t12 < 0.0:
        t12, d12 = 0.0, 0.0
    else:
        d12 = (-15.0 + 93.0 * t11 / q) / 6.0
    h = jerk_h(t11, t12)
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
T11_OPT_FRACTION = math.sqrt(18.0 / 217.0)


def design_jerk_limited(
    peak: float, lam_shape: float, channels: tuple[Channel, ...]
) -> JerkLimitedShape:
    r"""Fastest jerk-limited rise to ``peak`` [rad] meeting every channel's rate limit.

    Parameters
    ----------
    peak
        :math:`\varphi_p` [rad], > 0.
    lam_shape
        :math:`\lambda` of the shape [s^2] (the largest channel lambda, possibly inflated).
    channels
        The channels whose rate limits apply (their own :math:`\lambda` is used for
        :math:`\rho`).

    Notes
    -----
    Jerk-limited law (Section IV).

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
    """
    terms = rate_terms(channels)
    lo = T11_OPT_FRACTION * math.sqrt(lam_shape)
    w_lo = _unit_rate(lo, lam_shape, terms)[0]
    if peak * w_lo <= 1.0:
        return shape_for(lo, lam_shape)

    # the required rate peak * rho / (2h) falls monotonically with t11
    def fun(t: float) -> tuple[float, float]:
        w, dw, _, _ = _unit_rate(t, lam_shape, terms)
        return 1.0 - peak * w, -peak * dw

    t11 = bracket_root(
        fun, lo, math.sqrt(lam_shape), 1.0 - peak * w_lo, _full_guess(peak, lam_shape, terms)
    )
    return shape_for(t11, lam_shape)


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
        best = max(best, interp_one(2.0 * root / (peak * cr), _GUESS_G, _GUESS_TAU))
    return best * root


def _guess_curve() -> tuple[list[float], list[float]]:
    tau = np.geomspace(T11_OPT_FRACTION, 64.0, 256)
    h = jerk_h(tau, jerk_t12(tau, 1.0, np))
    g = np.minimum.accumulate((1.0 + 0.5 * tau * tau) / h)  # decreasing in tau
    return g[::-1].tolist(), tau[::-1].tolist()  # increasing g, for the interpolation


_GUESS_G, _GUESS_TAU = _guess_curve()


def short_gap(
    dv: float,
    lam_shape: float,
    gravity: float,
    peak_max: float,
    terms: tuple[tuple[float, float, float], ...],
) -> Slope:
    """``t11 -> (g peak(t11) T_r(t11) - dv, slope)``: the speed change of the fastest rise
    with that ``t11`` (rate-active peak, at most ``peak_max``) minus the one wanted."""

    def gap(t11: float) -> tuple[float, float]:
        worst, dworst, t_r, dt_r = _unit_rate(t11, lam_shape, terms)
        if worst == 0.0 or 1.0 / worst > peak_max:
            return gravity * peak_max * t_r - dv, gravity * peak_max * dt_r
        peak = 1.0 / worst
        return gravity * peak * t_r - dv, gravity * (peak * dt_r - dworst * peak * peak * t_r)

    return gap


def short_jerk(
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
    gap = short_gap(dv, lam_shape, gravity, peak_max, rate_terms(channels))
    lo = T11_OPT_FRACTION * math.sqrt(lam_shape)
    g_lo = gap(lo)[0]
    if g_lo >= 0.0:  # even the fastest shape needs less than peak_max: amplitude-scale it
        sh = shape_for(lo, lam_shape)
        return sh, dv / (gravity * sh.duration)
    t11 = bracket_root(gap, lo, math.sqrt(lam_shape), g_lo, t11_guess)
    sh = shape_for(t11, lam_shape)
    return sh, dv / (gravity * sh.duration)


# ----------------------------------------------------------------------------- harmonic


def design_harmonic(lam_shape: float) -> HarmonicShape:
    r"""Eq. (8): :math:`T_G = \sqrt{\lambda/2}` (the fastest with :math:`0 \le F \le P`).

    Notes
    -----
    Harmonic law (Section III).

    :math:`r = (1 - \cos(t/T_G))/2`, :math:`T_r = \pi T_G`. Then
    :math:`F/c = \varphi_p[1 + (\lambda/T_G^2 - 1)\cos(t/T_G)]/2`; keeping
    :math:`0 \le F \le P` needs :math:`|\lambda/T_G^2 - 1| \le 1`, i.e. Eq. (8)
    :math:`T_G \ge \sqrt{\lambda/2} = \sqrt{m_1 L/(2 g M)}` (the sign condition alone gives it).
    At :math:`t = \pi T_G` the force is :math:`2a(m_1+m_2) - a m_1 L/(g T_G^2)` (Eq. (13) line 3
    corrected, :math:`a = g\varphi_p/2`). Eq. (7) holds only for :math:`t_h = 0`. The law steps
    the force (by :math:`c\lambda\ddot\varphi`) at both ends of each rise and cannot honour a
    force-rate limit: it is the reference law.
    """
    return HarmonicShape(math.sqrt(0.5 * lam_shape))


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
    r"""Corrected Eq. (11): :math:`F = (m_1+m_2)g\varphi + m_1(L\ddot\varphi
    + 2\dot L\dot\varphi) - m_2\ddot L\varphi` [N] (small angles).

    Notes
    -----
    Model and force (paper Eqs. (1), (11), corrected).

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
    """
    return (
        (m1 + m2) * gravity * phi
        + m1 * (rope * phi_dd + 2.0 * rope_rate * phi_d)
        - m2 * rope_accel * phi
    )
