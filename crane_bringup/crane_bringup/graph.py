"""The node graph of one run: which processes, with which parameters (no rclpy).

Parameters reach each node the ROS way, as ``--params-file`` arguments in order: the
installed defaults (``share/crane_bringup/params/crane.yaml``), the user's ``--params``
file, then one file this module writes for the run with the scenario's settings. Later
files win. The scenario's ``params:`` are checked here against the parameters the nodes
declare, so a typo or a bad value is refused before any process starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from crane_bringup.scenario import MoveAction, Scenario, ScenarioError
from crane_common import crane as crane_desc
from crane_common.params import ParamSpec


@dataclass(frozen=True)
class NodeProcess:
    name: str  # node name (its parameters section is /**/<name>)
    executable: str  # console script in the venv
    specs: tuple[ParamSpec, ...]


#: The control path's writers, besides the operator's joystick: topic (relative to the
#: namespace, or absolute) and the node that publishes it. Bringup waits for each to exist
#: and to be matched by DDS to every reader of the graph before it starts the clock.
CONTROL_WRITERS = {
    "trolley_state": "plant",
    "sway_angle": "plant",
    "sway_angle_true": "plant",
    "/clock": "plant",
    "drive_force": "drive",
    "sway_angle_estimate": "drive",
    "shaper/velocity_reference": "shaper",
    "trajectory/velocity_reference": "trajectory",
}
#: Those in the namespace: what the recorder records with the control QoS.
CONTROL_TOPICS = tuple(t for t in CONTROL_WRITERS if not t.startswith("/"))


#: The stages on the loop's own path: the plant's tick and the drive's answer to each state.
#: Under ``--rt-priority N`` they run SCHED_FIFO at N, the shaper and the trajectory node
#: one below: the real-time drive answers a state with the references it has, so theirs
#: are for the next step, and a drive or a tick that comes while both cores run them goes
#: first. 500 Hz, five runs each way in turn (bench/_realtime.py, 2026-12-18): the
#: plant's loop delay p99 0.99 to 1.57 ms (median of the runs 1.04) and 0.04 % to 0.55 %
#: late, against 1.23 to 1.64 ms (1.51) and 0.05 % to 0.68 % with all four at N (timed
#: before the plant counted forces that came after the next state, at most 0.68 % here).
CRITICAL_PATH = frozenset({"plant", "drive"})


def fifo_priority(node: str, rt_priority: int) -> int:
    """The SCHED_FIFO priority of stage ``node`` under ``--rt-priority rt_priority``.

    0 (the normal priority) stays 0; the reference stages get one below the critical path
    (:data:`CRITICAL_PATH`), but never below 1, the lowest SCHED_FIFO priority.
    """
    if rt_priority <= 0 or node in CRITICAL_PATH:
        return rt_priority
    return max(1, rt_priority - 1)


def graph_nodes() -> tuple[NodeProcess, ...]:
    from crane_drive.config import NODE_SPECS as DRIVE
    from crane_shaper.config import NODE_SPECS as SHAPER
    from crane_sim.config import NODE_SPECS as PLANT
    from crane_sim.config import sim_specs
    from crane_trajectory.config import NODE_SPECS as TRAJECTORY

    return (
        NodeProcess("plant", "plant_node", sim_specs() + PLANT),
        NodeProcess("shaper", "shaper_node", SHAPER),
        NodeProcess("trajectory", "trajectory_node", TRAJECTORY),
        NodeProcess("drive", "drive_node", DRIVE),
    )


def scenario_settings(scenario: Scenario, lockstep: bool) -> dict[str, dict[str, Any]]:
    """Per node, the parameters the scenario and the clock mode set."""
    rate = scenario.control_rate
    initial = {f"initial.{k}": float(v) for k, v in scenario.initial.items()}
    return {
        "plant": {
            "clock_mode": "lockstep" if lockstep else "real_time",
            "publish_rate": rate,
            "paused": True,  # bringup unpauses once the graph is connected
            # the run ends on its last step however late bringup's own pause lands
            "pause_at": float(scenario.duration),
            **initial,
        },
        "shaper": {
            "control_rate": rate,
            "drive_mode": scenario.drive_mode,
            "shaper.kind": scenario.shaper_kind,
            "shaper.damping_ratio": scenario.shaper_damping,
            "lockstep": lockstep,
        },
        "trajectory": {
            "control_rate": rate,
            "planner.profile": scenario.planner_profile,
            "planner.robust": scenario.planner_robust,
            "lockstep": lockstep,
        },
        "drive": {
            "control_rate": rate,
            "drive_mode": scenario.drive_mode,
            "lockstep": lockstep,
        },
    }


def check_scenario_params(scenario: Scenario, nodes: tuple[NodeProcess, ...]) -> None:
    """Refuse a scenario ``params:`` entry that no node declares or that a node would refuse."""
    specs = {s.name: s for s in crane_desc.SPECS}
    for node in nodes:
        specs.update({s.name: s for s in node.specs})
    for name, value in scenario.params.items():
        if name not in specs:
            raise ScenarioError(
                f"{scenario.source or scenario.name}: params: no node has a parameter {name!r}"
            )
        reason = specs[name].check(value)
        if reason:
            raise ScenarioError(f"{scenario.source or scenario.name}: params: {reason}")
    crane_values = {k: v for k, v in scenario.params.items() if k.startswith("crane.")}
    try:
        crane_desc.CraneDescription.from_parameters(crane_values)
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source or scenario.name}: params: {exc}") from exc


#: parameters every ROS node has, and prefixes ROS handles itself (QoS overrides)
ROS_PARAMS = ("use_sim_time",)
ROS_PREFIXES = ("qos_overrides.",)


def check_params_file(path: Path, nodes: tuple[NodeProcess, ...]) -> None:
    """Refuse a ``--params`` file that a node would crash on or silently ignore.

    Every section must be a ROS params section (``/**:`` or ``/**/NODE:`` with
    ``ros__parameters:``) that names a node of the graph, and every parameter in it must be
    declared by a node it applies to and valid there. Raises ScenarioError with one line
    naming the file, the section or parameter, and what is allowed.
    """
    label = f"--params {path}"
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{label}: not YAML ({str(exc).splitlines()[0]})") from exc
    if doc is None:
        return
    form = "write '/**:' (or '/**/NODE:') with 'ros__parameters:' under it"
    if not isinstance(doc, dict):
        raise ScenarioError(f"{label}: not a ROS params file; {form}")
    names = ", ".join(n.name for n in nodes)
    crane_values: dict[str, Any] = {}
    for section, body in doc.items():
        if not isinstance(body, dict) or set(body) != {"ros__parameters"}:
            raise ScenarioError(f"{label}: {section!r} is not a ROS params section; {form}")
        applies = [n for n in nodes if _section_applies(str(section), n.name)]
        if not applies:
            raise ScenarioError(f"{label}: section {section!r} names no node (nodes: {names})")
        values = body["ros__parameters"] or {}
        if not isinstance(values, dict):
            raise ScenarioError(f"{label}: {section}: ros__parameters must be a mapping")
        for name, value in _flatten(values).items():
            if name in ROS_PARAMS or name.startswith(ROS_PREFIXES):
                continue
            specs = [
                spec for n in applies for spec in (*crane_desc.SPECS, *n.specs) if spec.name == name
            ]
            if not specs:
                raise ScenarioError(
                    f"{label}: {section}: no node has a parameter {name!r} (nodes: "
                    f"{', '.join(n.name for n in applies)}; 'ros2 param list' names them)"
                )
            reason = specs[0].check(value)
            if reason:
                raise ScenarioError(f"{label}: {section}: {reason}")
            if name.startswith("crane."):
                crane_values[name] = value
    try:
        crane_desc.CraneDescription.from_parameters(crane_values)
    except ValueError as exc:
        raise ScenarioError(f"{label}: {exc}") from exc


def check_scenario_limits(
    scenario: Scenario, files: list[Path], nodes: tuple[NodeProcess, ...]
) -> None:
    """Refuse ``move_to`` targets and ``initial`` positions outside the crane's limits (as
    the params files and the scenario's own ``params:`` set them), before any node starts."""
    plant = next(n for n in nodes if n.name == "plant")
    values = {k: v for k, v in resolve_values(plant, files).items() if k.startswith("crane.")}
    values.update({k: v for k, v in scenario.params.items() if k.startswith("crane.")})
    crane = crane_desc.CraneDescription.from_parameters(values)
    limits = {
        "trolley_position": (crane.trolley_min, crane.trolley_max),
        "gantry_position": (crane.gantry_min, crane.gantry_max),
        "rope_length": (crane.rope_min, crane.rope_max),
    }
    label = scenario.source or scenario.name
    for key, value in scenario.initial.items():
        if key in limits:
            lo, hi = limits[key]
            if not lo <= value <= hi:
                raise ScenarioError(
                    f"{label}: initial.{key} = {value:g} m is outside the crane's limits "
                    f"[{lo:g}, {hi:g}] (crane.{key.split('_')[0]}_min/max)"
                )
        elif abs(value) >= 1.5 and key.endswith("_angle"):
            raise ScenarioError(f"{label}: initial.{key} = {value:g} rad is not below 1.5 rad")
    for i, event in enumerate(scenario.timeline):
        if not isinstance(event.action, MoveAction):
            continue
        for key, value in vars(event.action).items():
            if value is None or math.isnan(value) or key not in limits:
                continue
            lo, hi = limits[key]
            if not lo <= value <= hi:
                raise ScenarioError(
                    f"{label}: timeline[{i}].move_to.{key} = {value:g} m is outside the "
                    f"crane's limits [{lo:g}, {hi:g}]"
                )


