"""Parameter specifications, shared by the nodes (as ROS parameters) and the offline runner.

A :class:`ParamSpec` names one parameter with its default, unit, range or choices and a
description. The ROS side (:mod:`crane_common.ros`) turns specs into declared parameters with
descriptors; the same specs check a plain ``dict`` read from a scenario file, so a value that
a node would refuse is refused offline with the same reason.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

Value = float | int | bool | str


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (its type is the parameter's type), unit, bounds."""

    name: str
    default: Value
    description: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    def check(self, value: Any) -> str | None:
        """Return why ``value`` is not acceptable for this parameter, or None if it is."""
        kind = type(self.default)
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, int | float):
                return f"{self.name} must be a number, got {value!r}"
            value = float(value)
            if not math.isfinite(value):
                return f"{self.name} must be finite, got {value!r}"
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                return f"{self.name} must be an integer, got {value!r}"
        elif not isinstance(value, kind):
            return f"{self.name} must be a {kind.__name__}, got {value!r}"
        unit = f" {self.unit}" if self.unit else ""
        if self.min is not None and value < self.min:
            return f"{self.name} = {value}{unit} is below the minimum {self.min}{unit}"
        if self.max is not None and value > self.max:
            return f"{self.name} = {value}{unit} is above the maximum {self.max}{unit}"
        if self.choices is not None and value not in self.choices:
            return f"{self.name} = {value!r} is not one of {', '.join(self.choices)}"
        return None


def defaults(specs: Iterable[ParamSpec]) -> dict[str, Value]:
    return {spec.name: spec.default for spec in specs}


def checked(specs: Iterable[ParamSpec], values: Mapping[str, Any]) -> dict[str, Value]:
    """Merge ``values`` over the defaults of ``specs``; raise ValueError on the first bad one.

    Unknown names are refused too: a typo in a params file must not pass silently.
    """
    by_name = {spec.name: spec for spec in specs}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ValueError(f"unknown parameter(s): {', '.join(unknown)}")
    merged = defaults(by_name.values())
    for name, value in values.items():
        reason = by_name[name].check(value)
        if reason:
            raise ValueError(reason)
        merged[name] = float(value) if isinstance(by_name[name].default, float) else value
    return merged


def subtree(values: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """The entries of ``values`` under ``prefix.`` with the prefix removed."""
    head = prefix + "."
    return {k[len(head) :]: v for k, v in values.items() if k.startswith(head)}


# Every node's executor, chosen per process. single_threaded is rclpy's default; events
# (rclpy.experimental.EventsExecutor) is ours on evidence (bench_graph, bench_realtime):
# faster per message in lockstep and in real time. crane_common.ros.run drives it with
# spin_once in a loop, where its timers are exact; its spin() is not used (in this rclpy it
# ignored shutdown and SIGTERM at 100 % CPU with a 2 ms timer).
EXECUTOR_SPEC = ParamSpec(
    "executor", "events", "rclpy executor", choices=("events", "single_threaded")
)
