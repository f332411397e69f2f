"""Scalar root finders and interpolation for the law design (pure Python floats, exact
arithmetic order: the designs are bit-reproducible)."""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable

Slope = Callable[[float], tuple[float, float]]


def increasing_root(fun: Slope, lo: float, hi: float, x: float) -> float:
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


def bracket_root(
    fun: Slope, lo: float, hi: float, f_lo: float, guess: float | None = None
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
        return increasing_root(fun, lo, hi, guess - f_g / df_g if df_g > 0.0 else guess)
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
    return increasing_root(fun, lo, hi, guess)


def interp_one(x: float, xp: list[float], fp: list[float]) -> float:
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
