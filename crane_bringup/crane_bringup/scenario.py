"""Scenario files: one YAML drives a live graph run and an offline run alike.

Format (all times in simulated seconds, SI units)::

    name: paper-000
    description: free text
    duration: 30.0            # simulated time of the run [s]
    control_rate: 100.0       # plant publish and control rate [Hz]
    drive_mode: speed         # speed (PI speed loop) or force (paper 000's drive)
    shaper: {kind: zvd, damping: 0.0}
    planner: {profile: jerk_limited, robust: false}   # the trajectory node's options
    params: {crane.payload_mass: 30000.0}             # ROS parameters for every node
    initial: {trolley_position: 0.0, gantry_position: 0.0, rope_length: 10.0}
    compare: {shaper: none, planner: plain}           # optional baseline run, same cycle
    timeline:
      - {t: 0.0, phase: travel, joystick: {trolley: 1.0, gantry: 0.0, hoist: 0.0, enable: true}}
      - {t: 20.0, phase: place, move_to: {trolley_position: 30.0, rope_length: 20.0}}
      - {t: 25.0, cancel: true}

Each timeline entry has ``t`` and exactly one action: ``joystick`` (the operator's demand
from then on; fields default to 0 and ``enable`` to true), ``move_to`` (a MoveTo goal;
omitted fields keep their axis, as NaN in the goal) or ``cancel`` (cancel the running
move). ``phase`` names the part of the cycle that starts there, for the summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

SHAPER_KINDS = ("none", "zv", "zvd", "zvdd", "mzv", "ei", "ei2", "ei3")
DRIVE_MODES = ("speed", "force")
PLANNERS = ("jerk_limited", "harmonic", "plain")
SWAY_CONTROL_MODES = ("off", "damping", "positioning")
#: the axes a move_to goal names
MOVE_KEYS = ("trolley_position", "gantry_position", "rope_length")
#: the plant's initial state a scenario may set (its initial.* parameters)
INITIAL_KEYS = (*MOVE_KEYS, "trolley_angle", "trolley_rate", "gantry_angle", "gantry_rate")
_TOP = {
    "name",
    "description",
    "duration",
    "control_rate",
    "drive_mode",
    "shaper",
    "planner",
    "params",
    "initial",
    "compare",
    "timeline",
}


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the field."""


@dataclass(frozen=True)
class JoystickAction:
    trolley: float = 0.0
    gantry: float = 0.0
    hoist: float = 0.0
    enable: bool = True


@dataclass(frozen=True)
class MoveAction:
    trolley_position: float = math.nan  # NaN keeps the axis where it is
    gantry_position: float = math.nan
    rope_length: float = math.nan


@dataclass(frozen=True)
class CancelAction:
    pass


Action = JoystickAction | MoveAction | CancelAction


@dataclass(frozen=True)
class Event:
    t: float
    action: Action
    phase: str | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    duration: float
    control_rate: float = 100.0
    drive_mode: str = "speed"
    shaper_kind: str = "zvd"
    shaper_damping: float = 0.0
    planner_profile: str = "jerk_limited"
    planner_robust: bool = False
    params: dict[str, Any] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)
    timeline: tuple[Event, ...] = ()
    compare: dict[str, str] = field(default_factory=dict)
    description: str = ""
    source: Path | None = None

    @property
    def steps(self) -> int:
        return round(self.duration * self.control_rate)

    def with_shaper(self, kind: str) -> Scenario:
        if kind not in SHAPER_KINDS:
            raise ScenarioError(f"--shaper {kind!r}: must be one of {', '.join(SHAPER_KINDS)}")
        return replace(self, shaper_kind=kind)

    def with_sway_control(self, mode: str) -> Scenario:
        """The scenario with the drive's ``sway_control.mode`` set to ``mode``."""
        if mode not in SWAY_CONTROL_MODES:
            raise ScenarioError(
                f"sway_control {mode!r}: must be one of {', '.join(SWAY_CONTROL_MODES)}"
            )
        return replace(self, params={**self.params, "sway_control.mode": mode})

    def with_duration(self, duration: float) -> Scenario:
        """The scenario cut (or extended) to ``duration``; events past the end are dropped."""
        if not (math.isfinite(duration) and duration > 0):
            raise ScenarioError(f"duration must be a positive number, got {duration}")
        return replace(
            self, duration=duration, timeline=tuple(e for e in self.timeline if e.t <= duration)
        )

    def interactive(self, duration: float) -> Scenario:
        """The scenario's crane, parameters and initial state with nothing scripted: no
        timeline (so no joystick and no goals from the player) and no baseline run."""
        return replace(self.with_duration(duration), timeline=(), compare={})

    def baseline(self) -> Scenario | None:
        """The same cycle without anti-sway (the ``compare`` section), or None."""
        if not self.compare:
            return None
        # A baseline that names only the loop keeps the open-loop stages as they are.
        loop_only = set(self.compare) == {"sway_control"}
        base = replace(
            self,
            name=f"{self.name}-baseline",
            shaper_kind=self.compare.get("shaper", self.shaper_kind if loop_only else "none"),
            planner_profile=self.compare.get(
                "planner", self.planner_profile if loop_only else "plain"
            ),
            compare={},
        )
        # without anti-sway means without the closed loop too, unless compare says otherwise
        return base.with_sway_control(self.compare.get("sway_control", "off"))

    def phases(self) -> list[tuple[str, float, float]]:
        """(name, start, end) of every named phase, in order."""
        starts = [(e.phase, e.t) for e in self.timeline if e.phase]
        out = []
        for i, (name, start) in enumerate(starts):
            end = starts[i + 1][1] if i + 1 < len(starts) else self.duration
            out.append((name, start, end))
        return out


