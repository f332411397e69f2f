"""drive_node: the drive bridge as a ROS 2 node (a thin adapter on crane_drive.bridge).

Subscribes ``shaper/velocity_reference``, ``trajectory/velocity_reference``,
``trolley_state`` and ``sway_angle``; publishes ``drive_force`` once per state step, stamped
with that state's stamp, and ``sway_angle_estimate`` (the closed loop's estimate of the sway
at that step, for reports and plots). The closed sway loop runs inside the bridge's step
(``sway_control.mode``), as drive-integrated anti-sway systems do: no extra hop.
Arbitration, watchdog, limits, the sway loop and the speed loop are
:class:`crane_drive.bridge.DriveBridge`; when it aborts a move (the operator took over, or
the move's reference was lost) the node cancels the running MoveTo goals.

With ``lockstep`` true the answer to step k waits for both references and the sway reading
stamped t_k (each stage answers every step); one that does not come within
``lockstep_timeout`` is not waited for (the bridge then sees that source as it last was,
and the miss is counted).
"""

from __future__ import annotations

import functools
from typing import Any

from action_msgs.srv import CancelGoal
from rclpy.node import Node

from crane_common import crane as crane_desc
from crane_common.lockstep import AnswerCache, StepBarrier
from crane_common.reference import Reference
from crane_common.ros import (
    CONTROL_PUB_QOS,
    CONTROL_QOS,
    ERROR,
    WARN,
    WATCH_PERIOD_S,
    Diagnostics,
    ValidatedParameters,
    WriterGuard,
    barrier_report,
    declare_trusted_nodes,
    run,
    wall_now,
    wall_timer,
)
from crane_common.stamps import NS_PER_S, stamp_ns
from crane_drive.bridge import BridgeCommand, BridgeParams, DriveBridge, DriveState
from crane_drive.config import NODE_SPECS, SOURCES, build_params
from crane_drive.messages import estimate_message, to_reading
from crane_interfaces.msg import DriveForce, SwayAngle, TrolleyState, VelocityReference


def to_state(msg: TrolleyState) -> DriveState:
    return DriveState(
        stamp_s=stamp_ns(msg.header.stamp) / NS_PER_S,
        trolley_position=msg.trolley_position,
        trolley_velocity=msg.trolley_velocity,
        gantry_position=msg.gantry_position,
        gantry_velocity=msg.gantry_velocity,
        rope_length=msg.rope_length,
        rope_rate=msg.rope_rate,
    )


# The nodes whose velocity references the drive takes, by default: the two stages (names in
# the drive's namespace). A reference topic has one writer, its stage.
REFERENCE_WRITERS = ("shaper", "trajectory")


class DriveNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("drive", namespace="crane", **kwargs)
        self.bridge: DriveBridge  # made by the parameter gate's first commit (below)
        self.last_command: BridgeCommand | None = None
        self.cancel_requests = 0
        self._gate = ValidatedParameters(
            self, crane_desc.SPECS + NODE_SPECS, build_params, self._commit
        )
        values = self._gate.values
        required = {"state", "sway", "shaper", "trajectory"} if values["lockstep"] else {"state"}
        self._barrier = StepBarrier(required, values["lockstep_timeout"])
        self._answers = AnswerCache()
        self._pub = self.create_publisher(DriveForce, "drive_force", CONTROL_PUB_QOS)
        self._estimate_pub = self.create_publisher(
            SwayAngle, "sway_angle_estimate", CONTROL_PUB_QOS
        )
        self.create_subscription(TrolleyState, "trolley_state", self._on_state, CONTROL_QOS)
        self.create_subscription(SwayAngle, "sway_angle", self._on_sway, CONTROL_QOS)
        trusted = declare_trusted_nodes(
            self,
            "reference_writers",
            REFERENCE_WRITERS,
            "Nodes (relative names are in this namespace) whose velocity references are "
            "taken. A reference topic that any other node also publishes is refused as a "
            "whole, named on /diagnostics; its source goes stale and the crane stops.",
        )
        self._writer_guards: dict[str, WriterGuard] = {}
        for name in SOURCES:
            sub = self.create_subscription(
                VelocityReference,
                f"{name}/velocity_reference",
                functools.partial(self._on_reference, name),  # called with the message
                CONTROL_QOS,
            )
            self._writer_guards[name] = WriterGuard(self, sub, trusted, max_writers=1)
        # Cancelling every goal (an all-zero GoalInfo) is the action protocol's own way for
        # a party that did not send the goal to stop it.
        self._cancel = self.create_client(CancelGoal, "move_to/_action/cancel_goal")
        wall_timer(self, WATCH_PERIOD_S, self._on_watch)
        Diagnostics(self, self._report)

    def _commit(self, params: BridgeParams) -> None:
        if getattr(self, "bridge", None) is None:
            self.bridge = DriveBridge(params)
        else:
            self.bridge.update_params(params)

    def _on_watch(self) -> None:
        now = wall_now()
        for guard in self._writer_guards.values():
            guard.watch(now)
        self._answer(self._barrier.expire(now))

    def _repeated(self, msg: Any) -> bool:
        """In lockstep, an input of a step already answered: a re-sent step (AnswerCache)."""
        return self._gate.values["lockstep"] and self._answers.answered(stamp_ns(msg.header.stamp))

    def _on_reference(self, name: str, msg: VelocityReference) -> None:
        if self._repeated(msg):
            return
        # A refused reference never reaches the bridge: to it the source falls silent, goes
        # stale after command_timeout and the watchdog (or the other source) takes over. In
        # lockstep the step still goes on.
        if self._writer_guards[name].accepts():
            self.bridge.on_reference(SOURCES[name], Reference.from_msg(msg))
        self._answer(self._barrier.offer(name, stamp_ns(msg.header.stamp), msg, wall_now()))

    def _on_sway(self, msg: SwayAngle) -> None:
        if self._repeated(msg):
            return
        if not self._gate.values["lockstep"]:
            self.bridge.on_sway(to_reading(msg))  # real time: the newest reading
        self._answer(self._barrier.offer("sway", stamp_ns(msg.header.stamp), msg, wall_now()))

    def _on_state(self, msg: TrolleyState) -> None:
        if self._repeated(msg):
            self._answers.resend(stamp_ns(msg.header.stamp))  # the plant sent it again
            return
        self._answer(self._barrier.offer("state", stamp_ns(msg.header.stamp), msg, wall_now()))

    def _answer(self, steps) -> None:
        for step in steps:
            state: TrolleyState = step.inputs["state"]
            self.bridge.on_state(to_state(state))
            sway: SwayAngle | None = step.inputs.get("sway")
            if sway is not None and self._gate.values["lockstep"]:
                self.bridge.on_sway(to_reading(sway))  # the step's own reading
            cmd = self.bridge.step(step.stamp_ns / NS_PER_S)
            self.last_command = cmd
            out = DriveForce(
                trolley=cmd.trolley_force_n,
                gantry=cmd.gantry_force_n,
                hoist_rate=cmd.hoist_rate_m_s,
            )
            out.header.stamp = state.header.stamp
            out.header.frame_id = state.header.frame_id
            self._pub.publish(out)
            estimate = estimate_message(cmd, state.header.stamp, state.header.frame_id)
            if estimate is not None:
                self._estimate_pub.publish(estimate)
            sent = [(self._pub, out)] + ([(self._estimate_pub, estimate)] if estimate else [])
            self._answers.store(step.stamp_ns, *sent)
            if "abort_move" in cmd.events:
                self._abort_move()
            for event in cmd.events:
                self.get_logger().info(f"drive: {event} ({cmd.message})", throttle_duration_sec=0.5)

    def _abort_move(self) -> None:
        self.cancel_requests += 1
        if self._cancel.service_is_ready():
            self._cancel.call_async(CancelGoal.Request())
        else:
            self.get_logger().warn("move aborted but no move_to action server to cancel it")

    def foreign_publishers(self) -> dict[str, list[str]]:
        """Per reference topic (relative name), the untrusted nodes publishing on it now."""
        foreign = {}
        for name, guard in self._writer_guards.items():
            names = guard.refresh()
            if names:
                foreign[f"{name}/velocity_reference"] = names
        return foreign

    def _report(self):
        foreign = self.foreign_publishers()
        values: dict[str, Any] = dict(self.bridge.counters.as_dict())
        values["foreign_publishers"] = "; ".join(f"{t}: {', '.join(n)}" for t, n in foreign.items())
        values["refused_references"] = sum(g.refused for g in self._writer_guards.values())
        values.update(self.bridge.sway_counters())
        values["sway_control_mode"] = self.bridge.params.sway_mode.value
        values["cancel_requests"] = self.cancel_requests
        values["answers_resent"] = self._answers.resent
        lockstep, lost = barrier_report(self._barrier)
        values.update(lockstep)
        cmd = self.last_command
        if cmd is None:
            return 1, "waiting for state feedback", values
        values["status"] = cmd.status.value
        values["source"] = cmd.source.value if cmd.source else ""
        level, message = cmd.level, cmd.message
        if lost and not level:  # the bridge's levels are ints, 0 is OK
            level, message = WARN, f"{message}; {lost}"
        if foreign:  # said whatever else is said: the crane cannot be commanded
            level = ERROR
            message = f"{message}; refused, foreign publishers: {values['foreign_publishers']}"
        return level, message, values


def main(args: list[str] | None = None) -> None:
    run(DriveNode, args)


if __name__ == "__main__":
    main()
