r"""Residual vibration (Singer-Seering), sensitivity curves and insensitivity.

The residual vibration of an impulse sequence :math:`(A_j, t_j)` applied to a second-order
mode of natural frequency :math:`\omega` and damping :math:`\zeta` is the amplitude of the
vibration left after the last impulse, as a fraction of the vibration a single unit impulse
leaves (Singer & Seering 1990; paper 000 Eqs. 17-21):

.. math::

    V(\omega, \zeta) = e^{-\zeta\omega t_N}\sqrt{C^2 + S^2}, \quad
    C = \sum_j A_j e^{\zeta\omega t_j}\cos(\omega_d t_j), \quad
    S = \sum_j A_j e^{\zeta\omega t_j}\sin(\omega_d t_j),

with :math:`\omega_d = \omega\sqrt{1-\zeta^2}`. ``V = 1`` is no reduction, ``V = 0.05`` is
the usual 5 % tolerance; multiply by 100 for a percentage. It is evaluated as
:math:`|\sum_j A_j e^{-\zeta\omega(t_N-t_j)} e^{i\omega_d t_j}|`, which never overflows.

For the shapers of :mod:`crane_shaper.shapers`, V depends on the frequency only through the
ratio :math:`r = \omega/\omega_{design}` (all times scale with :math:`1/\omega_{design}`), so
curves and bands are given in that normalized frequency. The *insensitivity* at tolerance V
is the width :math:`r_{high} - r_{low}` of the contiguous band around :math:`r = 1` in which
the residual stays at or below V, normalized by the design frequency (undamped: ZV 0.064,
ZVD 0.287, ZVDD 0.480, EI 0.40, two-hump EI 0.72, three-hump EI 0.96).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from crane_common.validation import check_range

from .shapers import validate_damping, validate_frequency

#: Relative slack on the tolerance when deciding "inside the band": the one- and three-hump
#: EI touch the tolerance exactly at the design frequency, and rounding must not split their
#: band in two.
TOLERANCE_SLACK = 1e-9


def _as_shaper(
    amplitudes: npt.ArrayLike, times: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    a = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    t = np.atleast_1d(np.asarray(times, dtype=float))
    if a.ndim != 1 or a.shape != t.shape or a.size == 0:
        raise ValueError(
            f"amplitudes and times must be 1-D of the same non-zero length, "
            f"got shapes {a.shape} and {t.shape}"
        )
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
        raise ValueError("amplitudes and times must be finite")
    return a, t


@overload
def residual_vibration(
    amplitudes: npt.ArrayLike, times: npt.ArrayLike, omega_rad_s: float, damping_ratio: float = ...
) -> float: ...
@overload
def residual_vibration(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    omega_rad_s: npt.NDArray[np.floating[Any]],
    damping_ratio: float = ...,
) -> npt.NDArray[np.float64]: ...
@overload
def residual_vibration(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    omega_rad_s: npt.ArrayLike,
    damping_ratio: float = ...,
) -> float | npt.NDArray[np.float64]: ...
def residual_vibration(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    omega_rad_s: npt.ArrayLike,
    damping_ratio: float = 0.0,
) -> float | npt.NDArray[np.float64]:
    r"""Singer-Seering residual vibration :math:`V(\omega, \zeta)` (fraction, 1 = unshaped).

    Parameters
    ----------
    amplitudes, times : array_like
        The impulse sequence (times in s).
    omega_rad_s : float or array_like
        Natural frequency (or frequencies) of the mode [rad/s]; vectorized.
    damping_ratio : float
        Damping ratio of the mode, in [0, 1).

    Returns
    -------
    float or numpy.ndarray
        V with the shape of ``omega_rad_s``.
    """
    a, t = _as_shaper(amplitudes, times)
    zeta = validate_damping(damping_ratio, 0.999999)
    omega = np.asarray(omega_rad_s, dtype=float)
    if not np.all(np.isfinite(omega)) or np.any(omega < 0.0):
        raise ValueError("omega_rad_s must be finite and >= 0")
    w = omega[..., None]
    t_last = t.max()
    decay = np.exp(-zeta * w * (t_last - t))
    phase = w * math.sqrt(1.0 - zeta * zeta) * t
    c = np.sum(a * decay * np.cos(phase), axis=-1)
    s = np.sum(a * decay * np.sin(phase), axis=-1)
    v = np.hypot(c, s)
    return float(v) if v.ndim == 0 else v


def sensitivity_curve(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    design_omega_rad_s: float,
    damping_ratio: float = 0.0,
    ratios: npt.ArrayLike | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Residual vibration against the normalized frequency ``omega / design_omega``.

    Returns ``(ratios, V)``; ``ratios`` defaults to 0..2 in 401 steps.
    """
    omega_d = validate_frequency(design_omega_rad_s, "design_omega_rad_s")
    r = np.linspace(0.0, 2.0, 401) if ratios is None else np.asarray(ratios, dtype=float)
    return r, residual_vibration(amplitudes, times, r * omega_d, damping_ratio)


