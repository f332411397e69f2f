"""The short-change duration curve of jerk-limited designers: speed change and duration of
the rate-active rise sampled in t11, made for several designers at once."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, cast

import numpy as np

from crane_trajectory.laws import T11_OPT_FRACTION, JerkLimitedShape, jerk_h, jerk_t12

if TYPE_CHECKING:
    from crane_trajectory.speed_change import SpeedChangeDesigner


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
    lo_f = [T11_OPT_FRACTION * math.sqrt(d.lam_shape) for d in designers]
    t_full_f = [cast(JerkLimitedShape, d.full).t11 for d in designers]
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
    t12 = jerk_t12(t11, lam, np)
    h = jerk_h(t11, t12)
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
        d._curve_lists = tuple(curve.tolist())
        d._curve = (curve[0], curve[1])


# sample spacing of the short-change curve in t11 (denser near the fastest shape)
_CURVE_SPACING = np.linspace(0.0, 1.0, 96) ** 1.5
