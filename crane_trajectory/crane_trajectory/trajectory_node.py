"""trajectory_node: sway-free point-to-point moves as the ROS action ``move_to``.

Action server ``move_to`` (crane_interfaces/action/MoveTo); subscribes ``trolley_state``,
``sway_angle`` (and ``joystick`` as the lockstep barrier); publishes
``trajectory/velocity_reference`` once per state step (``active`` while a move runs) and
MoveTo feedback at ``feedback_rate``. All the logic is
:class:`crane_trajectory.stage.TrajectoryStage`; this node maps the action protocol onto it:

* a goal is accepted, and registered with the stage before the acceptance reaches the
  client, so in lockstep it starts at the step the client answers next;
* a goal the stage refuses (outside the limits, NaN everywhere, infeasible) ends at once as
  *aborted* with ``success`` false and the reason in ``message`` (a ROS 2 goal response has
  no field for a reason);
* a new goal during a move replaces it (the old one ends as aborted, "replaced by a new
  goal"); a cancel stops the crane sway-free, then the goal ends as canceled.
"""

from __future__ import annotations

import math
from typing import Any

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

from crane_common import crane as crane_desc
from crane_common.lockstep import AnswerCache, StepBarrier
from crane_common.ros import (
    ACTION_SERVICE_QOS,
    COMMAND_QOS,
    CONTROL_PUB_QOS,
    CONTROL_QOS,
    OK,
    WARN,
    WATCH_PERIOD_S,
    Diagnostics,
    ValidatedParameters,
    barrier_report,
    run,
    wall_now,
    wall_timer,
)
from crane_common.stamps import NS_PER_S, stamp_ns
from crane_interfaces.action import MoveTo
from crane_interfaces.msg import JoystickCommand, SwayAngle, TrolleyState, VelocityReference
from crane_trajectory.config import NODE_SPECS, build_config
from crane_trajectory.stage import Goal, StepState, TrajectoryConfig, TrajectoryStage

#: a MoveTo goal field left out holds the action's default, 1.0e308: "keep this axis"
KEEP_AXIS = MoveTo.Goal().trolley_position


def _axis(value: float) -> float:
    """A goal field as the stage takes it: NaN keeps the axis. The left-out default is a tag,
    compared exactly (any other huge value is a target outside the limits, refused)."""
    return math.nan if value == KEEP_AXIS else value


class TrajectoryNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("trajectory", namespace="crane", **kwargs)
        self.stage: TrajectoryStage  # made by the parameter gate's first commit (below)
        self._handles: dict[bytes, Any] = {}  # the goals the stage has, by goal id
        self._outcomes: dict[bytes, Any] = {}  # their outcomes, until the result is sent
        self._last_state: StepState | None = None
        self._gate = ValidatedParameters(
            self, crane_desc.SPECS + NODE_SPECS, self._build, self._commit
        )
        values = self._gate.values
        required = {"state", "sway", "joystick"} if values["lockstep"] else {"state", "sway"}
        self._barrier = StepBarrier(required, values["lockstep_timeout"])
        self._lockstep = values["lockstep"]
        self._answers = AnswerCache()
        self._pub = self.create_publisher(
            VelocityReference, "trajectory/velocity_reference", CONTROL_PUB_QOS
        )
        self.create_subscription(
            TrolleyState, "trolley_state", lambda m: self._offer("state", m), CONTROL_QOS
        )
        self.create_subscription(
            SwayAngle, "sway_angle", lambda m: self._offer("sway", m), CONTROL_QOS
        )
        self.create_subscription(
            JoystickCommand, "joystick", lambda m: self._offer("joystick", m), COMMAND_QOS
        )
        self._server = ActionServer(
            self,
            MoveTo,
            "move_to",
            execute_callback=self._execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            handle_accepted_callback=self._on_accepted,
            cancel_callback=self._on_cancel,
            # Service queues deep enough for a burst of goals or a cancel storm: with the
            # default depth of 10 the 11th request in flight is dropped and never answered.
            goal_service_qos_profile=ACTION_SERVICE_QOS,
            cancel_service_qos_profile=ACTION_SERVICE_QOS,
            result_service_qos_profile=ACTION_SERVICE_QOS,
        )
        self._feedback_every = max(1, round(values["control_rate"] / values["feedback_rate"]))
        self._steps = 0
        wall_timer(self, WATCH_PERIOD_S, lambda: self._answer(self._barrier.expire(wall_now())))
        Diagnostics(self, self._report)

    def _build(self, values: dict[str, Any]) -> TrajectoryConfig:
        config = build_config(values)
        stage: TrajectoryStage | None = getattr(self, "stage", None)  # None: the first build
        if stage is not None and stage.busy and config != stage.config:
            raise ValueError("planner and crane parameters cannot change while a move runs")
        return config

    def _commit(self, config: TrajectoryConfig) -> None:
        if getattr(self, "stage", None) is None:
            self.stage = TrajectoryStage(config)
        else:
            self.stage.config = config

    # --- the action ---------------------------------------------------------------------
    def _on_accepted(self, goal_handle) -> None:
        # Runs before the executor takes any other callback: the goal is the stage's before
        # the client can answer the next step.
        key = bytes(goal_handle.goal_id.uuid)
        self._handles[key] = goal_handle
        g = goal_handle.request
        self.stage.request(
            key, Goal(*(_axis(v) for v in (g.trolley_position, g.gantry_position, g.rope_length)))
        )
        # ServerGoalHandle.execute() in two halves: the goal is EXECUTING from now on, but
        # its execute callback is run only once the stage has the outcome (_deliver). An
        # execute coroutine that awaits the outcome is re-run by rclpy (Jazzy) on every spin,
        # which kept a core busy for the whole of every move (bench/bench_profile.py: 118
        # spins a step; the trajectory node at ~100 % CPU while a goal ran).
        goal_handle._update_state(_rclpy.GoalEvent.EXECUTE)
        self._deliver()

    def _on_cancel(self, goal_handle) -> CancelResponse:
        self.stage.cancel(bytes(goal_handle.goal_id.uuid))
        self._deliver()
        return CancelResponse.ACCEPT

    def _execute(self, goal_handle) -> MoveTo.Result:
        """The execute callback, run once the outcome is known: ends the goal, no waiting."""
        key = bytes(goal_handle.goal_id.uuid)
        outcome = self._outcomes.pop(key)
        del self._handles[key]
        result = MoveTo.Result(
            success=outcome.status == "succeeded",
            message=outcome.message,
            duration=outcome.duration,
            residual_sway=outcome.residual_sway,
        )
        if outcome.status == "succeeded":
            goal_handle.succeed()
        elif outcome.status == "canceled" and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result

    def _deliver(self) -> None:
        """Hand every outcome the stage produced to the action server, to end its goal."""
        while self.stage.outcomes:
            outcome = self.stage.outcomes.pop(0)
            handle = self._handles.get(outcome.goal_id)
            if handle is None or outcome.goal_id in self._outcomes:
                continue
            self._outcomes[outcome.goal_id] = outcome
            self._server.notify_execute(handle, self._execute)  # execute()'s second half
            if outcome.status != "succeeded":
                self.get_logger().info(f"move {outcome.status}: {outcome.message}")

    # --- every step ---------------------------------------------------------------------
    def _offer(self, name: str, msg) -> None:
        stamp = stamp_ns(msg.header.stamp)
        if self._lockstep and self._answers.answered(stamp):
            if name == "state":  # the plant sent this step again
                self._answers.resend(stamp)
            return
        self._answer(self._barrier.offer(name, stamp, msg, wall_now()))

    def _answer(self, steps) -> None:
        for step in steps:
            st: TrolleyState = step.inputs["state"]
            sw: SwayAngle | None = step.inputs.get("sway")
            s = StepState(
                t=step.stamp_ns / NS_PER_S,
                trolley_position=st.trolley_position,
                trolley_velocity=st.trolley_velocity,
                gantry_position=st.gantry_position,
                gantry_velocity=st.gantry_velocity,
                rope_length=st.rope_length,
                rope_rate=st.rope_rate,
                trolley_angle=sw.trolley_angle if sw else 0.0,
                gantry_angle=sw.gantry_angle if sw else 0.0,
            )
            ref = self.stage.step(s)
            # the step's own stamp, copied from the state it answers
            msg = ref.to_msg("trajectory", st.header.stamp, st.header.frame_id)
            self._pub.publish(msg)
            self._answers.store(step.stamp_ns, (self._pub, msg))
            self._steps += 1
            if self._steps % self._feedback_every == 0:
                self._feedback(s)
            self._deliver()

    def _feedback(self, s: StepState) -> None:
        for key, handle in self._handles.items():
            if key not in self._outcomes and handle.is_active:
                handle.publish_feedback(
                    MoveTo.Feedback(
                        progress=self.stage.progress,
                        trolley_position=s.trolley_position,
                        trolley_angle=s.trolley_angle,
                    )
                )

    def _report(self):
        lockstep, lost = barrier_report(self._barrier)
        values = {
            "busy": self.stage.busy,
            **lockstep,
            "answers_resent": self._answers.resent,
            "profile": self.stage.config.profile,
        }
        if lost:
            return WARN, lost, values
        return OK, "moving" if self.stage.busy else "idle", values


def main(args: list[str] | None = None) -> None:
    run(TrajectoryNode, args)


if __name__ == "__main__":
    main()