class TimelineCursor:
    """Hands out the timeline's actions as simulated time reaches them (player and offline)."""

    def __init__(self, scenario: Scenario) -> None:
        self._events = scenario.timeline
        self._next = 0

    def due(self, t: float) -> list[Action]:
        """The actions of every event with ``t_event <= t`` not handed out yet, in order."""
        out = self.peek(t)
        self._next += len(out)
        return out

    def peek(self, t: float) -> list[Action]:
        """What ``due(t)`` would hand out, without handing it out."""
        out, i = [], self._next
        while i < len(self._events) and self._events[i].t <= t + 1e-9:
            out.append(self._events[i].action)
            i += 1
        return out


def _number(where: str, value: Any, low: float | None = None, high: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{where} must be a finite number, got {value!r}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise ScenarioError(f"{where} = {value} is outside [{low}, {high}]")
    return float(value)


def _mapping(where: str, value: Any, allowed: set[str]) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} must be a mapping, got {value!r}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ScenarioError(
            f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}"
        )
    return value


def _event(where: str, raw: Any, duration: float) -> Event:
    entry = _mapping(where, raw, {"t", "phase", "joystick", "move_to", "cancel"})
    if "t" not in entry:
        raise ScenarioError(f"{where}: missing 't'")
    t = _number(f"{where}.t", entry["t"], 0.0, duration)
    actions = [k for k in ("joystick", "move_to", "cancel") if k in entry]
    if len(actions) != 1:
        raise ScenarioError(f"{where}: needs exactly one of joystick, move_to, cancel")
    kind = actions[0]
    if kind == "joystick":
        j = _mapping(
            f"{where}.joystick", entry["joystick"], {"trolley", "gantry", "hoist", "enable"}
        )
        enable = j.get("enable", True)
        if not isinstance(enable, bool):
            raise ScenarioError(f"{where}.joystick.enable must be true or false")
        trolley, gantry, hoist = (
            _number(f"{where}.joystick.{a}", j.get(a, 0.0), -1.0, 1.0)
            for a in ("trolley", "gantry", "hoist")
        )
        action: Action = JoystickAction(trolley, gantry, hoist, enable=enable)
    elif kind == "move_to":
        m = _mapping(
            f"{where}.move_to",
            entry["move_to"],
            set(MOVE_KEYS),
        )
        if not m:
            raise ScenarioError(f"{where}.move_to needs at least one target")
        action = MoveAction(**{k: _number(f"{where}.move_to.{k}", v) for k, v in m.items()})
    else:
        if entry["cancel"] is not True:
            raise ScenarioError(f"{where}.cancel must be true")
        action = CancelAction()
    phase = entry.get("phase")
    if phase is not None and not isinstance(phase, str):
        raise ScenarioError(f"{where}.phase must be a name")
    return Event(t, action, phase)


