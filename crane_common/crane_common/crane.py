"""The crane description shared by every node (parameters under ``crane.``).

One description (masses, travel and rope limits, drive limits) in one params file section
(``/**: ros__parameters: crane.*``) so the shaper, the planner, the bridge and the plant never
disagree about the crane they serve. Defaults: the Panamax crane of the Port of Koper,
Raubar and Vrancic (2012) Table 1, with the drive limits of a speed-controlled drive.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from crane_common.params import ParamSpec, checked, subtree

PREFIX = "crane"

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("crane.trolley_mass", 25_000.0, "trolley mass M", "kg", 100.0, 1e7),
    ParamSpec(
        "crane.payload_mass", 30_000.0, "payload (container + spreader) mass m", "kg", 1.0, 1e7
    ),
    ParamSpec(
        "crane.gantry_mass",
        150_000.0,
        "gantry portal mass (moves in y with the trolley)",
        "kg",
        100.0,
        1e8,
    ),
    ParamSpec("crane.gravity", 9.81, "gravitational acceleration", "m/s^2", 1.0, 20.0),
    ParamSpec("crane.trolley_min", -17.0, "trolley travel lower limit", "m", -1e4, 1e4),
    ParamSpec("crane.trolley_max", 37.0, "trolley travel upper limit", "m", -1e4, 1e4),
    ParamSpec("crane.gantry_min", -50.0, "gantry travel lower limit", "m", -1e5, 1e5),
    ParamSpec("crane.gantry_max", 50.0, "gantry travel upper limit", "m", -1e5, 1e5),
    ParamSpec("crane.rope_min", 2.0, "shortest rope length", "m", 0.1, 500.0),
    ParamSpec("crane.rope_max", 50.0, "longest rope length", "m", 0.1, 500.0),
    ParamSpec("crane.trolley_max_speed", 2.0, "trolley speed limit", "m/s", 0.01, 20.0),
    ParamSpec("crane.trolley_max_accel", 0.3, "trolley acceleration limit", "m/s^2", 0.01, 10.0),
    ParamSpec("crane.gantry_max_speed", 0.75, "gantry speed limit", "m/s", 0.01, 20.0),
    ParamSpec("crane.gantry_max_accel", 0.2, "gantry acceleration limit", "m/s^2", 0.01, 10.0),
    ParamSpec("crane.hoist_max_rate", 2.0, "hoist rope speed limit", "m/s", 0.01, 20.0),
    ParamSpec("crane.hoist_max_accel", 1.0, "hoist rope acceleration limit", "m/s^2", 0.01, 20.0),
    ParamSpec(
        "crane.trolley_max_force", 60_000.0, "trolley drive force limit F_max", "N", 1.0, 1e8
    ),
    ParamSpec("crane.gantry_max_force", 200_000.0, "gantry drive force limit F_max", "N", 1.0, 1e9),
    ParamSpec("crane.max_force_rate", 200_000.0, "drive force-rate limit F'_max", "N/s", 1.0, 1e10),
)


# The defaults are written once, in SPECS; the dataclass reads them from there (every crane
# parameter is a float).
_DEFAULTS: dict[str, float] = {
    spec.name.removeprefix(f"{PREFIX}."): float(spec.default) for spec in SPECS
}


@dataclass(frozen=True)
class CraneDescription:
    """The shared crane description, SI units; validated on construction."""

    trolley_mass: float = _DEFAULTS["trolley_mass"]
    payload_mass: float = _DEFAULTS["payload_mass"]
    gantry_mass: float = _DEFAULTS["gantry_mass"]
    gravity: float = _DEFAULTS["gravity"]
    trolley_min: float = _DEFAULTS["trolley_min"]
    trolley_max: float = _DEFAULTS["trolley_max"]
    gantry_min: float = _DEFAULTS["gantry_min"]
    gantry_max: float = _DEFAULTS["gantry_max"]
    rope_min: float = _DEFAULTS["rope_min"]
    rope_max: float = _DEFAULTS["rope_max"]
    trolley_max_speed: float = _DEFAULTS["trolley_max_speed"]
    trolley_max_accel: float = _DEFAULTS["trolley_max_accel"]
    gantry_max_speed: float = _DEFAULTS["gantry_max_speed"]
    gantry_max_accel: float = _DEFAULTS["gantry_max_accel"]
    hoist_max_rate: float = _DEFAULTS["hoist_max_rate"]
    hoist_max_accel: float = _DEFAULTS["hoist_max_accel"]
    trolley_max_force: float = _DEFAULTS["trolley_max_force"]
    gantry_max_force: float = _DEFAULTS["gantry_max_force"]
    max_force_rate: float = _DEFAULTS["max_force_rate"]

    def __post_init__(self) -> None:
        checked(SPECS, {f"{PREFIX}.{f.name}": getattr(self, f.name) for f in fields(self)})
        for low, high in (
            ("trolley_min", "trolley_max"),
            ("gantry_min", "gantry_max"),
            ("rope_min", "rope_max"),
        ):
            if getattr(self, low) >= getattr(self, high):
                raise ValueError(
                    f"crane.{low} = {getattr(self, low)} must be below "
                    f"crane.{high} = {getattr(self, high)}"
                )

    @classmethod
    def from_parameters(cls, values: dict[str, Any]) -> CraneDescription:
        """Build from a flat dict of ``crane.*`` parameter values (others are ignored)."""
        return cls(**subtree(values, PREFIX))


#: The default crane (paper 000's Panamax crane, docs/design.md §3): the one place every core's
#: dataclass defaults come from (``field: float = DEFAULT_CRANE.trolley_mass``), so no core
#: writes the 25 t / 30 t / 150 t crane again.
DEFAULT_CRANE = CraneDescription()
