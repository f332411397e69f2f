"""Delays counted into fixed bins: quantiles of a fast loop's latency without storing it.

A real-time plant at 500 Hz answers 1.8 million steps an hour; keeping each delay to take
a percentile would grow without bound. :class:`DelayHistogram` keeps counts in bins of
``bin_s`` up to ``max_s`` (a delay beyond lands in the last bin, and the maximum is kept
exactly), so :meth:`DelayHistogram.add` is one division and one increment, and a quantile
is exact to one bin. No rclpy here: the plant node times its steps and reports the
figures on /diagnostics (``loop_delay_*_ms``).
"""

from __future__ import annotations

import math

#: 10 us bins: a tenth of the 2-ms step of paper 001's prototype at its finest
DEFAULT_BIN_S = 1e-5
#: 100 ms: five 20-ms periods at the slowest rate a scenario runs; beyond, the last bin
DEFAULT_MAX_S = 0.1


class DelayHistogram:
    """Counts of delays [s] in bins of ``bin_s``; quantiles exact to one bin.

    Parameters
    ----------
    bin_s : float
        Width of a bin [s], > 0.
    max_s : float
        Delays of ``max_s`` or more share the last bin [s], > ``bin_s``.
    """

    def __init__(self, bin_s: float = DEFAULT_BIN_S, max_s: float = DEFAULT_MAX_S) -> None:
        if not (math.isfinite(bin_s) and bin_s > 0.0):
            raise ValueError(f"bin_s must be a positive number of seconds, got {bin_s}")
        if not (math.isfinite(max_s) and max_s > bin_s):
            raise ValueError(f"max_s must be more than bin_s ({bin_s} s), got {max_s}")
        self.bin_s = bin_s
        self._last = math.ceil(max_s / bin_s)  # the bin of max_s and beyond
        self._counts = [0] * (self._last + 1)
        self.count = 0
        self.max_s = 0.0
        self.rejected = 0  # negative or not-a-number delays: a clock error, not a delay

    def add(self, delay_s: float) -> None:
        """Count one delay [s]; a negative or NaN one is counted in ``rejected`` instead."""
        if not delay_s >= 0.0:  # also NaN
            self.rejected += 1
            return
        index = int(delay_s / self.bin_s) if delay_s < math.inf else self._last
        self._counts[min(index, self._last)] += 1
        self.count += 1
        if delay_s > self.max_s:
            self.max_s = delay_s

    def quantile(self, q: float) -> float | None:
        """The delay [s] that a fraction ``q`` (0 to 1) of those counted do not exceed.

        The upper edge of the bin where the cumulative count reaches ``q * count``, but
        never above the largest delay counted; None before the first delay.
        """
        if not 0.0 <= q <= 1.0:
            raise ValueError(f"q must be from 0 to 1, got {q}")
        if self.count == 0:
            return None
        needed = max(1, math.ceil(q * self.count))
        seen = 0
        for index, n in enumerate(self._counts):
            seen += n
            if seen >= needed:
                return min((index + 1) * self.bin_s, self.max_s)
        return self.max_s  # not reached: the counts sum to ``count``
