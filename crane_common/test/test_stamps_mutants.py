"""Stamp conversions (no unit test reached them before the mutation run)."""

from __future__ import annotations

from types import SimpleNamespace

from crane_common.stamps import NS_PER_S, ns_to_sec_nsec, seconds_to_ns, stamp_ns


def test_a_stamp_is_its_seconds_and_nanoseconds_in_nanoseconds():
    assert stamp_ns(SimpleNamespace(sec=3, nanosec=250_000_000)) == 3_250_000_000


def test_nanoseconds_split_into_seconds_and_the_nanosecond_rest():
    assert ns_to_sec_nsec(3_250_000_000) == (3, 250_000_000)
    assert ns_to_sec_nsec(NS_PER_S - 1) == (0, NS_PER_S - 1)


def test_seconds_round_to_the_nearest_nanosecond_and_back():
    assert seconds_to_ns(0.25) == 250_000_000
    assert seconds_to_ns(2.9e-9) == 3  # rounded, not truncated
    sec, nanosec = ns_to_sec_nsec(seconds_to_ns(12.5))
    assert stamp_ns(SimpleNamespace(sec=sec, nanosec=nanosec)) == 12_500_000_000