def check_inputs(scenario: Scenario, user_params: Path | None, default_params: Path) -> None:
    """Everything bringup and crane-offline refuse before starting a run (exit code 2)."""
    nodes = graph_nodes()
    check_scenario_params(scenario, nodes)
    if user_params is not None:
        check_params_file(user_params, nodes)
    check_scenario_limits(
        scenario, [default_params, *([user_params] if user_params else [])], nodes
    )


def write_run_params(path: Path, scenario: Scenario, lockstep: bool) -> Path:
    """The run's own params file: the scenario's ``params:`` for every node, then per node."""
    doc: dict[str, Any] = {"/**": {"ros__parameters": {"use_sim_time": True, **scenario.params}}}
    for node, values in scenario_settings(scenario, lockstep).items():
        doc[f"/**/{node}"] = {"ros__parameters": values}
    path.write_text(
        "# Written by crane-bringup for one run; later --params-file arguments win.\n"
        + yaml.safe_dump(doc, sort_keys=False)
    )
    return path


def _flatten(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """ROS params files may nest ``crane: {trolley_mass: ...}``; flatten to dotted names."""
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def _section_applies(section: str, node: str) -> bool:
    """Whether a params-file section (``/**``, ``/**/plant``, ``/crane/plant``, ...) names
    ``node``; the graph's own files use only the wildcard forms."""
    parts = section.strip("/").split("/")
    return parts == ["**"] or parts[-1] == node


def resolve_values(node: NodeProcess, files: list[Path]) -> dict[str, Any]:
    """The values the node would have with these ``--params-file`` arguments (last wins).

    What the offline runner builds its cores from, so that they are configured as the live
    nodes are. Only the node's own parameters (its specs and the crane description) count.
    """
    specs = {s.name: s for s in crane_desc.SPECS + node.specs}
    values = {name: spec.default for name, spec in specs.items()}
    for path in files:
        doc = yaml.safe_load(Path(path).read_text()) or {}
        for section, body in doc.items():
            if not _section_applies(section, node.name):
                continue
            for name, value in _flatten((body or {}).get("ros__parameters", {})).items():
                if name in specs:
                    reason = specs[name].check(value)
                    if reason:
                        raise ScenarioError(f"{path}: {reason}")
                    values[name] = float(value) if isinstance(specs[name].default, float) else value
    return values