@dataclass(frozen=True)
class InsensitivityBand:
    """Contiguous band of normalized frequency around 1 where V <= tolerance.

    ``low_ratio``/``high_ratio`` are omega/omega_design at the edges; ``width`` their
    difference (0 when even the design frequency exceeds the tolerance).
    """

    low_ratio: float
    high_ratio: float
    tolerance: float

    @property
    def width(self) -> float:
        return self.high_ratio - self.low_ratio


def insensitivity_band(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    design_omega_rad_s: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    max_ratio: float = 4.0,
    resolution: float = 1e-3,
) -> InsensitivityBand:
    """Find the band around the design frequency where the residual stays <= ``tolerance``.

    Walks a grid of step ``resolution`` outward from ``r = 1`` to the first point above the
    tolerance and refines each edge with Brent's method to ~1e-12.
    """
    omega_d = validate_frequency(design_omega_rad_s, "design_omega_rad_s")
    tol = check_range("tolerance", tolerance, 0.0, 1.0, low_open=True, high_open=True)
    a, t = _as_shaper(amplitudes, times)
    limit = tol * (1.0 + TOLERANCE_SLACK)

    def excess(r: float) -> float:
        return residual_vibration(a, t, r * omega_d, damping_ratio) - limit

    if excess(1.0) > 0.0:
        return InsensitivityBand(1.0, 1.0, tol)
    # Imported here: scipy.optimize takes 0.7 s to import, and every process that loads the
    # shaper's design (each node's parameter specs in bringup, crane-offline) would pay it,
    # while only an optimal-band design needs it.
    from scipy.optimize import brentq

    edges = []
    for direction, stop in ((-1.0, resolution), (1.0, max_ratio)):
        grid = 1.0 + direction * resolution * np.arange(1, int(abs(stop - 1.0) / resolution) + 1)
        v = residual_vibration(a, t, grid * omega_d, damping_ratio) - limit
        bad = np.flatnonzero(v > 0.0)
        if bad.size == 0:  # never leaves the tolerance inside the search range
            edges.append(float(grid[-1]))
            continue
        i = int(bad[0])
        inside = 1.0 if i == 0 else float(grid[i - 1])
        edges.append(brentq(excess, inside, float(grid[i]), xtol=1e-13, rtol=1e-13))
    return InsensitivityBand(min(edges), max(edges), tol)


def insensitivity(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    design_omega_rad_s: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
) -> float:
    """Width of :func:`insensitivity_band` (normalized by the design frequency)."""
    return insensitivity_band(amplitudes, times, design_omega_rad_s, damping_ratio, tolerance).width


def worst_residual(
    amplitudes: npt.ArrayLike,
    times: npt.ArrayLike,
    omega_low_rad_s: float,
    omega_high_rad_s: float,
    damping_ratio: float = 0.0,
    samples: int = 801,
) -> float:
    """Largest residual over ``[omega_low, omega_high]`` (dense grid, edges included)."""
    lo = validate_frequency(omega_low_rad_s, "omega_low_rad_s")
    hi = validate_frequency(omega_high_rad_s, "omega_high_rad_s")
    if hi < lo:
        raise ValueError(f"omega_high_rad_s ({hi}) must be >= omega_low_rad_s ({lo})")
    grid = np.linspace(lo, hi, max(int(samples), 2))
    return float(np.max(residual_vibration(amplitudes, times, grid, damping_ratio)))
