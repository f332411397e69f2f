"""Stamps as integer nanoseconds, so lockstep matching never compares floats."""

from __future__ import annotations

from typing import Protocol

NS_PER_S = 1_000_000_000


class Stamp(Protocol):
    """What a ``builtin_interfaces/Time`` has: whole seconds and nanoseconds."""

    sec: int
    nanosec: int


def stamp_ns(stamp: Stamp) -> int:
    """``builtin_interfaces/Time`` (anything with sec and nanosec) to integer nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def ns_to_sec_nsec(ns: int) -> tuple[int, int]:
    return divmod(ns, NS_PER_S)


def seconds_to_ns(seconds: float) -> int:
    return round(seconds * NS_PER_S)
