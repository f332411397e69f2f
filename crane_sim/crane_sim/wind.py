"""Seeded wind gusts on the load: a first-order Gauss-Markov (Ornstein-Uhlenbeck) force.

Per horizontal axis the gust force g [N] obeys ``dg = -g/tau dt + sigma sqrt(2/tau) dW``:
stationary, zero mean, standard deviation sigma, autocorrelation ``exp(-|t|/tau)``. It is
sampled exactly on the plant's internal step dt,

.. math::

    g_{k+1} = \\phi g_k + \\sigma\\sqrt{1-\\phi^2}\\,\\xi_k,\\qquad \\phi = e^{-dt/\\tau},
    \\quad \\xi_k \\sim N(0, 1),

and held over each step. The first sample is drawn from the stationary distribution. The
sequence depends only on the seed (not on how it is split into chunks), so two plants with
the same seed and the same inputs are identical.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["GustGenerator"]


class GustGenerator:
    """Two independent OU gust forces (x, y) on the plant's step grid.

    Parameters
    ----------
    std
        Stationary standard deviation sigma of each axis [N].
    time_constant
        Correlation time tau [s].
    dt
        Step of the samples [s].
    seed
        Seed of the numpy ``Generator`` (PCG64).
    """

    def __init__(self, std: float, time_constant: float, dt: float, seed: int) -> None:
        if not (std >= 0.0 and time_constant > 0.0 and dt > 0.0):
            raise ValueError(
                f"GustGenerator needs std >= 0, time_constant > 0, dt > 0; got "
                f"std={std!r}, time_constant={time_constant!r}, dt={dt!r}"
            )
        # Imported here, not with the module: scipy.signal takes 1.4 s to import, and every
        # process that loads the plant's model (bringup reads its parameter specs, the
        # nodes, crane-offline) would pay it, while only a plant with wind needs it.
        from scipy.signal import lfilter

        self._lfilter = lfilter
        self.std = float(std)
        self._phi = math.exp(-dt / time_constant)
        self._gain = self.std * math.sqrt(1.0 - self._phi * self._phi)
        self._rng = np.random.default_rng(seed)
        self._last = self.std * self._rng.standard_normal(2)  # stationary start

    def take(self, n: int) -> tuple[list[float], list[float]]:
        """The next ``n`` gust samples of x and y [N] (each held for one step)."""
        if n <= 0:
            return [], []
        xi = self._rng.standard_normal((n, 2))
        # g_k = phi g_{k-1} + gain xi_k, continuing from the last sample (lfilter's zi).
        out = self._lfilter(
            [self._gain], [1.0, -self._phi], xi, axis=0, zi=(self._phi * self._last)[None, :]
        )[0]
        self._last = out[-1].copy()
        return out[:, 0].tolist(), out[:, 1].tolist()

    @property
    def current(self) -> tuple[float, float]:
        """The most recent gust sample (x, y) [N]."""
        return float(self._last[0]), float(self._last[1])
