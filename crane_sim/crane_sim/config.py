"""plant_node's parameters and their mapping onto the core (no rclpy: the offline runner
uses the same)."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from crane_common import crane as crane_desc
from crane_common.params import EXECUTOR_SPEC, ParamSpec
from crane_sim.model import CraneParams
from crane_sim.params import FIELD_SPECS

# A drive force more than this fraction above the crane's F_max cannot come from its drives:
# it is a fault upstream, and applying it would make the simulation lie.
FORCE_TOLERANCE = 0.05

# CraneParams fields that come from the shared crane description rather than sim.*.
_SHARED = {f.name for f in fields(crane_desc.CraneDescription)} & set(FIELD_SPECS)


def sim_specs() -> tuple[ParamSpec, ...]:
    """``sim.<field>`` parameters for the plant-only CraneParams fields (optional effects)."""
    defaults = CraneParams()
    specs = []
    for name, fs in FIELD_SPECS.items():
        if name in _SHARED or name == "rope_length":
            continue
        default = getattr(defaults, name)
        if fs.kind == "str":
            specs.append(ParamSpec(f"sim.{name}", default, fs.description, choices=fs.choices))
            continue
        specs.append(
            ParamSpec(
                f"sim.{name}",
                default,
                fs.description,
                "" if fs.unit == "1" else fs.unit,
                None if math.isinf(fs.low) else fs.low,
                None if math.isinf(fs.high) else fs.high,
            )
        )
    specs.append(PAYLOAD_FACTOR_SPEC)
    return tuple(specs)


# Not a CraneParams field: the plant integrates crane.payload_mass times this factor, while
# every other node keeps the nominal crane.payload_mass (a wrong model of the payload).
PAYLOAD_FACTOR_SPEC = ParamSpec(
    "sim.payload_mass_factor",
    1.0,
    "the true payload is crane.payload_mass times this factor (the other nodes keep the "
    "nominal mass: a model error)",
    "",
    0.1,
    10.0,
)


NODE_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "clock_mode", "lockstep", "how simulated time advances", choices=("lockstep", "real_time")
    ),
    ParamSpec("publish_rate", 100.0, "state publish and control rate", "Hz", 1.0, 2000.0),
    ParamSpec(
        "clock_rate",
        100.0,
        "/clock publish rate in simulated time, at most publish_rate (every step); the nodes' "
        "clocks need no finer grain: control runs on the messages' stamps",
        "Hz",
        1.0,
        2000.0,
    ),
    ParamSpec(
        "real_time_factor",
        1.0,
        "simulated seconds per wall second (real_time mode)",
        "",
        0.01,
        100.0,
    ),
    # Longer than the drive's own lockstep_timeout (1 s): the drive may wait that long for a
    # dead stage's reference before it answers, and a plant that timed out first would take
    # the drive for lost and quick-stop a crane whose move could go on (seen: 2 of 3 steps).
    ParamSpec(
        "lockstep_timeout",
        2.5,
        "wall time to wait for a step's drive force; keep it above the drive's",
        "s",
        0.001,
        60.0,
    ),
    ParamSpec(
        "drive_timeout",
        0.1,
        "simulated time without a valid drive force after which the drives quick-stop "
        "(real_time mode; in lockstep the barrier decides)",
        "s",
        0.001,
        10.0,
    ),
    ParamSpec("paused", False, "hold the simulation (no stepping, nothing published)"),
    ParamSpec(
        "pause_at",
        0.0,
        "simulated time at which the plant stops stepping once it has published that step "
        "(0: never; a later value, or 0, resumes); bringup sets the scenario's end",
        "s",
        0.0,
        1e9,
    ),
    ParamSpec("initial.trolley_position", 0.0, "trolley position at start", "m"),
    ParamSpec("initial.gantry_position", 0.0, "gantry position at start", "m"),
    ParamSpec("initial.rope_length", 10.0, "rope length at start", "m", 0.1, 500.0),
    ParamSpec(
        "initial.trolley_angle", 0.0, "sway angle in the x-z plane at start", "rad", -1.0, 1.0
    ),
    ParamSpec("initial.trolley_rate", 0.0, "its rate at start", "rad/s", -10.0, 10.0),
    ParamSpec(
        "initial.gantry_angle", 0.0, "sway angle in the y-z plane at start", "rad", -1.0, 1.0
    ),
    ParamSpec("initial.gantry_rate", 0.0, "its rate at start", "rad/s", -10.0, 10.0),
    ParamSpec("frame_id", "crane", "frame of the markers (z up, origin at the rail level)"),
    EXECUTOR_SPEC,
)


def build_params(values: dict[str, Any]) -> CraneParams:
    """CraneParams from the node's parameter values (raises ValueError with the reason)."""
    crane = crane_desc.CraneDescription.from_parameters(values)
    shared = {name: getattr(crane, name) for name in _SHARED}
    sim = {k[4:]: v for k, v in values.items() if k.startswith("sim.")}
    factor = sim.pop("payload_mass_factor", 1.0)
    shared["payload_mass"] = shared["payload_mass"] * factor
    return CraneParams(**shared, **sim, rope_length=values["initial.rope_length"])


INITIAL_MOTION = ("trolley_angle", "trolley_rate", "gantry_angle", "gantry_rate")


def initial_state(values: dict[str, Any]) -> dict[str, float]:
    """CranePlant keyword arguments of the ``initial.*`` parameters (travel, rope, sway)."""
    names = ("trolley_position", "gantry_position", "rope_length", *INITIAL_MOTION)
    return {name: values[f"initial.{name}"] for name in names}


def force_rejection(msg: Any, crane: crane_desc.CraneDescription) -> str | None:
    """Why this drive force must not be applied, or None."""
    limits = (
        ("trolley", msg.trolley, crane.trolley_max_force),
        ("gantry", msg.gantry, crane.gantry_max_force),
        ("hoist_rate", msg.hoist_rate, crane.hoist_max_rate),
    )
    for name, value, limit in limits:
        if not math.isfinite(value):
            return f"non_finite_{name}"
        if abs(value) > limit * (1.0 + FORCE_TOLERANCE):
            return f"out_of_range_{name}"
    return None
