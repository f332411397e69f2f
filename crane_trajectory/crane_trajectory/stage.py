"""The trajectory stage: move goals in, velocity references out, step by step (no rclpy).

What ``trajectory_node`` and the offline runner both run. A goal is *requested* between
steps and *planned at the next step* from that step's measured state, so in lockstep a goal
always starts at the same step. Each step returns the reference for the drive bridge; once
the plan has arrived the stage measures the residual sway over ``settle_time`` and then
reports the outcome.

Semantics the action exposes:

* a goal with NaN keeps that axis; a goal outside the travel or rope limits, infinite, or
  with no target at all is refused at once with the reason (planning failures too);
* a new goal during a move *replaces* it: the new plan starts from the running one at its
  next sway-free junction (the old goal ends as aborted, "replaced");
* cancel brings the crane to a sway-free stop (from the next junction) and then ends the
  goal as cancelled;
* profile ``plain`` is the comparison baseline without anti-sway (trapezoids, from rest).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

from crane_common.crane import CraneDescription
from crane_common.reference import Reference
from crane_trajectory.inputs import AxisState, MoveInput
from crane_trajectory.online import OnlineTrajectory
from crane_trajectory.plain import Trapezoid
from crane_trajectory.planner import Planner
from crane_trajectory.result import Result

if TYPE_CHECKING:
    from crane_trajectory.trajectory import Trajectory


@dataclass(frozen=True)
class TrajectoryConfig:
    crane: CraneDescription = field(default_factory=CraneDescription)
    control_period_s: float = 0.01
    profile: str = "jerk_limited"  # jerk_limited, harmonic, plain
    robust: bool = False
    synchronize: bool = True
    settle_time_s: float = 5.0

    def __post_init__(self) -> None:
        if self.profile not in ("jerk_limited", "harmonic", "plain"):
            raise ValueError(
                f"profile must be jerk_limited, harmonic or plain, got {self.profile!r}"
            )
        if not self.control_period_s > 0 or not self.settle_time_s >= 0:
            raise ValueError("control_period_s must be > 0 and settle_time_s >= 0")


@dataclass(frozen=True)
class Goal:
    trolley_position: float = math.nan
    gantry_position: float = math.nan
    rope_length: float = math.nan


@dataclass(frozen=True)
class StepState:
    """The measured state of one step (TrolleyState and SwayAngle fields used)."""

    t: float
    trolley_position: float
    trolley_velocity: float
    gantry_position: float
    gantry_velocity: float
    rope_length: float
    rope_rate: float
    trolley_angle: float = 0.0
    gantry_angle: float = 0.0


@dataclass(frozen=True)
class Outcome:
    """How a goal ended: status is succeeded, aborted or canceled."""

    goal_id: Any
    status: str
    message: str
    duration: float = 0.0
    residual_sway: float = 0.0


def goal_rejection(goal: Goal, crane: CraneDescription) -> str | None:
    """Why a goal cannot be run, or None (NaN keeps an axis)."""
    checks = (
        ("trolley_position", crane.trolley_min, crane.trolley_max, "m"),
        ("gantry_position", crane.gantry_min, crane.gantry_max, "m"),
        ("rope_length", crane.rope_min, crane.rope_max, "m"),
    )
    given = 0
    for name, low, high, unit in checks:
        value = getattr(goal, name)
        if math.isnan(value):
            continue
        given += 1
        if not math.isfinite(value):
            return f"{name} = {value} is not finite (NaN keeps the axis)"
        if not low <= value <= high:
            return f"{name} = {value:g} {unit} is outside the limits [{low:g}, {high:g}] {unit}"
    if given == 0:
        return "no target: every field is NaN"
    return None


class _PlainPlan:
    """Trapezoids per axis and for the hoist, same interface the stage uses."""

    def __init__(self, cfg: TrajectoryConfig, state: StepState, goal: Goal) -> None:
        c = cfg.crane

        def axis(x: float, target: float, v: float, a: float) -> Trapezoid:
            return Trapezoid(x, 0.0 if math.isnan(target) else target - x, v, a)

        self.axes = {
            "trolley": axis(
                state.trolley_position,
                goal.trolley_position,
                c.trolley_max_speed,
                c.trolley_max_accel,
            ),
            "gantry": axis(
                state.gantry_position, goal.gantry_position, c.gantry_max_speed, c.gantry_max_accel
            ),
            "rope": axis(state.rope_length, goal.rope_length, c.hoist_max_rate, c.hoist_max_accel),
        }
        self.duration = max(t.duration for t in self.axes.values())

    def velocity(self, axis: str, t: float) -> float:
        return self.axes[axis].at_time(t)[1]


class TrajectoryStage:
    def __init__(self, config: TrajectoryConfig) -> None:
        # The planner's root finder, scipy.optimize, is imported where it is called (0.9 s
        # that bringup, which loads this package only for its parameter specs, would pay);
        # loaded now so that the first goal of a running real-time loop does not wait for it.
        importlib.import_module("scipy.optimize")
        self.config = config
        self.planner = Planner()
        self._pending: tuple[Any, Goal] | None = None
        self._cancel_requested = False
        self._goal_id: Any = None
        self._online: OnlineTrajectory | None = None
        self._plain: _PlainPlan | None = None
        self._t0 = 0.0  # start of the running move [s]
        self._arrived_at: float | None = None
        self._residual = 0.0
        self._stopping = False
        self.outcomes: list[Outcome] = []  # goals that ended, oldest first (drained by caller)
        self.progress = 0.0

    # --- requests (between steps) -----------------------------------------------------
    def request(self, goal_id: Any, goal: Goal) -> str | None:
        """Queue a goal for the next step; returns the refusal reason (and ends it) or None."""
        reason = goal_rejection(goal, self.config.crane)
        if reason:
            self.outcomes.append(Outcome(goal_id, "aborted", f"rejected: {reason}"))
            return reason
        if self._pending is not None:
            self.outcomes.append(Outcome(self._pending[0], "aborted", "replaced by a new goal"))
        self._pending = (goal_id, goal)
        return None

    def cancel(self, goal_id: Any) -> None:
        if self._pending is not None and self._pending[0] == goal_id:
            self.outcomes.append(Outcome(goal_id, "canceled", "cancelled before it started"))
            self._pending = None
        elif goal_id == self._goal_id:
            self._cancel_requested = True

    @property
    def busy(self) -> bool:
        return self._goal_id is not None or self._pending is not None

    # --- the step -----------------------------------------------------------------------
    def step(self, s: StepState) -> Reference:
        if self._pending is not None:
            self._start(s, *self._pending)
            self._pending = None
        if self._cancel_requested and not self._stopping:
            self._cancel_requested = False
            self._stopping = True
            if self._online is not None:
                self._online.time = s.t - self._t0
                self._online.stop()
            elif self._plain is not None:
                # The baseline brakes at the limit from where it is.
                self._plain = None
                self._arrived_at = s.t
        if self._goal_id is None:
            return Reference(s.t, active=False)
        local = s.t - self._t0
        ref = self._reference(s.t, local)
        end = self._end_time()
        self.progress = min(1.0, local / end) if end > 0 else 1.0
        if local >= end - 1e-9 and self._arrived_at is None:
            self._arrived_at = s.t
        if self._arrived_at is not None:
            self._residual = max(self._residual, abs(s.trolley_angle), abs(s.gantry_angle))
            if s.t - self._arrived_at >= self.config.settle_time_s - 1e-9:
                self._finish(s)
            return Reference(s.t, active=False)
        return ref

    def _start(self, s: StepState, goal_id: Any, goal: Goal) -> None:
        if self._goal_id is not None:
            replaced = self._replace(s, goal)
            if replaced is not None:
                self.outcomes.append(Outcome(goal_id, "aborted", f"rejected: {replaced}"))
                return
            self.outcomes.append(Outcome(self._goal_id, "aborted", "replaced by a new goal"))
            self._goal_id = goal_id
            self._goal = goal
            return
        if self.config.profile == "plain":
            if max(abs(s.trolley_velocity), abs(s.gantry_velocity), abs(s.rope_rate)) > 0.01:
                self.outcomes.append(
                    Outcome(goal_id, "aborted", "rejected: the plain profile plans from rest")
                )
                return
            self._plain = _PlainPlan(self.config, s, goal)
        else:
            inp = self._input(s, goal)
            calc = self.planner.calculate(inp)
            if calc.result.is_error:
                self.outcomes.append(
                    Outcome(goal_id, "aborted", f"rejected: {calc.result.name}: {calc.reason}")
                )
                return
            self._online = OnlineTrajectory(
                self.planner, cast("Trajectory", calc.trajectory), self.config.control_period_s
            )
        self._goal_id, self._goal, self._t0 = goal_id, goal, s.t
        self._arrived_at, self._residual, self._stopping = None, 0.0, False
        self.progress = 0.0

    def _replace(self, s: StepState, goal: Goal) -> str | None:
        if self._online is None:
            return "a plain move cannot be replaced while it runs"
        self._online.time = s.t - self._t0
        calc = self._online.set_target(
            goal.trolley_position, goal.gantry_position, goal.rope_length
        )
        if calc.result.is_error:
            return f"{calc.result.name}: {calc.reason}"
        self._arrived_at, self._residual, self._stopping = None, 0.0, False
        return None

    def _input(self, s: StepState, goal: Goal) -> MoveInput:
        cfg = self.config
        return MoveInput.from_description(
            cfg.crane,
            trolley=AxisState(s.trolley_position, s.trolley_velocity),
            gantry=AxisState(s.gantry_position, s.gantry_velocity),
            rope_length=s.rope_length,
            rope_rate=s.rope_rate,
            trolley_target=goal.trolley_position,
            gantry_target=goal.gantry_position,
            rope_target=goal.rope_length,
            law="harmonic" if cfg.profile == "harmonic" else "jerk_limited",
            synchronize=cfg.synchronize,
            robust="zv" if cfg.robust else "none",
        )

    def _end_time(self) -> float:
        if self._online is not None:
            return self._online.end_time
        return self._plain.duration if self._plain is not None else 0.0

    def _reference(self, now_s: float, local: float) -> Reference:
        """The reference of the step at ``now_s`` [s], ``local`` [s] into the move."""
        dt = self.config.control_period_s
        if self._online is not None:
            now, nxt = self._online.sample_at(local), self._online.sample_at(local + dt)
            # Velocity now, acceleration as the mean over the coming period (the drive holds
            # it for one period), as the shaper does.
            return Reference(
                now_s,
                trolley_velocity=now.trolley.velocity,
                trolley_acceleration=(nxt.trolley.velocity - now.trolley.velocity) / dt,
                gantry_velocity=now.gantry.velocity,
                gantry_acceleration=(nxt.gantry.velocity - now.gantry.velocity) / dt,
                rope_rate=now.rope_rate,
                active=True,
            )
        if self._plain is not None:
            p = self._plain

            def va(axis: str) -> tuple[float, float]:
                v0, v1 = p.velocity(axis, local), p.velocity(axis, local + dt)
                return v0, (v1 - v0) / dt

            (tv, ta), (gv, ga) = va("trolley"), va("gantry")
            return Reference(now_s, tv, ta, gv, ga, p.velocity("rope", local), active=True)
        return Reference(now_s, active=False)

    def _finish(self, s: StepState) -> None:
        goal = self._goal
        errors = []
        for name, actual in (
            ("trolley_position", s.trolley_position),
            ("gantry_position", s.gantry_position),
            ("rope_length", s.rope_length),
        ):
            target = getattr(goal, name)
            if not math.isnan(target):
                errors.append((name, abs(actual - target)))
        duration = cast(float, self._arrived_at) - self._t0
        worst = max((e for _, e in errors), default=0.0)
        if self._stopping:
            outcome = Outcome(
                self._goal_id, "canceled", "cancelled: stopped sway-free", duration, self._residual
            )
        else:
            outcome = Outcome(
                self._goal_id,
                "succeeded",
                f"arrived in {duration:.2f} s, position error {worst:.4f} m, residual sway "
                f"{self._residual:.2e} rad over {self.config.settle_time_s:g} s",
                duration,
                self._residual,
            )
        self.outcomes.append(outcome)
        self._goal_id = None
        self._online = self._plain = None
        self._arrived_at = None

    def report(self) -> dict[str, Any]:
        """Duration of the running plan next to its lower bounds (empty when idle)."""
        if self._online is None:
            return {}
        return self._online.trajectory.report()


__all__ = [
    "Goal",
    "Outcome",
    "Reference",
    "Result",
    "StepState",
    "TrajectoryConfig",
    "TrajectoryStage",
    "goal_rejection",
]
