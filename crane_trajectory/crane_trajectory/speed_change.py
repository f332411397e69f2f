"""A whole speed change (rise, hold, fall) designed over its channels, and the cached
designer the planner uses for every speed change of one axis."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TypeAlias, cast

import numpy as np

from crane_trajectory.duration_curve import short_curves
from crane_trajectory.laws import (
    LAWS,
    Channel,
    JerkLimitedShape,
    RiseShape,
    design_harmonic,
    design_jerk_limited,
    rate_terms,
    shape_for,
    short_gap,
    short_jerk,
)
from crane_trajectory.roots import increasing_root, interp_one

# (starts, jerk, r, r', r'') of a unit profile's constant-jerk pieces
_Pieces: TypeAlias = "tuple[list[float], list[float], list[float], list[float], list[float]]"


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
        out: float = self._duration  # type: ignore[attr-defined]
        return out

    @property
    def cubic_pieces(
        self,
    ) -> tuple[list[float], list[float], list[float], list[float], list[float]] | None:
        """The unit profile as constant-jerk pieces ``(starts, jerk, r, r', r'')`` (local
        start times and the values there; plain lists), or ``None`` for the harmonic law."""
        table: _Pieces | None = self._table  # type: ignore[attr-defined]
        return table

    def breaks(self) -> np.ndarray:
        """Piece boundaries of the unit profile in local time, 0 .. duration."""
        return np.array(self.break_list())

    def break_list(self) -> list[float]:
        """:meth:`breaks` as a plain list (cached)."""
        out: list[float] | None = self._breaks  # type: ignore[attr-defined]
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
        return SpeedChangeDesign(shape_for(math.sqrt(lam_shape), lam_shape), 0.0, 0.0)
    shape = design_jerk_limited(peak_max, lam_shape, channels)
    full = gravity * peak_max * shape.duration
    if dv >= full:
        return SpeedChangeDesign(shape, peak_max, dv / (gravity * peak_max) - shape.duration)
    shape, peak = short_jerk(dv, lam_shape, gravity, peak_max, channels)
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
        self._terms = rate_terms(channels)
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
            # root as short_jerk, without evaluating the bracket ends.
            dvs, _, t11s = self._lists()
            if dvs[1] * (1.0 + 1e-9) < dv < self.dv_full * (1.0 - 1e-9):
                lam = self.lam_shape
                gap = short_gap(dv, lam, g, pk, self._terms)
                t11 = increasing_root(
                    gap, t11s[1], cast(JerkLimitedShape, self.full).t11, interp_one(dv, dvs, t11s)
                )
                shape = shape_for(t11, lam)
                return SpeedChangeDesign(shape, dv / (g * shape.duration), 0.0)
        shape, peak = short_jerk(dv, self.lam_shape, g, pk, self.channels)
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
        return interp_one(dv, dvs, ts)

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