def parse(data: Any, source: Path | None = None) -> Scenario:
    """Validate a scenario mapping; ScenarioError names the file and the bad field."""
    label = str(source) if source else "scenario"
    try:
        top = _mapping(label, data, _TOP)
        if "name" not in top or "duration" not in top:
            raise ScenarioError(f"{label}: 'name' and 'duration' are required")
        duration = _number(f"{label}: duration", top["duration"], 0.01, 1e6)
        rate = _number(f"{label}: control_rate", top.get("control_rate", 100.0), 1.0, 2000.0)
        drive_mode = top.get("drive_mode", "speed")
        if drive_mode not in DRIVE_MODES:
            raise ScenarioError(f"{label}: drive_mode must be one of {', '.join(DRIVE_MODES)}")
        shaper = _mapping(f"{label}: shaper", top.get("shaper"), {"kind", "damping"})
        kind = shaper.get("kind", "zvd")
        if kind not in SHAPER_KINDS:
            raise ScenarioError(f"{label}: shaper.kind must be one of {', '.join(SHAPER_KINDS)}")
        planner = _mapping(f"{label}: planner", top.get("planner"), {"profile", "robust"})
        profile = planner.get("profile", "jerk_limited")
        if profile not in PLANNERS:
            raise ScenarioError(f"{label}: planner.profile must be one of {', '.join(PLANNERS)}")
        initial = _mapping(
            f"{label}: initial",
            top.get("initial"),
            set(INITIAL_KEYS),
        )
        compare = _mapping(
            f"{label}: compare", top.get("compare"), {"shaper", "planner", "sway_control"}
        )
        if "sway_control" in compare and compare["sway_control"] not in SWAY_CONTROL_MODES:
            raise ScenarioError(
                f"{label}: compare.sway_control must be one of {', '.join(SWAY_CONTROL_MODES)}"
            )
        raw_timeline = top.get("timeline") or []
        if not isinstance(raw_timeline, list):
            raise ScenarioError(f"{label}: timeline must be a list")
        timeline = tuple(
            _event(f"{label}: timeline[{i}]", e, duration) for i, e in enumerate(raw_timeline)
        )
        if any(b.t < a.t for a, b in zip(timeline, timeline[1:], strict=False)):
            raise ScenarioError(f"{label}: timeline entries must be in time order")
        params = _mapping(f"{label}: params", top.get("params"), set(top.get("params") or {}))
        return Scenario(
            name=str(top["name"]),
            description=str(top.get("description", "")),
            duration=duration,
            control_rate=rate,
            drive_mode=drive_mode,
            shaper_kind=kind,
            shaper_damping=_number(
                f"{label}: shaper.damping", shaper.get("damping", 0.0), 0.0, 0.9
            ),
            planner_profile=profile,
            planner_robust=bool(planner.get("robust", False)),
            params=dict(params),
            initial={k: _number(f"{label}: initial.{k}", v) for k, v in initial.items()},
            timeline=timeline,
            compare=dict(compare),
            source=source,
        )
    except ScenarioError:
        raise
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{label}: {exc}") from exc


def variant(
    name: str, params: dict[str, Any] | None = None, initial: dict[str, float] | None = None
) -> Scenario:
    """An installed scenario (or a file) with ``params`` and ``initial`` merged over its own
    and no baseline: one case of a benchmark or a test."""
    from crane_bringup import paths

    sc = load(paths.scenario_path(name))
    return replace(
        sc,
        params={**sc.params, **(params or {})},
        initial={**sc.initial, **(initial or {})},
        compare={},
    )


def load(path: Path) -> Scenario:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    return parse(data, path)


def dump(scenario: Scenario) -> str:
    """The scenario as YAML in the file format (after any command-line overrides)."""
    timeline = []
    for e in scenario.timeline:
        entry: dict[str, Any] = {"t": e.t}
        if e.phase:
            entry["phase"] = e.phase
        if isinstance(e.action, JoystickAction):
            entry["joystick"] = vars(e.action).copy()
        elif isinstance(e.action, MoveAction):
            entry["move_to"] = {k: v for k, v in vars(e.action).items() if not math.isnan(v)}
        else:
            entry["cancel"] = True
        timeline.append(entry)
    doc = {
        "name": scenario.name,
        "description": scenario.description,
        "duration": scenario.duration,
        "control_rate": scenario.control_rate,
        "drive_mode": scenario.drive_mode,
        "shaper": {"kind": scenario.shaper_kind, "damping": scenario.shaper_damping},
        "planner": {"profile": scenario.planner_profile, "robust": scenario.planner_robust},
        "params": dict(scenario.params),
        "initial": dict(scenario.initial),
        "timeline": timeline,
    }
    if scenario.compare:
        doc["compare"] = dict(scenario.compare)
    return yaml.safe_dump(doc, sort_keys=False)
