"""DelayHistogram: quantiles exact to one bin, against numpy's on the same delays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_common.latency import DelayHistogram


def test_quantiles_are_within_one_bin_of_the_exact_ones():
    rng = np.random.default_rng(3)
    delays = rng.lognormal(mean=math.log(8e-4), sigma=0.6, size=20_000)  # ~0.8 ms
    hist = DelayHistogram(bin_s=1e-5, max_s=0.1)
    for d in delays:
        hist.add(float(d))
    assert hist.count == len(delays)
    for q in (0.0, 0.5, 0.9, 0.99, 0.999, 1.0):
        exact = float(np.quantile(delays, q, method="inverted_cdf"))
        got = hist.quantile(q)
        assert got is not None
        # the upper edge of the exact value's bin (or the maximum itself)
        assert exact - 1e-12 <= got <= exact + 1e-5 + 1e-12, q
    assert hist.max_s == pytest.approx(float(delays.max()), rel=0, abs=0)


def test_delays_beyond_max_s_share_the_last_bin_and_the_maximum_is_kept():
    hist = DelayHistogram(bin_s=1e-3, max_s=0.01)
    for d in (0.0005, 0.0015, 0.5, 3.0):
        hist.add(d)
    assert hist.quantile(0.5) == pytest.approx(0.002)  # the upper edge of the second bin
    assert hist.quantile(0.75) == pytest.approx(0.011)  # the last bin's edge, below the max
    assert hist.quantile(1.0) == pytest.approx(0.011)
    assert hist.max_s == 3.0
    hist.add(math.inf)
    assert hist.max_s == math.inf and hist.count == 5


def test_a_quantile_never_exceeds_the_largest_delay():
    hist = DelayHistogram(bin_s=1e-3, max_s=0.01)
    hist.add(0.0042)
    assert hist.quantile(0.99) == pytest.approx(0.0042)
    assert hist.quantile(0.0) == pytest.approx(0.0042)


def test_negative_and_nan_delays_are_counted_apart():
    hist = DelayHistogram()
    hist.add(-1e-6)
    hist.add(math.nan)
    assert hist.rejected == 2 and hist.count == 0
    assert hist.quantile(0.5) is None


@pytest.mark.parametrize(
    ("bin_s", "max_s", "message"),
    [
        (0.0, 0.1, "bin_s must be a positive number of seconds, got 0.0"),
        (math.nan, 0.1, "bin_s must be a positive number of seconds, got nan"),
        (1e-3, 1e-3, "max_s must be more than bin_s (0.001 s), got 0.001"),
        (1e-3, math.inf, "max_s must be more than bin_s (0.001 s), got inf"),
    ],
)
def test_bad_bins_are_refused_with_the_reason(bin_s, max_s, message):
    with pytest.raises(ValueError) as err:
        DelayHistogram(bin_s, max_s)
    assert str(err.value) == message


def test_a_quantile_outside_0_to_1_is_refused():
    hist = DelayHistogram()
    hist.add(1e-3)
    with pytest.raises(ValueError, match="q must be from 0 to 1, got 1.5"):
        hist.quantile(1.5)
